/**
 * The live-tuning section of the Vectors panel: the vectorizer's settings for the selected curves (tolerance,
 * smoothing, Catmull-Rom kind, points per span, Follow), the preview's Accept / Discard, the heat map's toggle
 * and legend, and the trade-off chart. Plain DOM with stable `data-testid`s, redrawn from state; intents go
 * out through callbacks (TuningController holds the state).
 */
import { heatRampCss } from '../core/metrics/heatRamp';
import { CATMULL_ROM_KINDS, type CatmullRomKind, type Smoothing } from '../core/vectorize/options';
import {
  SAMPLES_PER_SPAN_MAX,
  TOLERANCE_PCT_MAX,
  TOLERANCE_PCT_MIN,
  type TuningSettings,
  tolerancePctAt,
  tolerancePosition,
} from '../core/vectorize/tuningSettings';
import { TradeoffChart, type TradeoffChartPoint, type TradeoffMarker } from './TradeoffChart';

export interface TuningPanelState {
  /** One or more curves are selected. */
  visible: boolean;
  /** What is tuned ("2 curves, from their freehand strokes"). */
  target: string;
  /** The selected curves that cannot be tuned, and why; null when none. */
  excluded: string | null;
  /** Whether any selected curve can be tuned. */
  tunable: boolean;
  settings: TuningSettings;
  /** The tolerance as a length on this model ("= 6.6 mm"). */
  toleranceLength: string;
  heatmapOn: boolean;
  /** The legend's three ticks (0, half, max) with units; null while no heat map shows. */
  legend: [string, string, string] | null;
  /** What the preview is doing or shows. */
  status: string;
  /** The last refused value or failed job, in words; null when all is well. */
  error: string | null;
  canAccept: boolean;
  canDiscard: boolean;
  tradeoff: { points: TradeoffChartPoint[]; marker: TradeoffMarker | null } | null;
  tradeoffStatus: string;
}

export interface TuningPanelIntents {
  /** `live`: a slider is being dragged (the controller debounces). */
  change(changes: Partial<TuningSettings>, live: boolean): void;
  /** A tolerance typed in % of D (checked, a bad one refused with a message). */
  setToleranceText(text: string): void;
  /** Points per span typed (checked likewise). */
  setSamplesText(text: string): void;
  accept(): void;
  discard(): void;
  setHeatmap(on: boolean): void;
  setTradeoffOpen(open: boolean): void;
}

const SLIDER_STEPS = 1000;
const KIND_LABELS: Record<CatmullRomKind, string> = {
  centripetal: 'centripetal',
  uniform: 'uniform',
  chordal: 'chordal',
};

export class TuningPanel {
  readonly element: HTMLElement;
  private readonly q: <T extends HTMLElement>(id: string) => T;
  private readonly chart: TradeoffChart;
  private shownTradeoff: TuningPanelState['tradeoff'] = null;

