/**
 * The session file inside a bundle ZIP (`Export all`), as _Open drawing…_ reads it: the archive is checked
 * whole by {@link readZip} (ZIP bombs, unsafe names, corruption) before anything is inflated, then its first
 * `.d2v.json` entry is decoded as strict UTF-8.
 *
 * Pure: no DOM, runs in Node and in workers.
 */
import { SESSION_EXTENSION } from '../session/sessionFile';
import { BundleError, DEFAULT_ZIP_LIMITS, readZip, type ZipLimits } from './zipBundle';

/** The bundle's session file: its entry name and its text. Throws a {@link BundleError} naming `fileName`. */
export function readBundleSession(
  bytes: Uint8Array,
  fileName: string,
  limits: Readonly<ZipLimits> = DEFAULT_ZIP_LIMITS,
): { name: string; text: string } {
  const entries = readZip(bytes, fileName, limits);
  const name = [...entries.keys()].find((n) => n.toLowerCase().endsWith(SESSION_EXTENSION));
  if (name === undefined) throw new BundleError(fileName, `holds no session file (${SESSION_EXTENSION})`);
  let text: string;
  try {
    text = new TextDecoder('utf-8', { fatal: true }).decode(entries.get(name));
  } catch {
    throw new BundleError(fileName, `entry "${name}" is not UTF-8 text`);
  }
  return { name, text };
}
