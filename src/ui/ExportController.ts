/**
 * The Drawing menu's exports: CSV, PNG, GLB, DXF, GeoJSON and Export all (ZIP). The text formats and the ZIP are
 * written in the export worker, PNGs are encoded in the PNG worker and GLBs written in the GLB worker, so large
 * drawings never block the main thread on them; what reads the GPU (paint, textures, the bake) and the metrics
 * (they need the surface) run here. Progress shows in the bar.
 * Also the strokes CSV import and reading a bundle's session file (both validate before touching the drawing).
 */
import { readBundleSession } from '../core/bundle/bundleSession';
import { BundleError } from '../core/bundle/zipBundle';
import { coordinateDecimals } from '../core/csv/numberFormat';
import { parseStrokesCsv } from '../core/csv/parseStrokesCsv';
import type { DocOp } from '../core/document/DrawingDocument';
import { csvStrokesToImport } from '../core/export/documentCsv';
import { exportFileName } from '../core/files/fileNames';
import { metricsPairing, metricsPairsOf } from '../core/metrics/documentPairs';
import { buildMetricsReport, metricsReportCsv, metricsReportJson } from '../core/metrics/report';
import { boundsDiagonal } from '../core/model/inspectMesh';
import { orientationAxesOf } from '../core/orientation/curveOrientation';
import { exportGlb, type GlbJob, type GlbWorkerRun } from '../scene/export/glbExport';
import { exportTextureMaps } from '../scene/export/textureMaps';
import type { ExportFile, ExportJobRequest, ExportJobResult, TextFormat } from '../workers/exportJob';
import type { PngJob } from '../workers/png.worker';
import { WorkerClient } from '../workers/WorkerClient';
import type { AppShell, DrawingCommand } from './AppShell';
import { importStrokeOps } from './csvImport';
import type { DrawingController, ModelSession } from './DrawingController';
import { downloadBlob } from './download';
import type { PersistenceController } from './PersistenceController';

/** Largest strokes CSV or bundle the app opens (a drawing of 10⁶ points is ~150 MB of CSV). */
export const MAX_IMPORT_BYTES = 512 * 1024 ** 2;

const MIME: Record<string, string> = {
  csv: 'text/csv',
  dxf: 'application/dxf',
  geojson: 'application/geo+json',
  glb: 'model/gltf-binary',
  png: 'image/png',
  zip: 'application/zip',
  json: 'application/json',
};

export class ExportController {
  // The export workers hold nothing between jobs: each ends when idle (exports are rare; a worker's heap is not).
  private readonly worker = new WorkerClient<ExportJobRequest, ExportJobResult>(
    'Export worker',
    () => new Worker(new URL('../workers/export.worker.ts', import.meta.url), { type: 'module' }),
    true,
  );
  private readonly pngWorker = new WorkerClient<PngJob, Uint8Array>(
    'PNG worker',
    () => new Worker(new URL('../workers/png.worker.ts', import.meta.url), { type: 'module' }),
    true,
  );
  private readonly glbWorker = new WorkerClient<GlbJob, ArrayBuffer>(
    'GLB worker',
    () => new Worker(new URL('../workers/glb.worker.ts', import.meta.url), { type: 'module' }),
    true,
  );
  /** One export at a time: a second click while one runs is ignored (the bar shows the first). */
  private busy = false;
  /** The export running was cancelled (the bar's Cancel): its files are not delivered. */
  private cancelled = false;
  /** Files of the last export, for QA: names and sizes. */
  readonly lastExport: { name: string; bytes: number }[] = [];

  constructor(
    private readonly drawing: DrawingController,
    private readonly shell: AppShell,
    private readonly persistence: () => PersistenceController,
  ) {}

  /** Runs a menu command that exports; false for the other commands. */
  run(command: DrawingCommand): boolean {
    const formats: Partial<Record<DrawingCommand, () => Promise<void>>> = {
      'export-csv': () => this.exportText(['strokes-csv', 'curves-csv']),
      'export-dxf': () => this.exportText(['dxf']),
      'export-geojson': () => this.exportText(['geojson']),
      'export-png': () => this.exportPng(),
      'export-glb': () => this.exportGlbFiles(),
      'export-zip': () => this.exportAll(),
    };
    const action = formats[command];
    if (!action) return false;
    if (this.busy && this.cancelled) {
      this.shell.showMessage(
        'info',
        'The cancelled export is still finishing in the background: try again in a moment.',
      );
      return true;
    }
    if (this.busy || !this.drawing.session) return true;
    this.busy = true;
    this.cancelled = false;
    this.progress(0);
    action()
      .catch((error: unknown) => {
        if (!this.cancelled) this.shell.showMessage('error', `Export failed: ${(error as Error)?.message ?? error}`);
      })
      .finally(() => {
        this.busy = false;
        this.shell.setProgress(null);
      });
    return true;
  }

