/**
 * The Analysis panel: the paper's metrics (point counts, data size, deviation, smoothness) for each stroke that
 * has a curve and for the whole drawing, with charts like the paper's figures. The figures are the metrics
 * report (core/metrics/report.ts) computed in the vectorize worker on its surface, of the strokes the export
 * measures (core/metrics/documentPairs.ts; "Include hidden" counts): the same figures as the export's
 * metrics.json and `draw2vector metrics --model` on its strokes CSV. Recomputed when the document changes
 * (debounced) while the panel is open; an older answer never replaces a newer one. A bar picks its stroke: the curve is
 * selected and the stroke's paint outlined in the 3D view; selecting a curve anywhere highlights its bars.
 * Loaded lazily (its own chunk, with Chart.js) the first time it opens.
 */
import './analysis.css';
import { coordinateDecimals } from '../core/csv/numberFormat';
import type { CurveId, StrokeId } from '../core/document/ids';
import {
  copyMetricsPair,
  MetricsPairCache,
  type MetricsPairing,
  metricsPairing,
  type UnpairedReason,
} from '../core/metrics/documentPairs';
import { type MetricsPair, type MetricsReport, metricsReportCsv } from '../core/metrics/report';
import { boundsCenter, boundsDiagonal } from '../core/model/inspectMesh';
import { orientationAxesOf } from '../core/orientation/curveOrientation';
import { StrokeOutline } from '../scene/curves/StrokeOutline';
import type { Viewer } from '../scene/Viewer';
import type { MetricsJobOptions } from '../workers/vectorizeJob';
import type { AppShell } from './AppShell';
import { AnalysisCharts, type BarRect } from './analysisCharts';
import {
  type AnalysisStroke,
  type AnalysisTotal,
  analysisStrokes,
  analysisTotal,
  barCharts,
  curveOfStroke,
  formatBytes,
  formatFigure,
  spreadData,
  strokeLabel,
} from './analysisData';
import { formatLength } from './CurveActions';
import type { DrawingController, ModelSession } from './DrawingController';
import { downloadBlob } from './download';
import type { VectorizeController } from './VectorizeController';

/** The document must rest this long before the figures are recomputed (a drag changes it every frame). */
const RECOMPUTE_DELAY_MS = 300;

/** What the QA handle reports of the panel (`state().analysis`). */
export interface AnalysisQaState {
  open: boolean;
  computing: boolean;
  error: string | null;
  strokes: AnalysisStroke[];
  total: AnalysisTotal | null;
  bars: BarRect[];
  highlightedStrokeId: string | null;
  outlinedStrokeId: string | null;
}

export interface AnalysisPanelDeps {
  drawing: DrawingController;
  vectorizer: VectorizeController;
  viewer: Viewer;
  shell: AppShell;
}

export class AnalysisPanel {
  readonly element: HTMLElement;
  private isOpen = false;
  private readonly status: HTMLElement;
  private readonly summary: HTMLElement;
  private readonly tables: HTMLElement;
  private readonly charts: AnalysisCharts;
  private readonly toggleButton: HTMLElement | null;

  /** The session whose document is watched and whose model holds the outline. */
  private session: ModelSession | null = null;
  private unsubscribeDoc: () => void = () => {};
  private outline: StrokeOutline | null = null;
  /** Counts document changes: a report answers the revision it was asked for. */
  private revision = 0;
  /** Counts requests: only the newest one's answer (or failure) is shown. */
  private generation = 0;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private computing = false;
  private error: string | null = null;
  private report: MetricsReport | null = null;
  private reportRevision = -1;
  private strokes: AnalysisStroke[] = [];
  private total: AnalysisTotal | null = null;
  private highlighted: string | null = null;
  private lastSelection: string | null = null;
  /** Export metrics waiting for the report of the current revision. */
  private waiters: ((report: MetricsReport | null) => void)[] = [];
  /** The pairing the shown report was measured on (which curve each stroke's figures are of, what was left out). */
  private pairing: MetricsPairing | null = null;
  /** Pairs already rounded into file space, per stroke record: an unchanged stroke is not paired again. */
  private readonly pairCache = new MetricsPairCache();
  /** A request failed right after another model opened: retried once (the worker may not have had it yet). */
  private retryAfterSwitch = false;
  private readonly onState = () => this.followDrawing();
  /** "Include hidden" decides which strokes the export measures, so the panel's too. */
  private readonly onIncludeHidden = () => {
    this.revision++;
    if (this.isOpen) this.recompute();
  };

