/**
 * DXF layer names: the document's layer names made legal for CAD programs and unique.
 *
 * AutoCAD refuses layer names containing < > / \ " : ; ? * | = ` (and control characters), longer than 255
 * characters, or empty, and treats names case-insensitively ("Faults" and "FAULTS" are one layer).
 */

/** Characters a DXF symbol-table name may not contain (control characters are handled apart). */
const FORBIDDEN = /[<>/\\":;?*|=`]/g;

/** The longest name AutoCAD accepts. */
export const MAX_LAYER_NAME_LENGTH = 255;

/** Names a document layer may not take: layer 0 always exists, Defpoints is AutoCAD's non-plotting layer. */
const RESERVED = ['0', 'defpoints'];

/**
 * A DXF-legal form of `name`: forbidden characters become "_", surrounding spaces are trimmed, an empty result
 * becomes "Layer", and it is cut to {@link MAX_LAYER_NAME_LENGTH} characters (whole code points).
 */
export function sanitizeLayerName(name: string): string {
  const cleaned = withoutControlCharacters(name).replace(FORBIDDEN, '_').trim();
  return truncate(cleaned === '' ? 'Layer' : cleaned, MAX_LAYER_NAME_LENGTH);
}

/**
 * Hands out unique DXF layer names, case-insensitively, in the order asked: the first "Faults" stays
 * "Faults"; another layer whose name is the same but for case ("faults"), or becomes the same once
 * sanitized or cut to length, gets "faults_2", then "_3" and so on. The same source name always gets the
 * same DXF name.
 */
export class LayerNameAllocator {
  private readonly bySource = new Map<string, string>();
  private readonly taken = new Set<string>(RESERVED);

  /** The DXF name for the document layer `source` (plus an optional `suffix` such as "_freehand"). */
  nameFor(source: string, suffix = ''): string {
    const key = `${suffix}\u0000${source}`;
    const known = this.bySource.get(key);
    if (known !== undefined) return known;
    const base = sanitizeLayerName(sanitizeLayerName(source) + suffix);
    let name = base;
    for (let n = 2; this.taken.has(name.toLowerCase()); n++) {
      const tail = `_${n}`;
      name = truncate(base, MAX_LAYER_NAME_LENGTH - tail.length) + tail;
    }
    this.taken.add(name.toLowerCase());
    this.bySource.set(key, name);
    return name;
  }
}

/** Control characters (C0 and DEL) as "_": a DXF value is one line, and CAD programs refuse the rest. */
function withoutControlCharacters(text: string): string {
  let out = '';
  for (const char of text) {
    const code = char.charCodeAt(0);
    out += code < 0x20 || code === 0x7f ? '_' : char;
  }
  return out;
}

function truncate(text: string, maxLength: number): string {
  if (text.length <= maxLength) return text;
  // Cut by code points so that a surrogate pair is never split.
  let out = '';
  for (const char of text) {
    if (out.length + char.length > maxLength) break;
    out += char;
  }
  return out;
}
