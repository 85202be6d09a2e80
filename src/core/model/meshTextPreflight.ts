/**
 * Checks of OBJ and PLY files before three's loaders parse them: the text encoding (UTF-16 with a byte-order
 * mark is read as such; three's loaders expect UTF-8), a PLY header's element counts against
 * {@link parseLimits} and against the data that follows (PLYLoader reads as many elements as the header says,
 * wherever they end), and an OBJ's face count. Problems are thrown as {@link ModelFileProblem}s worded to
 * follow "<file>: ". Pure: no three.js, no DOM.
 */
import { ModelFileProblem } from './gltfPreflight';
import { count, MAX_TRIANGLES, MAX_VERTICES } from './parseLimits';

export type TextEncoding = 'utf-8' | 'utf-16le' | 'utf-16be';

/** The encoding a byte-order mark gives (UTF-8 without one). */
export function textEncodingOf(bytes: Uint8Array): TextEncoding {
  if (bytes.length >= 2 && bytes[0] === 0xff && bytes[1] === 0xfe) return 'utf-16le';
  if (bytes.length >= 2 && bytes[0] === 0xfe && bytes[1] === 0xff) return 'utf-16be';
  return 'utf-8';
}

/** The file as text, in the encoding its byte-order mark gives, without the mark. */
export function decodeModelText(bytes: ArrayBuffer): string {
  const u8 = new Uint8Array(bytes);
  return new TextDecoder(textEncodingOf(u8)).decode(u8); // TextDecoder drops the mark itself
}

/** An OBJ's triangles as OBJLoader will make them (a face of n corners is n − 2), refused beyond the limit. */
export function checkObjSize(text: string): void {
  let triangles = 0;
  let vertices = 0;
  let at = 0;
  while (at < text.length) {
    let end = text.indexOf('\n', at);
    if (end < 0) end = text.length;
    let i = at;
    while (i < end && (text.charCodeAt(i) === 0x20 || text.charCodeAt(i) === 0x09)) i++;
    const c = text.charCodeAt(i);
    const next = text.charCodeAt(i + 1);
    if ((c === 0x66 /* f */ || c === 0x76) /* v */ && (next === 0x20 || next === 0x09)) {
      if (c === 0x76) vertices++;
      else {
        let corners = 0;
        let inToken = false;
        for (let k = i + 1; k < end; k++) {
          const space = text.charCodeAt(k) <= 0x20;
          if (!space && !inToken) corners++;
          inToken = !space;
        }
        triangles += Math.max(0, corners - 2);
      }
    }
    at = end + 1;
  }
  if (triangles > MAX_TRIANGLES) {
    throw new ModelFileProblem(
      `has ${count(triangles)} triangles; at most ${count(MAX_TRIANGLES)} can be loaded (decimate it first)`,
    );
  }
  if (vertices > MAX_VERTICES) {
    throw new ModelFileProblem(
      `has ${count(vertices)} vertices; at most ${count(MAX_VERTICES)} can be loaded (decimate it first)`,
    );
  }
}

/** Bytes of each PLY scalar type. */
const PLY_TYPES: Record<string, number> = {
  char: 1,
  uchar: 1,
  int8: 1,
  uint8: 1,
  short: 2,
  ushort: 2,
  int16: 2,
  uint16: 2,
  int: 4,
  uint: 4,
  int32: 4,
  uint32: 4,
  float: 4,
  float32: 4,
  double: 8,
  float64: 8,
};

interface PlyProperty {
  /** Bytes of a scalar, or of the list's count. */
  size: number;
  /** Bytes of each list item; 0 for a scalar. */
  itemSize: number;
  /** The list count's type (lists only). */
  countType: string;
}

interface PlyElement {
  name: string;
  count: number;
  properties: PlyProperty[];
}

/** Where a PLY header ends is looked for in the first bytes only (as fileCoordinates.ts does). */
const MAX_PLY_HEADER_BYTES = 1 << 16;