  constructor(private readonly deps: AnalysisPanelDeps) {
    const viewport = deps.shell.canvas.parentElement as HTMLElement;
    this.toggleButton = document.querySelector('[data-testid="analysis-toggle"]');
    const panel = document.createElement('aside');
    panel.className = 'analysis-panel';
    panel.dataset.testid = 'analysis-panel';
    panel.hidden = true;
    panel.setAttribute('aria-label', 'Analysis');
    panel.innerHTML = `
      <header>
        <h2>Analysis</h2>
        <button type="button" data-testid="analysis-export" title="Download the figures as metrics.csv (the export ZIP's schema)">Export metrics</button>
        <button type="button" data-testid="analysis-close" class="close" title="Close the Analysis panel (A)" aria-label="Close the Analysis panel">×</button>
      </header>
      <p class="analysis-status" data-testid="analysis-status" aria-live="polite"></p>
      <section class="analysis-summary" data-testid="analysis-summary"></section>
      <div class="analysis-charts-host"></div>
      <section class="analysis-tables" data-testid="analysis-tables"></section>`;
    this.element = panel;
    const q = (id: string) => panel.querySelector(`[data-testid="${id}"]`) as HTMLElement;
    this.status = q('analysis-status');
    this.summary = q('analysis-summary');
    this.tables = q('analysis-tables');
    q('analysis-close').addEventListener('click', () => this.toggle(false));
    q('analysis-export').addEventListener('click', () => void this.exportCsv());
    this.charts = new AnalysisCharts((strokeId) => this.pick(strokeId));
    (panel.querySelector('.analysis-charts-host') as HTMLElement).append(this.charts.element);
    this.tables.addEventListener('click', (e) => {
      const row = (e.target as HTMLElement).closest<HTMLElement>('tr[data-stroke-id]');
      if (row?.dataset.strokeId && row.dataset.strokeId !== 'total') this.pick(row.dataset.strokeId);
    });
    // Under the drop overlay, the progress bar and the messages (later siblings): they stay on top.
    viewport.insertBefore(panel, viewport.querySelector('.drop-overlay'));
    deps.drawing.stateListeners.add(this.onState);
    deps.shell.includeHidden.addEventListener('change', this.onIncludeHidden);
    this.followDrawing();
  }

  get open(): boolean {
    return this.isOpen;
  }

  /** Opens or closes the panel (no argument: the other way). Opening recomputes at once. */
  toggle(open = !this.isOpen): void {
    if (open === this.isOpen) return;
    this.isOpen = open;
    this.element.hidden = !open;
    this.toggleButton?.setAttribute('aria-pressed', String(open));
    if (open) {
      // Another model since it was open: watching it recomputes (once the vectorizer has it too).
      const switched = this.deps.drawing.session !== this.session;
      this.followDrawing();
      if (!switched) this.recompute();
    } else {
      this.cancelTimer();
      this.outline?.show(null, null);
      this.render();
    }
  }

  qaState(): AnalysisQaState {
    return {
      open: this.isOpen,
      computing: this.computing,
      error: this.error,
      strokes: this.strokes,
      total: this.total,
      bars: this.isOpen ? this.charts.barRects((id) => this.curveIdOf(id)) : [],
      highlightedStrokeId: this.isOpen ? this.highlighted : null,
      outlinedStrokeId: this.outline?.strokeId ?? null,
    };
  }

  dispose(): void {
    this.cancelTimer();
    this.deps.drawing.stateListeners.delete(this.onState);
    this.deps.shell.includeHidden.removeEventListener('change', this.onIncludeHidden);
    this.unsubscribeDoc();
    this.outline?.dispose();
    this.charts.dispose();
    this.element.remove();
  }

