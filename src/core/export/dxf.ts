/**
 * DXF export for CAD: every curve as a 3D polyline in world coordinates (`georef/modelFrame.ts`: east-north-up,
 * Z up, plus the georeference origin), on a layer named after its document layer, in its colour.
 *
 * Written with `@tarikjabiri/dxf` (maintained, MIT): an ASCII DXF of version AC1021 (AutoCAD 2007; UTF-8
 * text, so layer names keep their accents) with the header, classes, tables (VPORT, LTYPE, LAYER, STYLE,
 * VIEW, UCS, APPID, DIMSTYLE, BLOCK_RECORD), blocks, entities and objects sections, handles and owners.
 *
 * - A curve is a POLYLINE with flag 8 (3D polyline), VERTEX entities with flag 32 and a SEQEND: what AutoCAD,
 *   GDAL/OGR (QGIS) and CloudCompare read as a 3D line. (LWPOLYLINE holds one elevation, so it is 2D.)
 *   A closed curve sets flag 1 and does not repeat its first point.
 * - Colour on each entity: the nearest AutoCAD Color Index (group 62) for readers that know only those, and
 *   the exact true colour (group 420, 0xRRGGBB). The layer table entry carries a colour too. (The library
 *   writes 420 before 62; readers that keep the last colour group, such as npm `dxf-parser`, report the ACI.)
 * - Coordinates are float64 all the way and written with {@link DXF_DECIMALS} decimals, in plain notation.
 *
 * Pure: no three.js, no DOM.
 */
import { aciHex, DxfWriter, type Polyline, PolylineFlags, Units } from '@tarikjabiri/dxf';
import { rgbBytes } from '../document/color';
import { type ModelFrame, modelToWorld } from '../georef/modelFrame';
import {
  checkPolyline,
  type ExportCurve,
  type ExportRgb,
  type ExportStroke,
  repeatsFirstPoint,
} from './exportGeometry';
import { LayerNameAllocator } from './layerNames';

/**
 * Decimals of coordinates: 1e-6 units (µm for metres) at any magnitude, 13 significant digits at a UTM
 * northing of 5,000 km. At most 6 so that no coordinate is ever written in exponent notation.
 */
export const DXF_DECIMALS = 6;

/** Suffix of the layer a document layer's freehand strokes go on. */
export const FREEHAND_LAYER_SUFFIX = '_freehand';

export interface DxfOptions {
  /**
   * Whether world units are metres ($INSUNITS 6) or unknown ($INSUNITS 0, unitless). Default: metres when the
   * frame is georeferenced (every built-in CRS is in metres), unitless otherwise.
   */
  metres?: boolean;
  /** Colour of each document layer (by name) for the LAYER table. Default: the colour of its first curve. */
  layerColors?: ReadonlyMap<string, ExportRgb>;
}

/** One DXF layer as written: the document layer it stands for and its DXF name. */
export interface DxfLayerName {
  source: string;
  freehand: boolean;
  name: string;
}

/**
 * Writes `curves` (and, when `strokes` is not null, the freehand strokes on "<layer>_freehand" layers) as a
 * DXF file. Points are model space; they are written in world space through `frame`. A stroke with fewer than
 * 2 samples is left out (a polyline needs two vertices).
 *
 * Throws an Error naming the curve or stroke when its points are not a polyline (length not a multiple of 3,
 * fewer than 2 points for a curve, a non-finite coordinate).
 */
export function writeDxf(
  curves: readonly ExportCurve[],
  strokes: readonly ExportStroke[] | null,
  frame: ModelFrame,
  options: DxfOptions = {},
): string {
  return buildDxf(curves, strokes, frame, options).text;
}

