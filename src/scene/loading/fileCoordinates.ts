import { chooseOffset, type Vec3 } from '../../core/georef/modelFrame';

/**
 * Float64 handling of OBJ and PLY vertex positions, so that coordinates far from the origin (UTM
 * eastings and northings) survive. three's OBJLoader and PLYLoader parse each coordinate as a float64 and
 * then store it in a Float32Array, which at a northing of 5,000 km rounds to 0.5 m steps. The fix
 * happens before that store: subtract a rounded float64 offset ({@link chooseOffset}) first, so that
 * float32 only ever holds small model-space numbers. No three.js here: text and typed arrays only.
 */

/** Float64 bounds, min and max per axis. */
export interface Float64Bounds {
  min: Vec3;
  max: Vec3;
}

/**
 * One OBJ vertex line as three's OBJLoader sees it, matched at a line start: after leading whitespace,
 * the token `v`, then the x, y, z tokens (OBJLoader splits each line on whitespace and `parseFloat`s
 * tokens 1 to 3; any colour tokens follow). Lines are what lies between `\n`s, as in OBJLoader.
 */
const OBJ_VERTEX_LINE = /[^\S\n]*v[^\S\n]+(\S+)(?:[^\S\n]+(\S+))?(?:[^\S\n]+(\S+))?/;

/**
 * Calls `visit` with the match of every OBJ vertex line, in file order; with the tokens' `indices` when
 * asked (that costs time).
 */
function forEachObjVertexLine(text: string, withIndices: boolean, visit: (match: RegExpExecArray) => void): void {
  const pattern = new RegExp(OBJ_VERTEX_LINE, withIndices ? 'dy' : 'y');
  // Stepping from line to line with indexOf and trying the sticky pattern only there is several times
  // faster than letting the pattern search the whole text.
  for (let start = 0; start < text.length; ) {
    const end = text.indexOf('\n', start);
    pattern.lastIndex = start;
    const match = pattern.exec(text);
    if (match) visit(match);
    if (end < 0) break;
    start = end + 1;
  }
}

/** OBJLoader joins lines that end in a backslash before it splits; a scan must see the same lines. */
function hasLineContinuation(text: string): boolean {
  return text.includes('\\\n') || text.includes('\\\r\n');
}

/** The text as OBJLoader reads it when it has line continuations (OBJLoader's own two replacements). */
function joinContinuedLines(text: string): string {
  return text.replace(/\r\n/g, '\n').replace(/\\\n/g, '');
}

/**
 * Float64 bounds of every OBJ `v` line's finite coordinates (vertices that no face uses included), or
 * null when there is none. Coordinates are the file's own.
 */
export function objVertexBounds(text: string): Float64Bounds | null {
  const source = hasLineContinuation(text) ? joinContinuedLines(text) : text;
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  let found = false;
  forEachObjVertexLine(source, false, (match) => {
    for (let axis = 0; axis < 3; axis++) {
      const value = Number.parseFloat(match[axis + 1]);
      if (!Number.isFinite(value)) continue;
      found = true;
      if (value < min[axis]) min[axis] = value;
      if (value > max[axis]) max[axis] = value;
    }
  });
  return found ? { min: min as unknown as Vec3, max: max as unknown as Vec3 } : null;
}

/**
 * The OBJ text with `offset` subtracted, in float64, from the x, y, z of every `v` line; everything else
 * (faces, normals, texture coordinates, colour tokens, non-finite coordinates) is kept as written, so
 * that three's OBJLoader then builds the same meshes, in the same vertex order, from small numbers.
 * Each shifted coordinate is written as the shortest decimal that parses back to the same float64.
 */
export function shiftObjVertices(text: string, offset: Vec3): string {
  const source = hasLineContinuation(text) ? joinContinuedLines(text) : text;
  // Joining the pieces in batches keeps the number of live string fragments small on big scans.
  const batches: string[] = [];
  let pieces: string[] = [];
  let cursor = 0;
  forEachObjVertexLine(source, true, (match) => {
    const spans = match.indices as RegExpIndicesArray;
    for (let axis = 0; axis < 3; axis++) {
      const span = spans[axis + 1];
      if (!span) continue;
      const value = Number.parseFloat(match[axis + 1]);
      if (!Number.isFinite(value)) continue;
      pieces.push(source.slice(cursor, span[0]), String(value - offset[axis]));
      cursor = span[1];
    }
    if (pieces.length >= 8192) {
      batches.push(pieces.join(''));
      pieces = [];
    }
  });
  pieces.push(source.slice(cursor));
  batches.push(pieces.join(''));
  return batches.join('');
}