  /** After every refresh of the drawing: another model (re-watch its document), and the selection. */
  private followDrawing(): void {
    const session = this.deps.drawing.session;
    if (session !== this.session) this.watch(session);
    const selected = this.deps.drawing.vectorTool?.selection?.curveId ?? null;
    if (selected !== this.lastSelection) {
      this.lastSelection = selected;
      this.showSelection();
    }
  }

  private watch(session: ModelSession | null): void {
    this.unsubscribeDoc();
    this.unsubscribeDoc = () => {};
    this.outline?.dispose();
    this.outline = null;
    this.session = session;
    this.report = null;
    this.pairing = null;
    this.error = null;
    this.strokes = [];
    this.total = null;
    this.highlighted = null;
    this.lastSelection = null;
    this.revision++;
    if (!session) return;
    const viewer = this.deps.viewer;
    this.outline = new StrokeOutline(boundsCenter(session.model.bounds), () => viewer.requestRender());
    session.model.root.add(this.outline.group);
    this.unsubscribeDoc = session.doc.subscribe(() => {
      this.revision++;
      if (this.isOpen) this.schedule();
    });
    // Not at once: the drawing switches model (and refreshes, which calls this) before the vectorizer is given
    // the new model (main.ts onModelChanged); a request now would be refused. A microtask runs after both.
    if (this.isOpen) {
      this.retryAfterSwitch = true;
      queueMicrotask(() => {
        if (this.isOpen && this.session === session) this.recompute();
      });
    }
  }

  private schedule(): void {
    this.cancelTimer();
    this.timer = setTimeout(() => {
      this.timer = null;
      this.recompute();
    }, RECOMPUTE_DELAY_MS);
  }

  private cancelTimer(): void {
    if (this.timer !== null) clearTimeout(this.timer);
    this.timer = null;
  }

  /** Asks the worker for the current drawing's report; only the newest request's answer is shown. */
  private recompute(): void {
    this.cancelTimer();
    const generation = ++this.generation;
    const revision = this.revision;
    const session = this.session;
    this.computing = true;
    this.renderStatus();
    const job = session ? metricsJobOf(session, this.deps.shell.includeHidden.checked, this.pairCache) : null;
    // The worker takes the pairs' buffers: it gets copies, the cache keeps its own.
    const asked = job
      ? this.deps.vectorizer.metricsReport(job.pairs.map(copyMetricsPair), job.options)
      : Promise.reject(new Error('no model is open.'));
    asked.then(
      (report) => {
        // Replaced by a newer request (which answers instead), or the drawing changed meanwhile.
        if (generation !== this.generation || report === null || session !== this.session || !job) return;
        this.computing = false;
        this.error = null;
        this.retryAfterSwitch = false;
        this.setReport(report, revision, job.pairing);
      },
      (error: unknown) => {
        if (generation !== this.generation) return;
        if (this.retryAfterSwitch && session === this.session) {
          // Just after a model switch the worker may not hold the model yet: once more, after a rest.
          this.retryAfterSwitch = false;
          this.schedule();
          return;
        }
        this.computing = false;
        const text = error instanceof Error ? error.message : String(error);
        this.error = `The figures could not be computed: ${text.replace(/\.?$/, '.')} Nothing drawn was changed.`;
        this.report = null;
        this.strokes = [];
        this.total = null;
        this.render();
        this.resolveWaiters(null);
      },
    );
  }

  private setReport(report: MetricsReport, revision: number, pairing: MetricsPairing): void {
    this.report = report;
    this.reportRevision = revision;
    this.pairing = pairing;
    this.strokes = analysisStrokes(report, curveOfStroke(pairing.pairs));
    this.total = report.strokes.length > 0 ? analysisTotal(report) : null;
    this.charts.render(barCharts(report), spreadData(report));
    // The outlined stroke may be gone (erased, undone): the outline goes with it.
    const outlined = this.outline?.strokeId;
    if (outlined && !this.strokes.some((m) => m.strokeId === outlined)) this.outline?.show(null, null);
    this.showSelection();
    this.render();
    if (revision === this.revision) this.resolveWaiters(report);
  }

