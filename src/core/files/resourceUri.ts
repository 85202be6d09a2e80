/**
 * Which files a model may make the app read: the URIs inside a model (a glTF's buffers and images, an OBJ's
 * material libraries, an MTL's textures). A model opened from this computer reads only the files opened with
 * it (matched by file name, as the loader matches them) and `data:` URIs: it never makes the app fetch
 * anything, neither a web address nor a path on the app's own server. A model opened by URL, whose server
 * the user chose, may have its files fetched from that same server (origin) only.
 *
 * Pure: no DOM.
 */
import { quoteUrl } from './modelUrl';

export type ResourceScope =
  /** Opened from disk (or given as bytes): `isCompanion` says whether a URI names one of the opened files. */
  | { kind: 'files'; isCompanion(uri: string): boolean }
  /** Opened by URL: its absolute address. */
  | { kind: 'url'; modelUrl: string };

const SCHEME = /^([a-z][a-z0-9+.-]*):/i;

/**
 * What kind of reference a model's companion URI or path is, before anything is resolved: the one classifier the
 * app's loader and the CLI share. A Windows drive (`C:\…`) is an absolute path, not a scheme.
 */
export type ReferenceKind =
  | { kind: 'data' }
  | { kind: 'scheme'; scheme: string }
  | { kind: 'absolute' }
  | { kind: 'relative' };

export function classifyReference(uri: string): ReferenceKind {
  if (/^data:/i.test(uri)) return { kind: 'data' };
  if (/^[a-z]:[\\/]/i.test(uri) || /^[\\/]/.test(uri)) return { kind: 'absolute' };
  const scheme = SCHEME.exec(uri);
  if (scheme) return { kind: 'scheme', scheme: scheme[1].toLowerCase() };
  return { kind: 'relative' };
}

/**
 * Why `uri` must not be read for a model from `scope`, or null when it may. The reason reads after the
 * quoted URI: `its buffer "http://…" is a web address (http:); …`.
 */
export function refusedResource(uri: string, scope: ResourceScope): string | null {
  const reference = classifyReference(uri);
  if (reference.kind === 'data') return null;
  if (scope.kind === 'url') return refusedForUrlModel(uri, scope.modelUrl);
  if (reference.kind === 'scheme') {
    const name = reference.scheme;
    const what = name === 'http' || name === 'https' ? `a web address (${name}:)` : `a ${name}: address`;
    return `is ${what}; a model opened from this computer never makes the app fetch anything: open that file together with the model`;
  }
  if (scope.isCompanion(uri)) return null;
  const outside = reference.kind === 'absolute' || /(^|[\\/])\.\.([\\/]|$)/.test(safeDecode(uri));
  return `${outside ? 'points outside the opened files' : 'is not among the opened files'}: open it together with the model`;
}

function refusedForUrlModel(uri: string, modelUrl: string): string | null {
  let target: URL;
  let model: URL;
  try {
    model = new URL(modelUrl);
    target = new URL(uri, model);
  } catch {
    return 'is not a valid address';
  }
  if (target.protocol !== 'http:' && target.protocol !== 'https:') {
    return `is a ${target.protocol} address: only the model's own server (${model.origin}) is asked for its files`;
  }
  if (target.origin !== model.origin) {
    return `is on another server (${target.origin}) than the model: only the model's own server (${model.origin}) is asked for its files`;
  }
  return null;
}

/** `uri` as a message quotes it (shortened, control characters hidden). */
export function quoteResource(uri: string): string {
  return `"${quoteUrl(uri)}"`;
}

function safeDecode(uri: string): string {
  try {
    return decodeURIComponent(uri);
  } catch {
    return uri;
  }
}
