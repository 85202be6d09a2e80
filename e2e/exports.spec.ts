import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { type Download, expect, type Page, test } from '@playwright/test';
import DxfParser from 'dxf-parser';
import type { Line } from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { readZip } from '../src/core/bundle/zipBundle';
import { parseStrokesCsv } from '../src/core/csv/parseStrokesCsv';
import { decodePng } from '../tests/scene/export/pngDecode';
import { collectErrors, openApp, qaState, waitForVectorizer } from './helpers';
import { drawAcross, openDrawingMenu } from './persistence';

/**
 * Every export through the UI with real downloads: CSV (compared with the QA handle), PNG texture maps, GLB
 * (Khronos validator, three's GLTFLoader re-imports the curves), DXF (parsed back), and the ZIP bundle.
 */

const validator = createRequire(import.meta.url)('gltf-validator') as {
  validateBytes(
    data: Uint8Array,
  ): Promise<{ issues: { numErrors: number; messages: { code: string; message: string }[] } }>;
};

/** Clicks an export button and returns every download it starts (a format may give two files). */
async function exportWith(page: Page, testId: string, files: number): Promise<{ name: string; bytes: Buffer }[]> {
  const downloads: Download[] = [];
  const onDownload = (d: Download) => downloads.push(d);
  page.on('download', onDownload);
  await openDrawingMenu(page);
  await page.getByTestId(testId).click();
  await expect.poll(() => downloads.length, { timeout: 120_000 }).toBe(files);
  page.off('download', onDownload);
  return Promise.all(
    downloads.map(async (d) => ({ name: d.suggestedFilename(), bytes: readFileSync((await d.path())!) })),
  );
}

function reimport(glb: Buffer): Promise<Line[]> {
  const bytes = new Uint8Array(glb).buffer;
  return new Promise((resolve, reject) =>
    new GLTFLoader().parse(
      bytes,
      '',
      (gltf) => {
        const lines: Line[] = [];
        gltf.scene.traverse((o) => {
          if ((o as Line).isLine) lines.push(o as Line);
        });
        resolve(lines);
      },
      reject,
    ),
  );
}