  private resolveWaiters(report: MetricsReport | null): void {
    const waiting = this.waiters;
    this.waiters = [];
    for (const resolve of waiting) resolve(report);
  }

  /** A bar (or table row) was clicked: select its curve, as a tap on it does; the selection does the rest. */
  private pick(strokeId: string): void {
    const curveId = this.curveIdOf(strokeId);
    const tool = this.deps.drawing.vectorTool;
    if (!tool || !curveId || !this.session?.doc.getCurve(curveId as CurveId)) {
      this.deps.shell.showMessage('info', `Stroke ${this.labelOf(strokeId)} has no curve in the drawing any more.`);
      return;
    }
    tool.select({ curveId: curveId as CurveId, key: null });
    // Already selected: no change event follows, so show it here.
    this.showSelection();
  }

  /** Highlights the selected curve's stroke in the charts and table, and outlines its paint. */
  private showSelection(): void {
    const selected = this.deps.drawing.vectorTool?.selection?.curveId ?? null;
    const stroke = selected ? this.strokes.find((m) => m.curveId === selected) : undefined;
    const strokeId = stroke?.strokeId ?? null;
    this.highlighted = strokeId;
    this.charts.highlight(strokeId);
    for (const row of this.tables.querySelectorAll<HTMLElement>('tr[data-stroke-id]'))
      row.classList.toggle('highlighted', row.dataset.strokeId === strokeId);
    if (!this.isOpen || !this.outline) return;
    if (strokeId === this.outline.strokeId) return;
    const record = strokeId ? this.session?.doc.getStroke(strokeId as StrokeId) : undefined;
    this.outline.show(record ? strokeId : null, record?.samples ?? null);
  }

  private curveIdOf(strokeId: string): string | null {
    return this.strokes.find((m) => m.strokeId === strokeId)?.curveId ?? null;
  }

  private labelOf(strokeId: string): string {
    const i = this.strokes.findIndex((m) => m.strokeId === strokeId);
    return i >= 0 ? strokeLabel(i) : `"${strokeId}"`;
  }

  /** Export metrics: metrics.csv of the current drawing (waits for the figures when they are being recomputed). */
  private async exportCsv(): Promise<void> {
    const shell = this.deps.shell;
    let report = this.report && this.reportRevision === this.revision && !this.error ? this.report : null;
    if (!report) {
      const waiting = new Promise<MetricsReport | null>((resolve) => this.waiters.push(resolve));
      if (!this.computing || this.timer !== null) this.recompute();
      report = await waiting;
    }
    if (!report) {
      shell.showMessage('error', `Export metrics: ${this.error ?? 'the figures could not be computed.'}`);
      return;
    }
    if (report.strokes.length === 0) {
      shell.showMessage('info', `Export metrics: ${NOTHING_TO_MEASURE}`);
      return;
    }
    downloadBlob(new Blob([metricsReportCsv(report)], { type: 'text/csv' }), 'metrics.csv');
    shell.showMessage('info', `Exported metrics.csv (${report.strokes.length} strokes).`);
  }

  private renderStatus(): void {
    const status = this.status;
    status.dataset.state = this.error ? 'error' : this.computing ? 'computing' : 'ready';
    if (this.error) status.textContent = this.error;
    else if (this.computing) status.textContent = 'Computing…';
    else if (!this.report) status.textContent = '';
    else {
      const n = this.report.strokes.length;
      const measured = n === 0 ? NOTHING_TO_MEASURE : `${n} stroke${n === 1 ? '' : 's'} measured.`;
      status.textContent = [measured, ...unpairedNotes(this.pairing)].join(' ');
    }
    status.title =
      'Figures of the strokes the export measures (visible ones, or all with Include hidden) that have one curve, computed in the vectorize worker like `draw2vector metrics --model` on the exported strokes CSV';
  }