/**
 * Checks a PLY file: its header (format, element counts, property types), the limits, and that the data
 * holds exactly the elements the header declares (walking it as PLYLoader will, without allocating).
 */
export function checkPly(bytes: ArrayBuffer): void {
  const u8 = new Uint8Array(bytes);
  const head = new TextDecoder('latin1').decode(u8.subarray(0, Math.min(u8.length, MAX_PLY_HEADER_BYTES)));
  if (!head.startsWith('ply')) throw new ModelFileProblem('is not a PLY file: it does not start with "ply"');
  const end = /(^|[\r\n])end_header(\r\n|\r|\n)/.exec(head);
  if (!end) {
    throw new ModelFileProblem(
      `has no "end_header" line in its first ${count(MAX_PLY_HEADER_BYTES)} bytes: its header is cut off or it is not a PLY file`,
    );
  }
  const bodyStart = end.index + end[0].length;
  let format = '';
  const elements: PlyElement[] = [];
  for (const raw of head.slice(0, end.index).split(/\r\n|\r|\n/)) {
    const words = raw.trim().split(/\s+/);
    if (words[0] === 'format') format = words[1] ?? '';
    else if (words[0] === 'element') {
      const n = words[2] ?? '';
      if (!/^\d{1,15}$/.test(n)) {
        throw new ModelFileProblem(
          `its header gives the element "${(words[1] ?? '').slice(0, 40)}" an invalid count ("${n.slice(0, 40)}")`,
        );
      }
      elements.push({ name: words[1] ?? '', count: Number(n), properties: [] });
    } else if (words[0] === 'property') {
      const element = elements[elements.length - 1];
      if (!element) throw new ModelFileProblem('its header has a property before any element');
      const list = words[1] === 'list';
      const type = list ? words[3] : words[1];
      const countType = list ? words[2] : '';
      if (!PLY_TYPES[type] || (list && !PLY_TYPES[countType])) {
        throw new ModelFileProblem(
          `its header gives the element "${element.name}" a property of unknown type ("${raw.trim().slice(0, 60)}")`,
        );
      }
      element.properties.push({
        size: list ? PLY_TYPES[countType] : PLY_TYPES[type],
        itemSize: list ? PLY_TYPES[type] : 0,
        countType,
      });
    }
  }
  if (format !== 'ascii' && format !== 'binary_little_endian' && format !== 'binary_big_endian') {
    throw new ModelFileProblem(
      `its header gives an unknown format ("${format.slice(0, 40)}"): PLY files are ascii, binary_little_endian or binary_big_endian`,
    );
  }
  for (const e of elements) {
    if (e.name === 'vertex' && e.count > MAX_VERTICES) {
      throw new ModelFileProblem(`declares ${count(e.count)} vertices; at most ${count(MAX_VERTICES)} can be loaded`);
    }
    if (e.name === 'face' && e.count > MAX_TRIANGLES) {
      throw new ModelFileProblem(
        `declares ${count(e.count)} faces; at most ${count(MAX_TRIANGLES)} triangles can be loaded`,
      );
    }
  }
  const body = u8.subarray(bodyStart);
  const walk =
    format === 'ascii' ? walkAscii(body, elements) : walkBinary(body, elements, format === 'binary_little_endian');
  if (walk.ended) {
    const e = walk.ended;
    throw new ModelFileProblem(
      `could not be read as PLY: the file is truncated or corrupt (its data ends in ${elementName(e.element.name)} ${count(e.index + 1)} of the ${count(e.element.count)} its header declares)`,
    );
  }
  if (walk.problem) throw new ModelFileProblem(`could not be read as PLY: ${walk.problem}`);
  if (walk.extra > 0) {
    const declared = elements
      .map((e) => `${count(e.count)} ${e.name === 'vertex' ? 'vertices' : `${elementName(e.name)}s`}`)
      .join(' and ');
    throw new ModelFileProblem(
      `has ${count(walk.extra)} ${format === 'ascii' ? 'more values' : 'more bytes'} after the ${declared} its header declares: the element counts in its header are wrong`,
    );
  }
}