  constructor(host: HTMLElement, intents: TuningPanelIntents) {
    const el = document.createElement('fieldset');
    el.className = 'tuning';
    el.dataset.testid = 'tuning-panel';
    el.hidden = true;
    el.innerHTML = `
      <legend title="Vectorize the selected curves again from their freehand strokes with other settings, and compare before accepting">Live tuning</legend>
      <p class="note" data-testid="tuning-target"></p>
      <p class="note warning" data-testid="tuning-excluded" hidden></p>
      <p class="warning" data-testid="tuning-warning">Accepting replaces the key points of the tuned curves: key edits made on them are lost.</p>
      <label class="row" title="Largest distance allowed between the curve and its freehand stroke, in % of the model diagonal (${TOLERANCE_PCT_MIN}–${TOLERANCE_PCT_MAX} %): larger means fewer key points">Tolerance
        <input type="range" min="0" max="${SLIDER_STEPS}" step="1" data-testid="tuning-tolerance-slider" aria-label="Tolerance, log scale" /></label>
      <label class="row" title="The tolerance typed exactly, in % of the model diagonal (${TOLERANCE_PCT_MIN}–${TOLERANCE_PCT_MAX})">% of D
        <input type="number" min="${TOLERANCE_PCT_MIN}" max="${TOLERANCE_PCT_MAX}" step="0.01" data-testid="tuning-tolerance" aria-label="Tolerance, % of the model diagonal" />
        <span data-testid="tuning-tolerance-length"></span></label>
      <label class="row" title="How the curve runs between its key points: Catmull-Rom passes through them, Chaikin cuts their corners, none joins them with straight surface lines">Smoothing
        <select data-testid="tuning-smoothing">
          <option value="catmull-rom">Catmull-Rom</option>
          <option value="chaikin">Chaikin</option>
          <option value="none">none (surface lines)</option>
        </select></label>
      <label class="row" title="Catmull-Rom parameterization: centripetal never forms cusps or loops; uniform and chordal as in the literature">Kind
        <select data-testid="tuning-kind">
          ${CATMULL_ROM_KINDS.map((k) => `<option value="${k}">${KIND_LABELS[k]}</option>`).join('')}
        </select></label>
      <label class="row" title="Points the Catmull-Rom smoothing inserts in each span between two keys (0–${SAMPLES_PER_SPAN_MAX}; the paper used 1)">Per span
        <input type="number" min="0" max="${SAMPLES_PER_SPAN_MAX}" step="1" data-testid="tuning-samples" aria-label="Points inserted per span" /></label>
      <label class="toggle" title="Follow the visible feature near each stroke, with the cost and corridor of Follow the feature above">
        <input type="checkbox" data-testid="tuning-follow" /> Follow the feature</label>
      <label class="toggle" title="Colour the selected curves by their distance from their freehand strokes (always on while a preview shows)">
        <input type="checkbox" data-testid="heatmap-toggle" /> Heat map</label>
      <div class="heat-legend" data-testid="heatmap-legend" hidden title="Distance of each curve point from its freehand stroke laid on the surface">
        <div class="heat-bar" data-testid="heatmap-bar"></div>
        <div class="heat-ticks"><span data-testid="heatmap-tick-0"></span><span data-testid="heatmap-tick-1"></span><span data-testid="heatmap-tick-2"></span></div>
      </div>
      <p class="note" data-testid="tuning-status" aria-live="polite"></p>
      <p class="warning" data-testid="tuning-error" role="alert" hidden></p>
      <div class="actions">
        <button type="button" data-testid="tuning-accept" title="Replace the tuned curves with the preview: one undo step">Accept</button>
        <button type="button" data-testid="tuning-discard" title="Drop the preview; the curves stay as they are (Escape)">Discard</button>
      </div>
      <details data-testid="tradeoff" open>
        <summary title="Data-size reduction against deviation from the strokes for tolerances from 0.05 % to 3 % of D; the diamonds mark the current setting">Trade-off</summary>
        <div class="tradeoff-chart"><canvas data-testid="tradeoff-chart" role="img" aria-label="Size reduction against deviation over a range of tolerances"></canvas></div>
        <p class="note" data-testid="tradeoff-status"></p>
      </details>`;
    host.append(el);
    this.element = el;
    this.q = <T extends HTMLElement>(id: string) => el.querySelector(`[data-testid="${id}"]`) as T;
    const q = this.q;
    this.chart = new TradeoffChart(q<HTMLCanvasElement>('tradeoff-chart'));
    q('heatmap-bar').style.background = heatRampCss();
    const slider = q<HTMLInputElement>('tuning-tolerance-slider');
    const pctOf = () => tolerancePctAt(Number(slider.value) / SLIDER_STEPS);
    slider.addEventListener('input', () => intents.change({ tolerancePct: pctOf() }, true));
    slider.addEventListener('change', () => intents.change({ tolerancePct: pctOf() }, false));
    const tolerance = q<HTMLInputElement>('tuning-tolerance');
    // The raw text: the controller says what is wrong with a bad one (the browser would give "").
    tolerance.addEventListener('change', () =>
      intents.setToleranceText(tolerance.validity.badInput ? 'not a number' : tolerance.value),
    );
    const smoothing = q<HTMLSelectElement>('tuning-smoothing');
    smoothing.addEventListener('change', () => intents.change({ smoothing: smoothing.value as Smoothing }, false));
    const kind = q<HTMLSelectElement>('tuning-kind');
    kind.addEventListener('change', () => intents.change({ catmullRomKind: kind.value as CatmullRomKind }, false));
    const samples = q<HTMLInputElement>('tuning-samples');
    samples.addEventListener('change', () =>
      intents.setSamplesText(samples.validity.badInput ? 'not a number' : samples.value),
    );
    const follow = q<HTMLInputElement>('tuning-follow');
    follow.addEventListener('change', () => intents.change({ follow: follow.checked }, false));
    const heat = q<HTMLInputElement>('heatmap-toggle');
    heat.addEventListener('change', () => intents.setHeatmap(heat.checked));
    q('tuning-accept').addEventListener('click', () => intents.accept());
    q('tuning-discard').addEventListener('click', () => intents.discard());
    const details = q<HTMLDetailsElement>('tradeoff');
    details.addEventListener('toggle', () => intents.setTradeoffOpen(details.open));
    // Escape in the section's fields drops the preview (the app's Escape does not reach text inputs).
    el.addEventListener('keydown', (e) => {
      if (e.key !== 'Escape') return;
      e.stopPropagation();
      intents.discard();
    });
  }