  private render(): void {
    this.renderStatus();
    const report = this.report;
    const has = !!report && report.strokes.length > 0 && !this.error;
    this.charts.element.hidden = !has;
    this.summary.hidden = !has;
    this.tables.hidden = !has;
    if (!has || !report || !this.total) {
      this.summary.textContent = '';
      this.tables.textContent = '';
      return;
    }
    const units = report.diagonal.units;
    this.summary.innerHTML = summaryHtml(this.total, report.diagonal.value, units);
    this.tables.innerHTML = tablesHtml(this.strokes, this.total, units);
    this.showSelection();
  }
}

/**
 * The current drawing's metrics job: paired by the rule ExportController.metricsFiles uses for the ZIP's
 * metrics (`metricsPairing`: the strokes CSV's pairs; hidden strokes and curves only with `includeHidden`),
 * in file space with coordinates rounded as the strokes CSV writes them, so the panel's figures are the
 * export's and the CLI's on that CSV. Pairs come from `cache` when their records did not change.
 */
export function metricsJobOf(
  s: ModelSession,
  includeHidden: boolean,
  cache: MetricsPairCache,
): { pairing: MetricsPairing; pairs: MetricsPair[]; options: MetricsJobOptions } {
  const pairing = metricsPairing(s.doc, includeHidden);
  const pairs = cache.pairsOf(pairing.pairs, {
    offset: s.model.frame.offset,
    decimals: coordinateDecimals(s.diagonal),
  });
  const options: MetricsJobOptions = {
    modelDiagonal: boundsDiagonal(s.model.bounds),
    diagonalSource: 'model',
    modelName: s.model.name,
    units: s.model.units,
    surfaceOffset: s.model.frame.offset,
    orientationAxes: orientationAxesOf(s.model.frame),
  };
  return { pairing, pairs, options };
}

/** Why curves of the drawing were not measured, one sentence per reason (with what to do about it). */
function unpairedNotes(pairing: MetricsPairing | null): string[] {
  if (!pairing) return [];
  const counts = new Map<UnpairedReason, number>();
  for (const u of pairing.unpaired) counts.set(u.reason, (counts.get(u.reason) ?? 0) + 1);
  const notes: string[] = [];
  const curves = (n: number) => `${n} curve${n === 1 ? '' : 's'} not measured`;
  const hidden = counts.get('stroke-hidden');
  if (hidden)
    notes.push(
      `${curves(hidden)}: ${hidden === 1 ? 'its stroke is' : 'their strokes are'} hidden (tick Include hidden in the Drawing menu to measure them, as the export then does).`,
    );
  const several = counts.get('several-curves');
  if (several)
    notes.push(`${curves(several)}: ${several === 1 ? 'its stroke has' : 'their strokes have'} more than one curve.`);
  const layer = counts.get('other-layer');
  if (layer) notes.push(`${curves(layer)}: on another layer than ${layer === 1 ? 'its stroke' : 'their strokes'}.`);
  return notes;
}

const NOTHING_TO_MEASURE =
  'Nothing to measure yet: vectorize a stroke (Vectorize, Shift+V); every visible curve is measured against its freehand stroke.';

const pct = (v: number, digits = 3) => `${formatFigure(v, digits)} %`;
const deg = (v: number) => `${formatFigure(v, 2)}°`;
const escapeHtml = (text: string) =>
  text.replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c] as string);

/** A figure in a span the tests read back (`data-field` is the report's field path). */
function figure(field: string, text: string, title?: string): string {
  return `<span data-field="${field}"${title ? ` title="${escapeHtml(title)}"` : ''}>${escapeHtml(text)}</span>`;
}

function lengthOf(value: number, units: 'm' | null): string {
  return Number.isFinite(value) ? formatLength(value, units) : '—';
}