/** Vertex property names that PLYLoader reads as the position (its `findProperty` lists). */
const PLY_POSITION_NAMES = new Set(['x', 'y', 'z', 'px', 'py', 'pz', 'posx', 'posy', 'posz']);
/** Headers longer than this are not looked at (real ones are a few hundred bytes). */
const MAX_PLY_HEADER_BYTES = 1 << 16;

/**
 * An ASCII PLY whose `float` position properties are declared `double` instead, or the bytes as they are
 * (binary PLY, no header found, nothing to change). PLYLoader parses ASCII numbers with `parseFloat`
 * whatever their declared type, but stores `float` properties in a Float32Array and `double` ones in a
 * Float64Array: declared double, the positions reach us as the file wrote them, in vertex order.
 * (Binary `double` positions already arrive as float64; binary `float` ones hold no more than float32.)
 */
export function plyWithDoublePositions(bytes: ArrayBuffer): ArrayBuffer {
  const head = new TextDecoder('latin1').decode(
    new Uint8Array(bytes, 0, Math.min(bytes.byteLength, MAX_PLY_HEADER_BYTES)),
  );
  const end = /end_header(\r\n|\r|\n)/.exec(head);
  if (!end || !/^ply/.test(head)) return bytes;
  const headerLength = end.index + end[0].length;
  const header = head.slice(0, headerLength);
  if (!/(^|[\r\n])\s*format\s+ascii\b/.test(header)) return bytes;
  let element = '';
  let changed = false;
  // Split keeping the separators, so the header keeps its own line endings.
  const parts = header.split(/(\r\n|\r|\n)/);
  for (let i = 0; i < parts.length; i += 2) {
    const words = parts[i].trim().split(/\s+/);
    if (words[0] === 'element') element = words[1] ?? '';
    else if (
      element === 'vertex' &&
      words[0] === 'property' &&
      (words[1] === 'float' || words[1] === 'float32') &&
      PLY_POSITION_NAMES.has(words[2])
    ) {
      parts[i] = `property double ${words[2]}`;
      changed = true;
    }
  }
  if (!changed) return bytes;
  // The header is ASCII, so latin1 characters and bytes correspond one to one.
  const newHeader = new TextEncoder().encode(parts.join(''));
  const out = new Uint8Array(newHeader.length + bytes.byteLength - headerLength);
  out.set(newHeader);
  out.set(new Uint8Array(bytes, headerLength), newHeader.length);
  return out.buffer;
}

/** Float64 bounds of the finite coordinates of xyz triples, or null when there is none. */
export function positionBounds(positions: ArrayLike<number>): Float64Bounds | null {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  let found = false;
  for (let i = 0; i + 2 < positions.length; i += 3) {
    for (let axis = 0; axis < 3; axis++) {
      const value = positions[i + axis];
      if (!Number.isFinite(value)) continue;
      found = true;
      if (value < min[axis]) min[axis] = value;
      if (value > max[axis]) max[axis] = value;
    }
  }
  return found ? { min: min as unknown as Vec3, max: max as unknown as Vec3 } : null;
}

/** The offset {@link chooseOffset} picks for these bounds; [0, 0, 0] for none. */
export function offsetFor(bounds: Float64Bounds | null): Vec3 {
  return bounds ? chooseOffset(bounds.min, bounds.max) : [0, 0, 0];
}

export function isZeroOffset(offset: Vec3): boolean {
  return offset[0] === 0 && offset[1] === 0 && offset[2] === 0;
}

/**
 * Float32 model-space positions: each file-space coordinate (float64, or a float32 or integer that
 * float64 holds exactly) minus `offset`, subtracted in float64, then stored. NaN and infinities stay
 * as they are, for the surface checks to report.
 */
export function shiftedFloat32(positions: ArrayLike<number>, offset: Vec3): Float32Array {
  const out = new Float32Array(positions.length);
  for (let i = 0; i < positions.length; i++) out[i] = positions[i] - offset[i % 3];
  return out;
}