  get tradeoffOpen(): boolean {
    return this.q<HTMLDetailsElement>('tradeoff').open;
  }

  render(s: TuningPanelState): void {
    const q = this.q;
    this.element.hidden = !s.visible;
    if (!s.visible) return;
    q('tuning-target').textContent = s.target;
    const excluded = q('tuning-excluded');
    excluded.hidden = s.excluded === null;
    excluded.textContent = s.excluded ?? '';
    const t = s.settings;
    const editable = s.tunable;
    const slider = q<HTMLInputElement>('tuning-tolerance-slider');
    if (document.activeElement !== slider)
      slider.value = String(Math.round(tolerancePosition(t.tolerancePct) * SLIDER_STEPS));
    const tolerance = q<HTMLInputElement>('tuning-tolerance');
    if (document.activeElement !== tolerance) tolerance.value = String(t.tolerancePct);
    q('tuning-tolerance-length').textContent = s.toleranceLength;
    q<HTMLSelectElement>('tuning-smoothing').value = t.smoothing;
    const kind = q<HTMLSelectElement>('tuning-kind');
    kind.value = t.catmullRomKind;
    kind.disabled = !editable || t.smoothing !== 'catmull-rom';
    const samples = q<HTMLInputElement>('tuning-samples');
    if (document.activeElement !== samples) samples.value = String(t.samplesPerSpan);
    samples.disabled = !editable || t.smoothing !== 'catmull-rom';
    q<HTMLInputElement>('tuning-follow').checked = t.follow;
    for (const id of ['tuning-tolerance-slider', 'tuning-tolerance', 'tuning-smoothing', 'tuning-follow'])
      q<HTMLInputElement>(id).disabled = !editable;
    const heat = q<HTMLInputElement>('heatmap-toggle');
    heat.checked = s.heatmapOn;
    heat.disabled = !editable;
    const legend = q('heatmap-legend');
    legend.hidden = s.legend === null;
    if (s.legend)
      s.legend.forEach((text, i) => {
        q(`heatmap-tick-${i}`).textContent = text;
      });
    q('tuning-status').textContent = s.status;
    const error = q('tuning-error');
    error.hidden = s.error === null;
    error.textContent = s.error ?? '';
    q<HTMLButtonElement>('tuning-accept').disabled = !s.canAccept;
    q<HTMLButtonElement>('tuning-discard').disabled = !s.canDiscard;
    q('tradeoff-status').textContent = s.tradeoffStatus;
    if (s.tradeoff !== this.shownTradeoff) {
      this.shownTradeoff = s.tradeoff;
      if (s.tradeoff) void this.chart.show(s.tradeoff.points, s.tradeoff.marker);
      else this.chart.clear();
    }
  }

  dispose(): void {
    this.chart.dispose();
    this.element.remove();
  }
}