function summaryHtml(t: AnalysisTotal, D: number, units: 'm' | null): string {
  const on = t.deviationOnSurface;
  const chord = t.deviation.curveToFreehand;
  const sf = t.smoothness.freehand.resampled;
  const sc = t.smoothness.curve.resampled;
  return `
    <div class="headline" title="The largest distance of any curve vertex from its freehand stroke as laid on the surface (what is painted)">
      <span class="label">Max deviation</span>
      ${figure('total.deviationOnSurface.maxOfMaxPctD', pct(on?.maxOfMaxPctD ?? Number.NaN))} of D
      (${figure('total.deviationOnSurface.maxOfMax', lengthOf(on?.maxOfMax ?? Number.NaN, units))})
      <span class="beside" title="The same measured against the straight chords between freehand samples">chord ${figure('total.deviation.curveToFreehand.maxOfMaxPctD', pct(chord.maxOfMaxPctD))}</span>
    </div>
    <dl>
      <dt title="Bytes of the minimal CSV rows: freehand points against vector keys">Data size</dt>
      <dd>${figure('total.dataSize.freehandBytes', formatBytes(t.dataSize.freehandBytes))} → ${figure('total.dataSize.keyBytes', formatBytes(t.dataSize.keyBytes))} bytes,
        ${figure('total.dataSize.reductionPct', `−${formatFigure(t.dataSize.reductionPct, 1)} %`)}</dd>
      <dt title="Freehand samples → key points / dense curve points">Points</dt>
      <dd>${figure('total.freehandPointCount', String(t.freehandPointCount))} → ${figure('total.keyCount', String(t.keyCount))} keys / ${figure('total.curvePointCount', String(t.curvePointCount))} curve</dd>
      <dt title="On the surface: mean of the strokes' means and of their standard deviations">Deviation</dt>
      <dd>mean ${figure('total.deviationOnSurface.meanOfMeansPctD', pct(on?.meanOfMeansPctD ?? Number.NaN))}, SD ${figure('total.deviationOnSurfaceMeanOfStdsPctD', pct(t.deviationOnSurfaceMeanOfStdsPctD))} of D</dd>
      <dt title="Mean turning angle between segments after resampling (± its SD), freehand → curve; lower is smoother">Smoothness</dt>
      <dd>${figure('total.smoothness.freehand.resampled.meanOfMeansDeg', deg(sf.meanOfMeansDeg))} ± ${deg(sf.meanOfStdsDeg)} → ${figure('total.smoothness.curve.resampled.meanOfMeansDeg', deg(sc.meanOfMeansDeg))} ± ${deg(sc.meanOfStdsDeg)}</dd>
      <dt title="The model's bounding-box diagonal, the scale of every % of D">D</dt>
      <dd>${escapeHtml(lengthOf(D, units))}</dd>
    </dl>`;
}