  /**
   * The export's progress, with a Cancel: the work under way finishes in its worker, but nothing is
   * downloaded (an export changes nothing, so stopping it loses nothing).
   */
  private progress(fraction: number): void {
    if (this.cancelled) return;
    this.shell.setProgress(fraction, 'Exporting', () => {
      this.cancelled = true;
      this.shell.showMessage('info', 'Export cancelled: nothing was downloaded.');
    });
  }

  private get includeHidden(): boolean {
    return this.shell.includeHidden.checked;
  }

  private session(): ModelSession {
    const s = this.drawing.session;
    if (!s) throw new Error('no model is open');
    return s;
  }

  private name(suffix: string, ext: string, withTime = false): string {
    return exportFileName(this.session().model.name, new Date(), suffix, ext, { withTime });
  }

  /** The worker's request for the open drawing. */
  private request(formats: TextFormat[], zip: ExportJobRequest['zip']): ExportJobRequest {
    const s = this.session();
    return {
      snapshot: s.doc.getSnapshot(),
      frame: s.model.frame,
      modelName: s.model.name,
      units: s.model.units,
      diagonal: s.diagonal,
      includeHidden: this.includeHidden,
      freehandInDxf: this.shell.dxfFreehand.checked,
      areas: this.areas(s),
      date: Date.now(),
      formats,
      zip,
    };
  }

  /** Enclosed areas of the closed curves, as the panel shows them (measured once, cached with the curve). */
  private areas(s: ModelSession): Record<string, number | null> {
    const areas: Record<string, number | null> = {};
    for (const c of s.doc.getCurves()) if (c.closed) areas[c.id] = this.drawing.curveActions.exportArea(c);
    return areas;
  }

  private async runWorker(request: ExportJobRequest, from = 0, to = 1): Promise<ExportJobResult> {
    const transfer = request.zip?.extraFiles.map((f) => f.data.buffer as ArrayBuffer) ?? [];
    const result = await this.worker.run(request, transfer, (f) => this.progress(from + (to - from) * f));
    for (const why of result.skipped) this.shell.showMessage('info', `Not exported: ${why}.`);
    return result;
  }

  private async exportText(formats: TextFormat[]): Promise<void> {
    const result = await this.runWorker(this.request(formats, null));
    this.deliver(result.files);
  }

  /** Paint is read from the GPU: an opened drawing's sliced replay must be done first, or half of it is missing. */
  private async paintComplete(s: ModelSession): Promise<void> {
    if (!s.sync.replaying) return;
    this.shell.showMessage('info', "Exporting once the drawing's paint is redrawn…");
    await s.sync.whenReplayed();
  }

  private async pngFiles(): Promise<ExportFile[]> {
    const s = this.session();
    if (!s.paint.isPaintable) return [];
    await this.paintComplete(s);
    const layers = s.doc.getLayers().map((l) => ({ id: l.id, name: l.name }));
    // Each image is encoded in the PNG worker (its pixels move there, not copied).
    const maps = await exportTextureMaps(s.paint, s.model, layers, (width, height, rgba, options) =>
      this.pngWorker.run({ width, height, rgba, options }, [rgba.buffer as ArrayBuffer]),
    );
    return maps.map((m) => ({ name: m.name, data: m.png }));
  }

  private async exportPng(): Promise<void> {
    const files = await this.pngFiles();
    if (files.length === 0) {
      this.shell.showMessage('info', 'Not exported: no layer has paint on this model.');
      return;
    }
    if (files.length === 1)
      this.deliver([{ ...files[0], name: this.name(files[0].name.replace(/\.png$/, ''), 'png') }]);
    else {
      // Many maps (a layer per mesh, alone and over the texture): one ZIP instead of a burst of downloads.
      const result = await this.runWorker(this.request([], { name: this.name('textures', 'zip'), extraFiles: files }));
      this.deliver(result.files);
    }
  }

  /** The model with the paint baked in and the curves, and the curves alone. */
  private async glbFiles(): Promise<ExportFile[]> {
    const s = this.session();
    await this.paintComplete(s);
    const curves = s.doc.getCurves().filter((c) => this.includeHidden || s.doc.isShown(c));
    const layers = new Map(
      s.doc.getLayers().map((l) => [l.id as string, { name: l.name, visible: l.visible || this.includeHidden }]),
    );
    // The scene is built here (bake and texture decoding read the GPU); GLTFExporter runs in the GLB worker.
    const run: GlbWorkerRun = (job, transfer) => this.glbWorker.run(job, transfer);
    // The paint engine also decodes compressed textures for models it cannot paint (it reports no paint there).
    const full = await exportGlb(s.model, s.paint, curves, layers, { bake: true, annotationsOnly: false }, run);
    this.progress(0.5);
    const annotations = await exportGlb(s.model, null, curves, layers, { bake: false, annotationsOnly: true }, run);
    return [
      { name: this.name('model', 'glb'), data: new Uint8Array(full) },
      { name: this.name('annotations', 'glb'), data: new Uint8Array(annotations) },
    ];
  }