function elementName(name: string): string {
  return JSON.stringify(name.slice(0, 40)) === `"${name.slice(0, 40)}"` ? name.slice(0, 40) : 'element';
}

interface Walk {
  /** Where the data ran out. */
  ended: { element: PlyElement; index: number } | null;
  problem: string | null;
  /** Values (ASCII) or bytes (binary) after the last declared element. */
  extra: number;
}

function walkBinary(body: Uint8Array, elements: PlyElement[], little: boolean): Walk {
  const view = new DataView(body.buffer, body.byteOffset, body.byteLength);
  let at = 0;
  for (const element of elements) {
    const fixed = element.properties.every((p) => p.itemSize === 0);
    if (fixed) {
      const size = element.properties.reduce((s, p) => s + p.size, 0);
      if (at + size * element.count > body.length) {
        return {
          ended: { element, index: Math.floor((body.length - at) / Math.max(1, size)) },
          problem: null,
          extra: 0,
        };
      }
      at += size * element.count;
      continue;
    }
    for (let i = 0; i < element.count; i++) {
      for (const p of element.properties) {
        if (at + p.size > body.length) return { ended: { element, index: i }, problem: null, extra: 0 };
        if (p.itemSize === 0) {
          at += p.size;
          continue;
        }
        const n = readCount(view, at, p, little);
        if (n < 0) {
          return {
            ended: null,
            problem: `${elementName(element.name)} ${count(i + 1)} has a negative list length (${n})`,
            extra: 0,
          };
        }
        at += p.size + n * p.itemSize;
      }
      if (at > body.length) return { ended: { element, index: i }, problem: null, extra: 0 };
    }
  }
  return { ended: null, problem: null, extra: body.length - at };
}

function readCount(view: DataView, at: number, p: PlyProperty, little: boolean): number {
  switch (p.countType) {
    case 'char':
    case 'int8':
      return view.getInt8(at);
    case 'uchar':
    case 'uint8':
      return view.getUint8(at);
    case 'short':
    case 'int16':
      return view.getInt16(at, little);
    case 'ushort':
    case 'uint16':
      return view.getUint16(at, little);
    case 'int':
    case 'int32':
      return view.getInt32(at, little);
    case 'uint':
    case 'uint32':
      return view.getUint32(at, little);
    default:
      return -1; // a float count: PLYLoader would read nonsense
  }
}

/** Walks whitespace-separated values as PLYLoader's ASCII reader takes them (lines do not matter to it). */
function walkAscii(body: Uint8Array, elements: PlyElement[]): Walk {
  let at = 0;
  const n = body.length;
  /** Moves past the next value; false at the end of the data. */
  const skip = (): boolean => {
    while (at < n && body[at] <= 0x20) at++;
    if (at >= n) return false;
    while (at < n && body[at] > 0x20) at++;
    return true;
  };
  const readInteger = (): number | null => {
    while (at < n && body[at] <= 0x20) at++;
    if (at >= n) return null;
    const start = at;
    while (at < n && body[at] > 0x20) at++;
    const value = Number(String.fromCharCode(...body.subarray(start, Math.min(at, start + 24))));
    return Number.isInteger(value) ? value : Number.NaN;
  };
  for (const element of elements) {
    for (let i = 0; i < element.count; i++) {
      for (const p of element.properties) {
        if (p.itemSize === 0) {
          if (!skip()) return { ended: { element, index: i }, problem: null, extra: 0 };
          continue;
        }
        const length = readInteger();
        if (length === null) return { ended: { element, index: i }, problem: null, extra: 0 };
        if (!(length >= 0)) {
          return {
            ended: null,
            problem: `${elementName(element.name)} ${count(i + 1)} has an invalid list length`,
            extra: 0,
          };
        }
        for (let k = 0; k < length; k++) if (!skip()) return { ended: { element, index: i }, problem: null, extra: 0 };
      }
    }
  }
  let extra = 0;
  while (skip()) extra++;
  return { ended: null, problem: null, extra };
}