function tablesHtml(strokes: AnalysisStroke[], t: AnalysisTotal, units: 'm' | null): string {
  const row = (id: string, label: string, title: string, cells: string[]) =>
    `<tr data-stroke-id="${escapeHtml(id)}" title="${escapeHtml(title)}"><th scope="row">${escapeHtml(label)}</th>${cells.map((c) => `<td>${c}</td>`).join('')}</tr>`;
  const strokeRow = (cells: (m: AnalysisStroke) => string[]) =>
    strokes.map((m, i) => row(m.strokeId, strokeLabel(i), `Stroke ${m.strokeId}: click to select its curve`, cells(m)));
  const table = (testId: string, caption: string, head: string[], rows: string[], total: string[]) => `
    <table data-testid="${testId}">
      <caption>${caption}</caption>
      <thead><tr><th scope="col">#</th>${head.map((h) => `<th scope="col">${h}</th>`).join('')}</tr></thead>
      <tbody>${rows.join('')}${row('total', 'All', 'The whole drawing', total)}</tbody>
    </table>`;
  const twoLines = (field: string, pctD: number, value: number) =>
    `${figure(field, pct(pctD))}<small>${escapeHtml(lengthOf(value, units))}</small>`;

  const size = table(
    'analysis-table-size',
    'Points and data size',
    ['points <small>freehand → keys / curve</small>', 'bytes <small>freehand → keys</small>', 'reduction'],
    strokeRow((m) => [
      `${figure('freehandPointCount', String(m.freehandPointCount))} → ${figure('keyCount', String(m.keyCount))} / ${figure('curvePointCount', String(m.curvePointCount))}`,
      `${figure('dataSize.freehandBytes', formatBytes(m.dataSize.freehandBytes))} → ${figure('dataSize.keyBytes', formatBytes(m.dataSize.keyBytes))}`,
      figure('dataSize.reductionPct', `${formatFigure(m.dataSize.reductionPct, 1)} %`),
    ]),
    [
      `${t.freehandPointCount} → ${t.keyCount} / ${t.curvePointCount}`,
      `${formatBytes(t.dataSize.freehandBytes)} → ${formatBytes(t.dataSize.keyBytes)}`,
      `${formatFigure(t.dataSize.reductionPct, 1)} %`,
    ],
  );
  const on = (m: AnalysisStroke) => m.deviationOnSurface ?? m.deviation.curveToFreehand;
  const ton = t.deviationOnSurface;
  const chord = t.deviation.curveToFreehand;
  const deviation = table(
    'analysis-table-deviation',
    'Deviation from the freehand stroke on the surface (% of D, model units)',
    ['mean', 'SD', 'max', 'max <small>chord</small>'],
    strokeRow((m) => [
      twoLines('deviationOnSurface.meanPctD', on(m).meanPctD, on(m).mean),
      twoLines('deviationOnSurface.stdPctD', on(m).stdPctD, on(m).std),
      twoLines('deviationOnSurface.maxPctD', on(m).maxPctD, on(m).max),
      twoLines(
        'deviation.curveToFreehand.maxPctD',
        m.deviation.curveToFreehand.maxPctD,
        m.deviation.curveToFreehand.max,
      ),
    ]),
    [
      twoLines(
        'total.deviationOnSurface.meanOfMeansPctD',
        ton?.meanOfMeansPctD ?? Number.NaN,
        ton?.meanOfMeans ?? Number.NaN,
      ),
      twoLines(
        'total.deviationOnSurfaceMeanOfStdsPctD',
        t.deviationOnSurfaceMeanOfStdsPctD,
        t.deviationOnSurfaceMeanOfStds,
      ),
      twoLines('total.deviationOnSurface.maxOfMaxPctD', ton?.maxOfMaxPctD ?? Number.NaN, ton?.maxOfMax ?? Number.NaN),
      twoLines('total.deviation.curveToFreehand.maxOfMaxPctD', chord.maxOfMaxPctD, chord.maxOfMax),
    ],
  );
  const angles = (prefix: string, a: { meanDeg: number; stdDeg: number }) =>
    `${figure(`${prefix}.meanDeg`, formatFigure(a.meanDeg, 2))} ± ${figure(`${prefix}.stdDeg`, formatFigure(a.stdDeg, 2))}`;
  const totalAngles = (a: { meanOfMeansDeg: number; meanOfStdsDeg: number }) =>
    `${formatFigure(a.meanOfMeansDeg, 2)} ± ${formatFigure(a.meanOfStdsDeg, 2)}`;
  const ts = t.smoothness;
  const smoothness = table(
    'analysis-table-smoothness',
    'Smoothness: turning angle, mean ± SD (°); lower is smoother',
    [
      'per vertex <small>freehand</small>',
      'per vertex <small>curve</small>',
      'resampled <small>freehand</small>',
      'resampled <small>curve</small>',
    ],
    strokeRow((m) => [
      angles('smoothness.freehand.perVertex', m.smoothness.freehand.perVertex),
      angles('smoothness.curve.perVertex', m.smoothness.curve.perVertex),
      angles('smoothness.freehand.resampled', m.smoothness.freehand.resampled),
      angles('smoothness.curve.resampled', m.smoothness.curve.resampled),
    ]),
    [
      totalAngles(ts.freehand.perVertex),
      totalAngles(ts.curve.perVertex),
      totalAngles(ts.freehand.resampled),
      totalAngles(ts.curve.resampled),
    ],
  );
  return size + deviation + smoothness;
}
