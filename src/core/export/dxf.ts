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
 * - Orientation (`orientation/curveOrientation.ts`, in the frame's up and north): each curve's POLYLINE carries
 *   XDATA of the application {@link DXF_APP_NAME} (registered in the APPID table): `key=value` strings
 *   (group 1000) `curve_id=…` and the curves.csv orientation columns (`dip_deg=60`, `dip_direction_deg=98`,
 *   `planarity=…`, `linearity=…`, `plane_strength=…`, `orientation_note=…`: the reason when there is no plane),
 *   as AutoCAD's XDLIST, ezdxf and npm `dxf-parser` (`extendedData.customStrings`) read them. A curve with a
 *   plane also gets a TEXT label "60/098" (dip/dip direction) at its middle, on its layer and in its colour.
 *
 * Pure: no three.js, no DOM.
 */
import {
  AppIdFlags,
  aciHex,
  type Dxfier,
  DxfWriter,
  Polyline,
  PolylineFlags,
  TextHorizontalAlignment,
  TextVerticalAlignment,
  Units,
} from '@tarikjabiri/dxf';
import { rgbBytes } from '../document/color';
import { type ModelFrame, modelToWorld } from '../georef/modelFrame';
import {
  type CurveOrientation,
  curveOrientation,
  ORIENTATION_COLUMNS,
  orientationAxesOf,
  orientationFields,
  orientationLabel,
} from '../orientation/curveOrientation';
import type { OrientationAxes } from '../orientation/planeFit';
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

/** The XDATA application name of the curves' orientation. */
export const DXF_APP_NAME = 'DRAW2VECTOR';

/** Height of the orientation labels as a fraction of the diagonal of all the curves' world bounding box. */
export const DXF_LABEL_HEIGHT_FRACTION = 0.02;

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
  /** Up and north in model space for dip and dip direction. Default: `orientationAxesOf(frame)`. */
  orientationAxes?: OrientationAxes;
  /** Write a "dip/dip direction" TEXT at the middle of each curve that has a plane. @default true */
  orientationLabels?: boolean;
  /** Height of those labels, world units. Default: {@link DXF_LABEL_HEIGHT_FRACTION} of the curves' extent. */
  labelHeight?: number;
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
  /** The POLYLINE of `points`, with XDATA when `xdata` writes some. */
  const addPolyline = (
    points: Float64Array,
    closed: boolean,
    layerName: string,
    color: ExportRgb,
    xdata?: readonly string[],
  ) => {
    const count = points.length / 3 - (closed && repeatsFirstPoint(points) ? 1 : 0);
    const vertices = [];
    for (let i = 0; i < count; i++) {
      modelToWorld(frame, points[i * 3], points[i * 3 + 1], points[i * 3 + 2], world);
      vertices.push({ point: { x: fixed(world[0]), y: fixed(world[1]), z: fixed(world[2]) } });
    }
    const rgb = rgbBytes(color);
    const polyline = new PolylineWithXData(vertices, {
      layerName,
      flags: PolylineFlags.Polyline3D | (closed ? PolylineFlags.Closed : 0),
      colorNumber: nearestAci(rgb),
      // The library's option is typed as text; group 420 holds the 24-bit value as a decimal integer.
      trueColor: String(trueColor(rgb)),
    });
    if (xdata) polyline.setXData(DXF_APP_NAME, xdata);
    dxf.modelSpace.addEntity(polyline);
    ownVertices(polyline, layerName);
  };

  const axes = options.orientationAxes ?? orientationAxesOf(frame);
  const labels = options.orientationLabels ?? true;
  const labelHeight = options.labelHeight ?? DXF_LABEL_HEIGHT_FRACTION * worldExtent(curves, frame);
  if (curves.length > 0) dxf.tables.addAppId(DXF_APP_NAME, AppIdFlags.None);
  for (const curve of curves) {
    const layerName = layerFor(curve.layer, false, curve.color);
    const orientation = curveOrientation(curve.points, axes, curve.surfaceNormal ?? null);
    addPolyline(curve.points, curve.closed, layerName, curve.color, orientationXData(curve.id, orientation));
    const label = labels ? orientationLabel(orientation) : null;
    if (label !== null && labelHeight > 0) {
      const at = worldMidpoint(curve.points, frame);
      const rgb = rgbBytes(curve.color);
      const point = { x: fixed(at[0]), y: fixed(at[1]), z: fixed(at[2]) };
      dxf.addText(point, labelHeight, label, {
        layerName,
        colorNumber: nearestAci(rgb),
        trueColor: String(trueColor(rgb)),
        // Centred on the curve's middle: with these alignments CAD places the text by the second point.
        horizontalAlignment: TextHorizontalAlignment.Center,
        verticalAlignment: TextVerticalAlignment.Middle,
        secondAlignmentPoint: point,
      });
    }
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

/** The orientation as XDATA strings: `curve_id=…`, then each curves.csv orientation column as `name=value`. */
function orientationXData(curveId: string, orientation: CurveOrientation): string[] {
  const fields = orientationFields(orientation);
  return [`curve_id=${curveId}`, ...ORIENTATION_COLUMNS.map((column) => `${column}=${fields[column]}`)];
}

/** The diagonal of the world bounding box of every curve point (0 when there are none). */
function worldExtent(curves: readonly ExportCurve[], frame: ModelFrame): number {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  const world = new Float64Array(3);
  for (const { points } of curves) {
    for (let i = 0; i + 2 < points.length; i += 3) {
      modelToWorld(frame, points[i], points[i + 1], points[i + 2], world);
      for (let k = 0; k < 3; k++) {
        if (world[k] < min[k]) min[k] = world[k];
        if (world[k] > max[k]) max[k] = world[k];
      }
    }
  }
  const d = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
  return Number.isFinite(d) ? d : 0;
}

/** The world point halfway along the polyline (model-space `points`, at least one). */
function worldMidpoint(points: Float64Array, frame: ModelFrame): Float64Array {
  const n = points.length / 3;
  let total = 0;
  for (let i = 1; i < n; i++) total += segmentLength(points, i);
  let along = total / 2;
  let i = 1;
  while (i < n - 1 && along > segmentLength(points, i)) along -= segmentLength(points, i++);
  const length = n > 1 ? segmentLength(points, i) : 0;
  const t = length > 0 ? Math.min(1, along / length) : 0;
  const a = 3 * Math.max(0, i - 1);
  const b = 3 * Math.min(i, n - 1);
  const out = new Float64Array(3);
  modelToWorld(
    frame,
    points[a] + t * (points[b] - points[a]),
    points[a + 1] + t * (points[b + 1] - points[a + 1]),
    points[a + 2] + t * (points[b + 2] - points[a + 2]),
    out,
  );
  return out;
}

/** Length of the segment from point i − 1 to point i. */
function segmentLength(points: Float64Array, i: number): number {
  const a = 3 * (i - 1);
  const b = 3 * i;
  return Math.hypot(points[b] - points[a], points[b + 1] - points[a + 1], points[b + 2] - points[a + 2]);
}

/** XDATA strings (group 1000) are at most 255 characters; longer text goes on in the next one. */
const XDATA_STRING_LENGTH = 255;

/**
 * A 3D POLYLINE with XDATA strings of one application, written where DXF wants them: after the POLYLINE's own
 * groups, before its first VERTEX. (The library writes an entity's XDATA after its own groups, which for a
 * POLYLINE already include the VERTEX entities and the SEQEND, so a reader would give that XDATA to the SEQEND;
 * and its ExtendedData.string drops the last character of every string, @tarikjabiri/dxf 2.9.0.)
 */
class PolylineWithXData extends Polyline {
  #xdata: { appName: string; strings: string[] } | null = null;

  /** XDATA of `appName` (it must be in the APPID table): these strings, as 1000 groups. */
  setXData(appName: string, strings: readonly string[]): void {
    this.#xdata = { appName, strings: [...strings] };
  }

  protected override dxfyChild(dx: Dxfier): void {
    const start = dx.lines.length;
    super.dxfyChild(dx);
    if (!this.#xdata) return;
    const groups: (string | number)[] = [1001, this.#xdata.appName];
    for (const text of this.#xdata.strings) {
      const chars = [...text]; // code points: a chunk never splits a surrogate pair
      for (let i = 0; i < Math.max(1, chars.length); i += XDATA_STRING_LENGTH) {
        groups.push(1000, chars.slice(i, i + XDATA_STRING_LENGTH).join(''));
      }
    }
    // Lines are (code, value) pairs: the first group 0 after the start is the first VERTEX.
    let at = start;
    while (at < dx.lines.length && dx.lines[at] !== 0) at += 2;
    dx.lines.splice(at, 0, ...groups);
  }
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