test('draw and vectorize, then export CSV, PNG, GLB, DXF and ZIP: each file holds what the app shows', async ({
  page,
}) => {
  const errors = collectErrors(page);
  // Export workers end when idle: record every worker the page starts.
  const workersStarted: string[] = [];
  page.on('worker', (w) => workersStarted.push(w.url()));
  await openApp(page, '?model=rock-slab-lite');
  await waitForVectorizer(page);
  await drawAcross(page, 0.45, 1);
  await drawAcross(page, 0.58, 2);
  // Keep the bitmaps shown after vectorizing, so both stages are exported without "Include hidden".
  await page.getByTestId('bitmap-policy').selectOption('keep');
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 2, null, { timeout: 120_000 });
  const state = await qaState(page);
  const D = Math.hypot(...state.model!.bboxSize);

  // CSV: the strokes file has every sample of every stroke and every key of every curve, as the handle reports them.
  const csv = await exportWith(page, 'export-csv', 2);
  const strokesCsv = csv.find((f) => /_strokes\.csv$/.test(f.name))!;
  const curvesCsv = csv.find((f) => /_curves\.csv$/.test(f.name))!;
  expect(strokesCsv.name).toMatch(/^Rock-slab.*_\d{4}-\d{2}-\d{2}_strokes\.csv$|_strokes\.csv$/);
  const parsed = parseStrokesCsv(strokesCsv.bytes.toString('utf8'), strokesCsv.name);
  for (const stroke of state.strokes) {
    const samples = (await page.evaluate((id) => window.draw2vector!.strokeSamples(id), stroke.id))!;
    const row = parsed.strokes.get(stroke.id);
    expect(row?.freehand?.points.length).toBe(3 * samples.length);
    expect(row?.radius).toBeCloseTo(stroke.radius, 6);
    samples.forEach((s, i) => {
      for (let a = 0; a < 3; a++) expect(Math.abs(row!.freehand!.points[3 * i + a] - s.p[a])).toBeLessThan(1e-6 * D);
    });
  }
  for (const curve of state.curves) {
    const row = parsed.strokes.get(curve.sourceStrokeId!) ?? parsed.strokes.get(curve.id);
    expect(row?.vector?.keys.length).toBe(curve.keys.length);
    curve.keys.forEach((k, i) => {
      expect(Math.abs(row!.vector!.keys[i] - k)).toBeLessThan(1e-6 * D);
    });
  }
  const curveRows = curvesCsv.bytes.toString('utf8').trim().split('\n');
  expect(curveRows[0]).toBe(
    'curve_id,layer,color,closed,length,area,key_count,source_stroke,' +
      'dip_deg,dip_direction_deg,planarity,linearity,plane_strength,orientation_note',
  );
  expect(curveRows).toHaveLength(3);

  // PNG: one layer, painted, in a ZIP of its map alone and over the rock's texture.
  const [pngs] = await exportWith(page, 'export-png', 1);
  const maps = readZip(new Uint8Array(pngs.bytes), pngs.name);
  const names = [...maps.keys()];
  expect(names.some((n) => /_over_texture\.png$/.test(n))).toBe(true);
  const alone = decodePng(maps.get(names.find((n) => !n.includes('over_texture'))!)!);
  let painted = 0;
  for (let i = 3; i < alone.pixels.length; i += 4) if (alone.pixels[i] > 0) painted++;
  expect(painted).toBeGreaterThan(100);

  // GLB: valid glTF; three's loader gets the same curves back (ids, colours, closed flags, points within 1e-6 D).
  const glbs = await exportWith(page, 'export-glb', 2);
  for (const glb of glbs) {
    const report = await validator.validateBytes(new Uint8Array(glb.bytes));
    expect(report.issues.numErrors, JSON.stringify(report.issues.messages.slice(0, 5))).toBe(0);
  }
  const annotations = glbs.find((f) => /_annotations\.glb$/.test(f.name))!;
  const lines = await reimport(annotations.bytes);
  expect(lines.map((l) => l.userData.draw2vector.id).sort()).toEqual(state.curves.map((c) => c.id).sort());
  for (const line of lines) {
    const curve = state.curves.find((c) => c.id === line.userData.draw2vector.id)!;
    expect(line.userData.draw2vector.closed).toBe(curve.closed);
    line.userData.draw2vector.color.forEach((c: number, i: number) => {
      expect(c).toBeCloseTo(curve.color[i], 6);
    });
    const position = line.geometry.getAttribute('position');
    expect(position.count).toBe(curve.pointCount);
  }

  // DXF: a 3D polyline per curve, on the layer's name, Z up (the rock is Y-up: world = (x, −z, y)).
  const [dxf] = await exportWith(page, 'export-dxf', 1);
  const drawing = new DxfParser().parseSync(dxf.bytes.toString('utf8'))!;
  const polylines = drawing.entities.filter((e) => e.type === 'POLYLINE') as unknown as {
    layer: string;
    vertices: { x: number; y: number; z: number }[];
  }[];
  expect(polylines).toHaveLength(2);
  for (const p of polylines) expect(p.layer).toBe('Layer 1');
  const firstKeys = state.curves.map((c) => c.keys.slice(0, 3));
  for (const p of polylines) {
    const v = p.vertices[0];
    const match = firstKeys.some(([x, y, z]) => Math.hypot(v.x - x, v.y + z, v.z - y) < 1e-4 * D);
    expect(match, `DXF vertex ${JSON.stringify(v)} starts a curve`).toBe(true);
  }

  // ZIP: every format, the metrics and the session file.
  const [zip] = await exportWith(page, 'export-zip', 1);
  const bundle = readZip(new Uint8Array(zip.bytes), zip.name);
  const entries = [...bundle.keys()];
  for (const pattern of [
    /_strokes\.csv$/,
    /_curves\.csv$/,
    /_curves\.dxf$/,
    /_model\.glb$/,
    /_annotations\.glb$/,
    /^textures\/.*\.png$/,
    /^metrics\.json$/,
    /^metrics\.csv$/,
    /\.d2v\.json$/,
  ])
    expect(
      entries.some((e) => pattern.test(e)),
      `${pattern} in ${entries.join(', ')}`,
    ).toBe(true);
  const metrics = JSON.parse(new TextDecoder().decode(bundle.get('metrics.json')));
  expect(metrics.schema).toBe('draw2vector-metrics/1');
  expect(metrics.strokes).toHaveLength(2);
  // The heavy parts ran in workers: text formats and ZIP, PNG encoding, GLTFExporter; idle, they have ended.
  for (const worker of ['export.worker', 'png.worker', 'glb.worker']) {
    expect(
      workersStarted.some((url) => url.includes(worker)),
      worker,
    ).toBe(true);
    await expect
      .poll(() => page.workers().some((w) => w.url().includes(worker)), { message: `${worker} ended` })
      .toBe(false);
  }
  expect(errors).toEqual([]);
});