/** {@link writeDxf}, also telling which DXF layer name each document layer got. */
export function buildDxf(
  curves: readonly ExportCurve[],
  strokes: readonly ExportStroke[] | null,
  frame: ModelFrame,
  options: DxfOptions = {},
): { text: string; layers: DxfLayerName[] } {
  for (const c of curves) checkPolyline(c.points, 2, `writeDxf: curve "${c.id}"`);
  for (const s of strokes ?? []) checkPolyline(s.points, 0, `writeDxf: stroke "${s.id}"`);

  const dxf = new DxfWriter();
  const metres = options.metres ?? frame.georeference !== null;
  dxf.setUnits(metres ? Units.Meters : Units.Unitless);

  const names = new LayerNameAllocator();
  const layers: DxfLayerName[] = [];
  const layerFor = (source: string, freehand: boolean, firstColor: ExportRgb): string => {
    const suffix = freehand ? FREEHAND_LAYER_SUFFIX : '';
    const known = layers.find((l) => l.source === source && l.freehand === freehand);
    if (known) return known.name;
    const name = names.nameFor(source, suffix);
    const rgb = rgbBytes(options.layerColors?.get(source) ?? firstColor);
    const layer = dxf.addLayer(name, nearestAci(rgb), 'Continuous');
    layer.trueColor = trueColor(rgb);
    layers.push({ source, freehand, name });
    return name;
  };

  const world = new Float64Array(3);
  const addPolyline = (points: Float64Array, closed: boolean, layerName: string, color: ExportRgb) => {
    const count = points.length / 3 - (closed && repeatsFirstPoint(points) ? 1 : 0);
    const vertices = [];
    for (let i = 0; i < count; i++) {
      modelToWorld(frame, points[i * 3], points[i * 3 + 1], points[i * 3 + 2], world);
      vertices.push({ point: { x: fixed(world[0]), y: fixed(world[1]), z: fixed(world[2]) } });
    }
    const rgb = rgbBytes(color);
    const polyline = dxf.addPolyline3D(vertices, {
      layerName,
      flags: PolylineFlags.Polyline3D | (closed ? PolylineFlags.Closed : 0),
      colorNumber: nearestAci(rgb),
      // The library's option is typed as text; group 420 holds the 24-bit value as a decimal integer.
      trueColor: String(trueColor(rgb)),
    });
    ownVertices(polyline, layerName);
  };

  for (const curve of curves) {
    addPolyline(curve.points, curve.closed, layerFor(curve.layer, false, curve.color), curve.color);
  }
  for (const stroke of strokes ?? []) {
    if (stroke.points.length < 6) continue;
    addPolyline(stroke.points, false, layerFor(stroke.layer, true, stroke.color), stroke.color);
  }
  return { text: `${dxf.stringify()}\n`, layers };
}

/**
 * The AutoCAD Color Index (1…255) nearest to an sRGB colour given as 0..255 bytes, by a perceptually weighted
 * RGB distance ("redmean"), so that readers without true colour still show about the right hue. Exact
 * matches win: pure red is 1, white 7.
 */
export function nearestAci(rgb: readonly [number, number, number]): number {
  let best = 7;
  let bestDistance = Number.POSITIVE_INFINITY;
  for (const [index, [r, g, b]] of ACI_PALETTE) {
    const meanRed = (rgb[0] + r) / 2;
    const dr = rgb[0] - r;
    const dg = rgb[1] - g;
    const db = rgb[2] - b;
    const distance = (2 + meanRed / 256) * dr * dr + 4 * dg * dg + (2 + (255 - meanRed) / 256) * db * db;
    if (distance < bestDistance) {
      best = index;
      bestDistance = distance;
    }
  }
  return best;
}

/** Group 420's value for 0..255 bytes: 0xRRGGBB. */
export function trueColor(rgb: readonly [number, number, number]): number {
  return (rgb[0] << 16) | (rgb[1] << 8) | rgb[2];
}

/** ACI 1…255 and their RGB, from the library's standard palette (index 0 is ByBlock, 256 ByLayer). */
const ACI_PALETTE: ReadonlyArray<readonly [number, readonly [number, number, number]]> = Array.from(
  { length: 255 },
  (_, i) => {
    const hex = Number.parseInt(aciHex(i + 1), 16);
    return [i + 1, [(hex >> 16) & 255, (hex >> 8) & 255, hex & 255]] as const;
  },
);

/** `value` rounded to {@link DXF_DECIMALS} decimals; its shortest decimal form then has no exponent. */
function fixed(value: number): number {
  const rounded = Number(value.toFixed(DXF_DECIMALS));
  return rounded === 0 ? 0 : rounded; // no "-0"
}

/**
 * The library leaves vertices on layer 0 without an owner; AutoCAD writes them on the polyline's layer, owned
 * by the polyline. Do the same, so that freezing layer 0 or a strict reader sees what AutoCAD would write.
 */
function ownVertices(polyline: Polyline, layerName: string): void {
  for (const vertex of polyline.vertices) {
    vertex.layerName = layerName;
    vertex.ownerBlockRecord = polyline.handle;
  }
}
