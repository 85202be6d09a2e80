/**
 * What a dropped or picked file is: a model (with its companions), or a drawing to open — a session file, a
 * bundle ZIP or a strokes CSV. By extension first, then by content where the extension is ambiguous (`.json`,
 * none): a drop of `site.d2v.json` must open the drawing, a drop of `site.gltf` the model.
 *
 * Pure: takes the name and the first bytes.
 */
import { isModelFile } from '../model/modelFormat';

export type FileRole = 'session' | 'bundle' | 'strokes-csv' | 'model';

/** How many leading bytes {@link classifyFile} looks at. */
export const SNIFF_BYTES = 4096;

export function classifyFile(name: string, head: Uint8Array): FileRole {
  const lower = name.toLowerCase();
  if (lower.endsWith('.d2v.json')) return 'session';
  if (lower.endsWith('.zip')) return 'bundle';
  if (lower.endsWith('.csv')) return 'strokes-csv';
  if (isModelFile(lower)) return 'model';
  // A ZIP's local file header.
  if (head[0] === 0x50 && head[1] === 0x4b && head[2] === 0x03 && head[3] === 0x04) return 'bundle';
  const text = new TextDecoder().decode(head.subarray(0, SNIFF_BYTES));
  if (/^\s*\{/.test(text) && text.includes('"draw2vector-session"')) return 'session';
  const firstLine = text.replace(/^\uFEFF/, '').split(/\r?\n/, 1)[0];
  if (/(^|,)"?stroke_id"?(,|$)/.test(firstLine)) return 'strokes-csv';
  // Everything else goes to the model loader, whose messages name unknown formats.
  return 'model';
}

/** Splits a drop into the drawings to open and the model files (a model with its MTL, textures or .bin). */
export function splitDrop<F extends { name: string }>(
  files: readonly F[],
  roles: readonly FileRole[],
): { drawings: { file: F; role: Exclude<FileRole, 'model'> }[]; modelFiles: F[] } {
  const drawings: { file: F; role: Exclude<FileRole, 'model'> }[] = [];
  const modelFiles: F[] = [];
  files.forEach((file, i) => {
    const role = roles[i];
    if (role === 'model') modelFiles.push(file);
    else drawings.push({ file, role });
  });
  return { drawings, modelFiles };
}