  private async exportGlbFiles(): Promise<void> {
    this.deliver(await this.glbFiles());
  }

  /** metrics.json and metrics.csv: the same report as `draw2vector metrics --json` on the exported CSV with --model. */
  private metricsFiles(strokesCsvName: string): ExportFile[] {
    const s = this.session();
    // The Analysis panel's rule (the strokes CSV's pairs), so metrics.csv, the panel and the CLI agree.
    const pairs = metricsPairsOf(metricsPairing(s.doc, this.includeHidden).pairs, {
      offset: s.model.frame.offset,
      decimals: coordinateDecimals(s.diagonal),
    });
    if (pairs.length === 0) return [];
    const report = buildMetricsReport(pairs, {
      modelDiagonal: boundsDiagonal(s.model.bounds),
      diagonalSource: 'model',
      modelName: s.model.name,
      units: s.model.units,
      surface: s.surface,
      surfaceOffset: s.model.frame.offset,
      orientationAxes: orientationAxesOf(s.model.frame),
      freehandFile: strokesCsvName,
      vectorFile: strokesCsvName,
    });
    const encoder = new TextEncoder();
    return [
      { name: 'metrics.json', data: encoder.encode(metricsReportJson(report)) },
      { name: 'metrics.csv', data: encoder.encode(metricsReportCsv(report)) },
    ];
  }

  /** Export all: one ZIP with every format, the metrics and the session file. */
  private async exportAll(): Promise<void> {
    const s = this.session();
    const extra: ExportFile[] = [];
    const pngs = await this.pngFiles();
    for (const f of pngs) extra.push({ name: `textures/${f.name}`, data: f.data });
    this.progress(0.2);
    extra.push(...(await this.glbFiles()));
    this.progress(0.4);
    extra.push(...this.metricsFiles(this.name('strokes', 'csv')));
    const session = this.persistence().sessionFile();
    if (session) extra.push({ name: session.name, data: new TextEncoder().encode(session.text) });
    // Every part from one model: a model opened meanwhile must not mix into the bundle.
    if (this.drawing.session !== s) throw new Error('another model was opened during the export');
    const result = await this.runWorker(
      this.request(['strokes-csv', 'curves-csv', 'dxf', 'geojson'], {
        name: this.name('drawing', 'zip', true),
        extraFiles: extra,
      }),
      0.5,
      1,
    );
    this.deliver(result.files);
  }

  private deliver(files: ExportFile[]): void {
    if (this.cancelled) return;
    this.lastExport.length = 0;
    for (const f of files) {
      const ext = f.name.slice(f.name.lastIndexOf('.') + 1).toLowerCase();
      downloadBlob(new Blob([f.data as BlobPart], { type: MIME[ext] ?? 'application/octet-stream' }), f.name);
      this.lastExport.push({ name: f.name, bytes: f.data.byteLength });
    }
    if (files.length > 0) this.shell.showMessage('info', `Exported ${files.map((f) => f.name).join(', ')}.`);
  }

  /** The session file inside a bundle ZIP (checked against ZIP bombs and unsafe names before anything is inflated). */
  async sessionFromBundle(file: File): Promise<{ name: string; text: string }> {
    if (file.size > MAX_IMPORT_BYTES)
      throw new BundleError(file.name, `the file is larger than ${MAX_IMPORT_BYTES / 1024 ** 2} MiB`);
    return readBundleSession(new Uint8Array(await file.arrayBuffer()), file.name);
  }

  /**
   * Opens a strokes CSV: freehand rows become strokes projected onto the model, vector rows curves; all in one
   * undoable change added to the drawing. The whole file is validated first: a bad one changes nothing.
   */
  async importCsv(file: File): Promise<void> {
    if (file.size > MAX_IMPORT_BYTES)
      throw new Error(`${file.name}: the file is larger than ${MAX_IMPORT_BYTES / 1024 ** 2} MiB`);
    const s = this.session();
    const parsed = parseStrokesCsv(await file.text(), file.name);
    // The model may have changed, or the drawing become read-only, while the file was read.
    if (this.drawing.session !== s) throw new Error(`${file.name}: another model was opened meanwhile`);
    if (this.drawing.readOnly) throw new Error(`${file.name}: this tab shows the drawing read-only`);
    for (const w of parsed.warnings) this.shell.showMessage('warning', w);
    const imported = csvStrokesToImport(parsed, s.model.frame);
    const { ops, strokes, curves, dropped } = importStrokeOps(s, imported, this.drawing.brush, file.name);
    if (ops.length === 0) throw new Error(`${file.name}: no point lies on this model (within 1% of its size)`);
    s.doc.apply(ops as DocOp[]);
    this.shell.showMessage(
      'info',
      `Opened ${file.name}: ${strokes} strokes and ${curves} curves added${dropped ? `; ${dropped} points farther than 1% of the model's size from its surface were dropped` : ''}.`,
    );
  }
}
