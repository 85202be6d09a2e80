import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import type { CliOutput } from '../../src/cli/io';
import { loadModelFile } from '../../src/cli/loadModelFile';
import { metricsCommand } from '../../src/cli/metricsCommand';
import { readZip } from '../../src/core/bundle/zipBundle';
import { coordinateDecimals } from '../../src/core/csv/numberFormat';
import { parseStrokesCsv } from '../../src/core/csv/parseStrokesCsv';
import { keyIndexOf } from '../../src/core/curves/keyIndex';
import { DrawingDocument } from '../../src/core/document/DrawingDocument';
import { S, SampleBuffer } from '../../src/core/document/samples';
import { plainFrame } from '../../src/core/georef/modelFrame';
import { metricsPairsOfDocument } from '../../src/core/metrics/documentPairs';
import { buildMetricsReport, metricsReportJson } from '../../src/core/metrics/report';
import { orientationAxesOf } from '../../src/core/orientation/curveOrientation';
import { createSurfacePoint } from '../../src/core/surface/SurfaceQuery';
import { vectorizeStroke } from '../../src/core/vectorize/vectorizeStroke';
import { BvhSurfaceQuery } from '../../src/scene/surface/BvhSurfaceQuery';
import { runExportJob } from '../../src/workers/exportJob';
import { icosphere, meshToObj, terrainGrid } from '../helpers/meshes';

/**
 * The export worker's job on a real document drawn on a real mesh: its strokes CSV read back by
 * `draw2vector metrics --model --json` gives exactly the app's metrics.json, and Export all zips every format.
 */