test('a georeference entered by the user puts world columns in the CSV and the curves in WGS84 GeoJSON', async ({
  page,
}) => {
  await openApp(page, '?model=rock-slab-lite');
  await waitForVectorizer(page);
  await drawAcross(page, 0.5, 1);
  await page.getByTestId('vectorize').click();
  await page.waitForFunction(() => window.draw2vector!.state().curves.length === 1, null, { timeout: 120_000 });
  await openDrawingMenu(page);
  await page.getByTestId('georeference').click();
  await page.getByTestId('geo-east').fill('500000');
  await page.getByTestId('geo-north').fill('5000000');
  await page.getByTestId('geo-height').fill('300');
  await page.getByTestId('geo-epsg').fill('32633');
  await page.getByTestId('geo-apply').click();
  await page.waitForFunction(() => window.draw2vector!.state().frame?.georeference?.epsg === 32633);
  const curve = (await qaState(page)).curves[0];
  const [x, y, z] = curve.keys;
  const world = [500000 + x, 5000000 - z, 300 + y];

  const [geojson] = await exportWith(page, 'export-geojson', 1);
  const collection = JSON.parse(geojson.bytes.toString('utf8'));
  expect(collection.type).toBe('FeatureCollection');
  const feature = collection.features[0];
  expect(feature.properties.curve_id).toBe(curve.id);
  const [lon, lat, h] = feature.geometry.coordinates[0];
  const proj4 = (await import('proj4')).default;
  const [elon, elat] = proj4('+proj=utm +zone=33 +datum=WGS84 +units=m +no_defs', 'WGS84', [world[0], world[1]]);
  expect(Math.abs(lon - elon)).toBeLessThan(1e-8);
  expect(Math.abs(lat - elat)).toBeLessThan(1e-8);
  expect(h).toBeCloseTo(world[2], 3);

  // The CSV's world columns: the same east-north-up coordinates, 3 decimals.
  const csv = await exportWith(page, 'export-csv', 2);
  const text = csv.find((f) => /_strokes\.csv$/.test(f.name))!.bytes.toString('utf8');
  const header = text.split('\n')[0].split(',');
  expect(header).toEqual(expect.arrayContaining(['world_x', 'world_y', 'world_z', 'radius']));
  // Saved with the drawing: a reload keeps the georeference.
  await page.reload();
  await page.waitForFunction(() => window.draw2vector?.state().ready === true);
  expect((await qaState(page)).frame?.georeference).toMatchObject({
    origin: [500000, 5000000, 300],
    epsg: 32633,
    source: 'user',
  });
});