const dir = mkdtempSync(join(tmpdir(), 'd2v-export-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));

async function sphereDrawing() {
  const modelPath = join(dir, 'sphere.obj');
  writeFileSync(modelPath, meshToObj(icosphere(4, 1, 0)));
  const loaded = await loadModelFile(modelPath);
  const surface = BvhSurfaceQuery.fromModel(loaded.model);
  const D = loaded.diagonal;
  const doc = new DrawingDocument();
  const layerId = doc.activeLayerId;
  const hit = createSurfacePoint();
  const strokes: [string, (t: number) => [number, number, number], number][] = [
    ['arc', (t) => [Math.sin(-1 + 2 * t), 0.02 * Math.sin(30 * t), Math.cos(-1 + 2 * t)], 70],
    ['ring', (t) => [0.9 * Math.cos(2 * Math.PI * t), 0.9 * Math.sin(2 * Math.PI * t), 0.45], 90],
  ];
  for (const [, at, n] of strokes) {
    const buffer = new SampleBuffer(n);
    const points = new Float64Array(3 * n);
    const rays = new Float64Array(3 * n);
    for (let i = 0; i < n; i++) {
      const [x, y, z] = at(i / (n - 1));
      const r = Math.hypot(x, y, z);
      surface.closestPoint((2 * x) / r, (2 * y) / r, (2 * z) / r, Infinity, hit);
      const b = buffer.appendSlot();
      const d = buffer.raw;
      d.set([hit.x, hit.y, hit.z, hit.nx, hit.ny, hit.nz, Number.NaN, Number.NaN], b);
      d.set(
        [(2 * x) / r, (2 * y) / r, (2 * z) / r, -x / r, -y / r, -z / r, 16 * i, 0.5, hit.mesh, hit.face, 0],
        b + S.ox,
      );
      points.set([hit.x, hit.y, hit.z], 3 * i);
      rays.set([-x / r, -y / r, -z / r], 3 * i);
    }
    const stroke = doc.createId('stroke');
    doc.apply({
      type: 'addStroke',
      stroke: {
        id: stroke,
        layerId,
        color: [1, 0, 0],
        radius: 0.02,
        projection: 'spraycan',
        device: 'mouse',
        samples: buffer.toArray(),
      },
    });
    const curve = vectorizeStroke({ points, rayDirections: rays, normals: null }, surface, {}, D);
    doc.apply({
      type: 'addCurve',
      curve: {
        layerId,
        color: [0, 1, 0],
        width: 3,
        closed: curve.closed,
        smoothing: 'catmull-rom',
        keys: curve.keys,
        points: curve.curve,
        keyIndex: keyIndexOf(curve.keys, curve.curve, 1e-9 * D),
        sourceStrokeId: stroke,
      },
    });
  }
  return { doc, loaded, surface, D, modelPath };
}

describe('the export job', () => {
  it("writes a strokes CSV whose metrics, as the CLI computes them with --model, are the app's metrics.json", async () => {
    const { doc, loaded, surface, D, modelPath } = await sphereDrawing();
    const result = runExportJob({
      snapshot: doc.getSnapshot(),
      frame: plainFrame('z'),
      modelName: 'sphere.obj',
      units: null,
      diagonal: D,
      includeHidden: false,
      freehandInDxf: false,
      areas: {},
      date: Date.UTC(2026, 11, 18, 12),
      formats: ['strokes-csv'],
      zip: null,
    });
    const [csv] = result.files;
    expect(csv.name).toBe('sphere_2026-12-18_strokes.csv');
    const csvPath = join(dir, csv.name);
    writeFileSync(csvPath, csv.data);
    let stdout = '';
    const io: CliOutput = {
      out: (t) => {
        stdout += `${t}\n`;
      },
      err: () => {},
    };
    await metricsCommand({ freehand: csvPath, vector: csvPath, model: modelPath, json: true }, io);

    // The app's side, as ExportController.metricsFiles builds it.
    const pairs = metricsPairsOfDocument(doc.getStrokes(), doc.getCurves(), {
      offset: [0, 0, 0],
      decimals: coordinateDecimals(D),
    });
    const report = buildMetricsReport(pairs, {
      modelDiagonal: loaded.diagonal,
      diagonalSource: 'model',
      modelName: modelPath,
      units: loaded.model.units,
      surface,
      surfaceOffset: [0, 0, 0],
      orientationAxes: orientationAxesOf(loaded.model.frame),
      freehandFile: csvPath,
      vectorFile: csvPath,
    });
    const cli = JSON.parse(stdout);
    const app = JSON.parse(metricsReportJson(report));
    // Same strokes (the CSV shares each curve's id with its stroke), same figures.
    expect(app.strokes.map((s: { id: string }) => s.id)).toEqual(cli.strokes.map((s: { id: string }) => s.id));
    expect(app.total).toEqual(cli.total);
    expect(app).toEqual(cli);
  });

  it('zips every text format with the files it is given, and says what it left out', async () => {
    const { doc, D } = await sphereDrawing();
    const result = runExportJob({
      snapshot: doc.getSnapshot(),
      frame: plainFrame('z'),
      modelName: 'sphere.obj',
      units: null,
      diagonal: D,
      includeHidden: true,
      freehandInDxf: true,
      areas: {},
      date: Date.UTC(2026, 11, 18, 12),
      formats: ['strokes-csv', 'curves-csv', 'dxf', 'geojson'],
      zip: { name: 'sphere.zip', extraFiles: [{ name: 'metrics.json', data: new TextEncoder().encode('{}') }] },
    });
    expect(result.files.map((f) => f.name)).toEqual(['sphere.zip']);
    const entries = [...readZip(result.files[0].data, 'sphere.zip').keys()].sort();
    expect(entries).toEqual([
      'metrics.json',
      'sphere_2026-12-18_curves.csv',
      'sphere_2026-12-18_curves.dxf',
      'sphere_2026-12-18_strokes.csv',
    ]);
    expect(result.skipped).toEqual(['GeoJSON: the model has no georeference with an EPSG code']);
  });

  it('an OBJ at UTM (500 000, 5 000 000, 300): its vertices reach the strokes CSV within 1 mm of the file', async () => {
    const grid = terrainGrid([500_000, 5_000_000, 300]);
    const path = join(dir, 'utm.obj');
    writeFileSync(path, meshToObj(grid));
    const loaded = await loadModelFile(path);
    const frame = loaded.model.frame;
    expect(frame.offset[0]).toBeGreaterThan(1e5);
    // A stroke through vertices of the grid as the loader laid them (float32, model space; OBJLoader lays one
    // vertex per face corner, so each is compared with its nearest vertex of the file).
    const position = loaded.model.meshes[0].geometry.getAttribute('position');
    const n = 12;
    const buffer = new SampleBuffer(n);
    for (let i = 0; i < n; i++) {
      const b = buffer.appendSlot();
      const d = buffer.raw;
      d.set([position.getX(i), position.getY(i), position.getZ(i), 0, 0, 1, Number.NaN, Number.NaN], b);
      d.set([position.getX(i), position.getY(i), position.getZ(i) + 10, 0, 0, -1, 16 * i, 0.5, 0, 0, 0], b + S.ox);
    }
    const doc = new DrawingDocument();
    doc.apply({
      type: 'addStroke',
      stroke: {
        layerId: doc.activeLayerId,
        color: [1, 0, 0],
        radius: 0.1,
        projection: 'spraycan',
        device: 'mouse',
        samples: buffer.toArray(),
      },
    });
    const [csv] = runExportJob({
      snapshot: doc.getSnapshot(),
      frame,
      modelName: 'utm.obj',
      units: null,
      diagonal: loaded.diagonal,
      includeHidden: false,
      freehandInDxf: false,
      areas: {},
      date: Date.now(),
      formats: ['strokes-csv'],
      zip: null,
    }).files;
    const parsed = parseStrokesCsv(new TextDecoder().decode(csv.data), csv.name);
    const points = [...parsed.strokes.values()][0].freehand!.points;
    let worst = 0;
    for (let i = 0; i < points.length; i += 3) {
      let nearest = Infinity;
      for (let v = 0; v < grid.positions.length; v += 3)
        nearest = Math.min(
          nearest,
          Math.hypot(
            points[i] - grid.positions[v],
            points[i + 1] - grid.positions[v + 1],
            points[i + 2] - grid.positions[v + 2],
          ),
        );
      worst = Math.max(worst, nearest);
    }
    expect(points.length).toBe(3 * n);
    expect(worst).toBeLessThan(1e-3);
  });
});
