/**
 * Live tuning of the selected curves: a change of the vectorizer's settings re-vectorizes each selected
 * curve's freehand stroke in the worker and shows the result as a preview, coloured by its distance from the
 * stroke (the heat map), without touching the document; Accept writes every preview in one `doc.apply` (one
 * undo step), Discard, Escape, a new selection or another model drop it; so does an edit of a tuned curve (a
 * preview, or an answer still in the worker, made from an older record never lands). Curves without a stroke
 * (Tapline curves and eraser pieces, or whose stroke was removed) are left out, with a note. The trade-off
 * curve (size against deviation over a range of tolerances) is computed in the worker once tuning starts, one
 * tolerance per job, so that previews and other jobs get their turn between them; it fills in as they come.
 */

import { minimalRowsBytes } from '../core/csv/minimalRows';
import { coordinateDecimals } from '../core/csv/numberFormat';
import { keyIndexOf } from '../core/curves/keyIndex';
import type { DocOp } from '../core/document/DrawingDocument';
import type { CurveId, StrokeId } from '../core/document/ids';
import type { CurveRecord } from '../core/document/records';
import { S, SAMPLE_STRIDE } from '../core/document/samples';
import { corridorHalfWidth, type FollowSettings } from '../core/follow/followSettings';
import { reductionPct } from '../core/metrics/dataSize';
import { heatColors } from '../core/metrics/heatRamp';
import { distanceRange } from '../core/metrics/pointDeviation';
import type { TradeoffPoint } from '../core/metrics/tradeoff';
import { DEFAULT_SETTINGS } from '../core/vectorize/options';
import {
  applyTuning,
  DEFAULT_TUNING,
  fractionOf,
  parseSamplesPerSpan,
  parseTolerancePct,
  type TuningSettings,
  tradeoffTolerances,
  vectorizeSettingsOf,
} from '../core/vectorize/tuningSettings';
import { KEY_STRIDE, type VectorCurve } from '../core/vectorize/types';
import type { AppShell } from './AppShell';
import { formatLength } from './CurveActions';
import type { DrawingController, ModelSession } from './DrawingController';
import { TuningPanel, type TuningPanelState } from './TuningPanel';
import type { VectorizeController } from './VectorizeController';

/** A slider drag re-vectorizes at most this often (ms): each drag step would otherwise queue a job. */
const DRAG_DEBOUNCE_MS = 120;

/** Why a selected curve without a source stroke is not tuned (a Tapline curve and an eraser piece look alike). */
export const NO_FREEHAND_STROKE = 'no freehand stroke (drawn with Tapline, or left by the eraser)';

/** Said when a preview was made from a record of the curve that has changed since. */
const STALE_PREVIEW =
  'The curve changed while it was re-vectorized (a key dragged, an undo): change a setting to preview it again.';

/** A curve re-vectorized with the panel's settings, not yet in the document. */
interface Preview {
  curveId: CurveId;
  /** The record it would replace: an edit of the curve meanwhile (a drag, an undo) drops the preview. */
  base: CurveRecord;
  strokeId: StrokeId;
  curve: VectorCurve;
  /** Followed the feature (Follow on, and a feature was found). */
  followed: boolean;
  /** Each curve point's distance from the stroke on the surface; null when the worker could not say. */
  distances: Float64Array | null;
}

/** A document curve's own heat map (the toggle, without a preview): measured for this record. */
interface Heat {
  record: CurveRecord;
  distances: Float64Array;
}

/** What the QA handle reports of live tuning (`state().tuning`). */
export interface TuningQaState {
  /** The tuning section shows: one or more curves are selected. */
  active: boolean;
  /** The selected curves that are tuned (they have a freehand stroke). */
  curveIds: string[];
  /** Selected curves left out, and why. */
  excluded: { curveId: string; reason: string }[];
  /** The panel's settings, with the tolerance also as a fraction of D (`tolerance`). */
  settings: TuningSettings & { tolerance: number };
  /** Jobs of the current settings still in the worker. */
  pending: boolean;
  /** Tolerances of the trade-off still to come from the worker. */
  tradeoffPending: boolean;
  /** The note shown when a preview was dropped because its curve changed meanwhile. */
  stale: string | null;
  preview:
    | { curveId: string; keyCount: number; pointCount: number; maxDistance: number; meanDistance: number }[]
    | null;
  /** The heat map shown (model units); `curveId` is the first curve it colours. */
  heatmap: { curveId: string; min: number; max: number; units: string } | null;
  tradeoff: { tolerance: number; reductionPct: number; meanPctD: number; maxPctD: number }[] | null;
  error: string | null;
}

export class TuningController {
  readonly panel: TuningPanel;
  private settings: TuningSettings = { ...DEFAULT_TUNING };
  private heatmapOn = false;
  private session: ModelSession | null = null;
  /** The selection the state is for (ids joined; null before the first, and after another model opened). */
  private selectionKey: string | null = null;
  /** Bumped by every run and every drop: answers of an older generation are ignored. */
  private generation = 0;
  private pendingJobs = 0;
  private previews: Preview[] | null = null;
  private readonly heat = new Map<CurveId, Heat>();
  /** The record whose heat map is being measured, per curve: not asked again until it answers. */
  private readonly heatInFlight = new Map<CurveId, CurveRecord>();
  private heatPending = 0;
  /** Set when a preview was dropped because its curve changed while it was computed (cleared by a new run). */
  private stale: string | null = null;
  /** Tuning has started for this selection (the trade-off curve is computed from then on). */
  private tuned = false;
  private tradeoff: TradeoffPoint[] | null = null;
  /** The settings and strokes the trade-off is (being) computed for; '' for none. */
  private tradeoffKey = '';
  private tradeoffPending = false;
  private tradeoffError: string | null = null;
  private tradeoffWanted = true;
  private error: string | null = null;
  private debounce: ReturnType<typeof setTimeout> | null = null;
  /** Freehand bytes of each stroke (its rows never change), for the trade-off marker. */
  private readonly freehandBytes = new Map<StrokeId, number>();
  /** The state last rendered, kept so the chart redraws only when its data changes. */
  private shownTradeoff: TuningPanelState['tradeoff'] = null;
  private tradeoffSource: { points: TradeoffPoint[] | null; marker: string } = { points: null, marker: '' };

  constructor(
    private readonly drawing: DrawingController,
    private readonly vectorizer: VectorizeController,
    private readonly shell: AppShell,
    host: HTMLElement,
  ) {
    this.panel = new TuningPanel(host, {
      change: (changes, live) => this.change(changes, live),
      setToleranceText: (text) => this.parsed(() => ({ tolerancePct: parseTolerancePct(text) })),
      setSamplesText: (text) => this.parsed(() => ({ samplesPerSpan: parseSamplesPerSpan(text) })),
      accept: () => this.accept(),
      discard: () => this.discard(),
      setHeatmap: (on) => this.setHeatmap(on),
      setTradeoffOpen: (open) => {
        this.tradeoffWanted = open;
        if (open) this.requestTradeoff();
      },
    });
    drawing.stateListeners.add(() => this.update());
  }

  /** After any change of the drawing or the selection (the drawing controller's refresh). */
  update(): void {
    const s = this.drawing.session;
    if (s !== this.session) {
      // Another model: nothing of the old one's tuning may land on it (a pending drag step, jobs, the trade-off).
      this.cancelDebounce();
      this.drop();
      this.session = s;
      this.selectionKey = null;
      this.heat.clear();
      this.freehandBytes.clear();
    }
    const ids = s?.vector.selectedCurveIds ?? [];
    const key = ids.join(',');
    if (key !== this.selectionKey) {
      this.selectionKey = key;
      this.cancelDebounce();
      this.drop();
      this.stale = null;
      this.tuned = false;
      this.tradeoff = null;
      this.tradeoffKey = '';
      this.tradeoffPending = false;
      this.tradeoffError = null;
      this.error = null;
      this.settingsFromSelection();
    } else if (this.previews?.some((p) => s?.doc.getCurve(p.curveId) !== p.base)) {
      // The curve changed under its preview (a key dragged, an undo): the preview no longer shows what Accept does.
      this.drop();
    }
    this.refreshHeat();
    this.render();
  }

  /** A change from the panel; `live` (a slider drag) waits a moment for the next step. */
  change(changes: Partial<TuningSettings>, live: boolean): void {
    try {
      this.settings = applyTuning(this.settings, changes);
      this.error = null;
    } catch (error) {
      this.refuse((error as Error).message);
      return;
    }
    this.cancelDebounce();
    if (live) {
      this.debounce = setTimeout(() => {
        this.debounce = null;
        this.run();
      }, DRAG_DEBOUNCE_MS);
      this.render();
    } else this.run();
  }

  /** Replaces the tuned curves with their previews in one undo step. */
  accept(): void {
    const s = this.session;
    const previews = this.previews;
    if (!s || !previews || this.pendingJobs > 0 || this.drawing.readOnly) return;
    // A preview of an older record of its curve would overwrite the edit made since (update() drops it first,
    // but Accept must never write one).
    if (previews.some((p) => s.doc.getCurve(p.curveId) !== p.base)) {
      this.drop();
      this.refuse(`Not accepted: ${STALE_PREVIEW}`);
      return;
    }
    const follow = this.followSettings(s);
    // A Catmull-Rom curve keeps its kind and points per span, so that later key edits lay it the same way.
    const { smoothing, catmullRomKind, samplesPerSpan } = this.settings;
    const isDefault =
      catmullRomKind === DEFAULT_SETTINGS.catmullRomKind && samplesPerSpan === DEFAULT_SETTINGS.samplesPerSpan;
    const spline = smoothing === 'catmull-rom' ? { spline: isDefault ? null : { catmullRomKind, samplesPerSpan } } : {};
    const ops: DocOp[] = [];
    for (const p of previews) {
      const { keys, curve: points, closed } = p.curve;
      ops.push({
        type: 'updateCurve',
        id: p.curveId,
        changes: {
          keys,
          points,
          keyIndex: keyIndexOf(keys, points, 1e-9 * s.diagonal),
          closed,
          smoothing: p.followed ? 'follow' : this.settings.smoothing,
          follow: p.followed ? follow : null,
          ...spline,
        },
      });
    }
    this.drop();
    try {
      if (ops.length) s.doc.apply(ops);
    } catch (error) {
      this.refuse(`Accept failed: ${(error as Error).message} The curves are unchanged.`);
    }
    this.render();
  }

  /** Drops the preview: the curves show as the document has them. */
  discard(): void {
    this.cancelDebounce();
    this.drop();
    this.refreshHeat();
    this.render();
  }

  setHeatmap(on: boolean): void {
    this.heatmapOn = on;
    if (!on && !this.previews) {
      this.session?.curves.clearOverlays();
      this.heat.clear();
    }
    // Looking at the curves' deviation is tuning too: the trade-off shows where they stand.
    if (on) this.tuned = true;
    this.refreshHeat();
    this.requestTradeoff();
    this.render();
  }

  qaState(): TuningQaState {
    const s = this.session;
    const { eligible, excluded } = this.targets();
    const heat = this.heatShown();
    return {
      active: eligible.length + excluded.length > 0,
      curveIds: eligible.map((c) => c.id),
      excluded: excluded.map(({ curve, reason }) => ({ curveId: curve.id, reason })),
      settings: { ...this.settings, tolerance: fractionOf(this.settings.tolerancePct) },
      pending: this.pendingJobs > 0 || this.debounce !== null,
      tradeoffPending: this.tradeoffPending,
      stale: this.stale,
      preview:
        this.previews?.map((p) => {
          const range = p.distances ? distanceRange(p.distances) : { max: Number.NaN, mean: Number.NaN };
          return {
            curveId: p.curveId,
            keyCount: p.curve.keys.length / KEY_STRIDE,
            pointCount: p.curve.curve.length / 3,
            maxDistance: range.max,
            meanDistance: range.mean,
          };
        }) ?? null,
      heatmap:
        heat && s
          ? { curveId: heat.curveId, min: heat.min, max: heat.max, units: s.model.units ?? 'model units' }
          : null,
      tradeoff:
        this.tradeoff?.map(({ tolerance, reductionPct, meanPctD, maxPctD }) => ({
          tolerance,
          reductionPct,
          meanPctD,
          maxPctD,
        })) ?? null,
      error: this.error,
    };
  }

  /** The selected curves split into those with a freehand stroke and those without (and why). */
  private targets(): { eligible: CurveRecord[]; excluded: { curve: CurveRecord; reason: string }[] } {
    const s = this.session;
    const eligible: CurveRecord[] = [];
    const excluded: { curve: CurveRecord; reason: string }[] = [];
    if (!s) return { eligible, excluded };
    for (const id of s.vector.selectedCurveIds) {
      const curve = s.doc.getCurve(id);
      if (!curve) continue;
      const stroke = curve.sourceStrokeId ? s.doc.getStroke(curve.sourceStrokeId) : undefined;
      if (curve.sourceStrokeId === null) excluded.push({ curve, reason: NO_FREEHAND_STROKE });
      else if (!stroke) excluded.push({ curve, reason: 'its freehand stroke was removed' });
      else if (stroke.samples.length < SAMPLE_STRIDE) excluded.push({ curve, reason: 'its stroke has no samples' });
      else eligible.push(curve);
    }
    return { eligible, excluded };
  }

  /** A new selection starts from its first tunable curve's smoothing and Follow; the tolerance stays. */
  private settingsFromSelection(): void {
    const first = this.targets().eligible[0];
    if (!first) return;
    const followed = first.smoothing === 'follow';
    this.settings = {
      ...this.settings,
      smoothing: followed ? this.settings.smoothing : first.smoothing,
      catmullRomKind: first.spline?.catmullRomKind ?? DEFAULT_SETTINGS.catmullRomKind,
      samplesPerSpan: first.spline?.samplesPerSpan ?? DEFAULT_SETTINGS.samplesPerSpan,
      follow: followed,
    };
  }

  /** Re-vectorizes every tunable selected curve with the current settings (a newer run supersedes). */
  private run(): void {
    const s = this.session;
    const { eligible } = this.targets();
    if (!s || eligible.length === 0) return;
    const generation = ++this.generation;
    const settings = vectorizeSettingsOf(this.settings);
    const follow = this.followSettings(s);
    const results: (Preview | null)[] = eligible.map(() => null);
    this.pendingJobs = eligible.length;
    this.tuned = true;
    this.error = null;
    this.stale = null;
    const current = () => generation === this.generation && this.session === s;
    eligible.forEach((curve, i) => {
      const strokeId = curve.sourceStrokeId as StrokeId;
      this.vectorizer
        .vectorizeStrokeTimed(strokeId, settings, follow)
        .then(async (outcome) => {
          if (!current() || !outcome) return;
          const followed = follow !== null && outcome.follow?.followed === true;
          const distances = await this.vectorizer
            .pointDistances(`tune:${curve.id}`, strokeId, outcome.curve.curve, outcome.curve.closed)
            .catch(() => null);
          results[i] = { curveId: curve.id, base: curve, strokeId, curve: outcome.curve, followed, distances };
        })
        .catch((error: unknown) => {
          // The vectorize controller has shown the message; the panel keeps it beside the controls.
          if (current()) this.error = error instanceof Error ? error.message : String(error);
        })
        .finally(() => {
          if (!current()) return;
          this.pendingJobs--;
          if (this.pendingJobs > 0) return;
          const done = results.filter((p): p is Preview => p !== null);
          // A key dragged or an undo while the jobs ran: the answer is of an older record, and does not land.
          const fresh = done.filter((p) => s.doc.getCurve(p.curveId) === p.base);
          if (fresh.length < done.length) this.stale = STALE_PREVIEW;
          this.previews = fresh.length ? fresh : null;
          this.showOverlays();
          this.render();
        });
    });
    this.requestTradeoff();
    this.render();
  }

  /** Forgets the preview and the jobs under way; overlays go (the heat map's come back with refreshHeat). */
  private drop(): void {
    this.generation++;
    this.pendingJobs = 0;
    const hadOverlays = this.previews !== null || this.heat.size > 0;
    this.previews = null;
    if (hadOverlays) this.session?.curves.clearOverlays();
    this.heat.clear();
    // Their answers are ignored now (another generation): the curves may be asked again.
    this.heatInFlight.clear();
  }

  private cancelDebounce(): void {
    if (this.debounce !== null) clearTimeout(this.debounce);
    this.debounce = null;
  }

  /**
   * With the toggle on and no preview: measures each tunable curve whose record has no heat map yet, once per
   * record (not again while it is measured), and not during a key drag (a new record every frame).
   */
  private refreshHeat(): void {
    const s = this.session;
    if (!s || !this.heatmapOn || this.previews !== null || s.vector.isDragging) return;
    const generation = this.generation;
    for (const curve of this.targets().eligible) {
      if (this.heat.get(curve.id)?.record === curve || this.heatInFlight.get(curve.id) === curve) continue;
      this.heatInFlight.set(curve.id, curve);
      this.heatPending++;
      const strokeId = curve.sourceStrokeId as StrokeId;
      this.vectorizer
        .pointDistances(`heat:${curve.id}`, strokeId, curve.points, curve.closed)
        .then((distances) => {
          // A newer record of the curve, a preview or another selection since: this answer is stale.
          if (!distances || generation !== this.generation || s.doc.getCurve(curve.id) !== curve) return;
          if (!this.heatmapOn || this.previews !== null) return;
          this.heat.set(curve.id, { record: curve, distances });
          this.showOverlays();
        })
        .catch((error: unknown) => {
          if (generation === this.generation) this.error = `Heat map: ${(error as Error).message}`;
        })
        .finally(() => {
          if (this.heatInFlight.get(curve.id) === curve) this.heatInFlight.delete(curve.id);
          this.heatPending--;
          this.render();
        });
    }
  }

  /** The heat map's curves with their distances: the previews', else the toggle's; one range for all. */
  private heatEntries(): { curveId: CurveId; distances: Float64Array; points: Float64Array | null }[] {
    if (this.previews)
      return this.previews.flatMap((p) =>
        p.distances ? [{ curveId: p.curveId, distances: p.distances, points: p.curve.curve }] : [],
      );
    const s = this.session;
    return [...this.heat.entries()]
      .filter(([id, h]) => s?.doc.getCurve(id) === h.record)
      .map(([curveId, h]) => ({ curveId, distances: h.distances, points: null }));
  }

  private heatShown(): { curveId: CurveId; min: number; max: number } | null {
    const entries = this.heatEntries();
    if (entries.length === 0) return null;
    let min = Number.POSITIVE_INFINITY;
    let max = 0;
    for (const e of entries) {
      const r = distanceRange(e.distances);
      min = Math.min(min, r.min);
      max = Math.max(max, r.max);
    }
    return { curveId: entries[0].curveId, min, max };
  }

  /** Puts the previews (or the toggle's heat maps) on the curves, coloured on one shared ramp. */
  private showOverlays(): void {
    const s = this.session;
    if (!s) return;
    s.curves.clearOverlays();
    const range = this.heatShown();
    for (const e of this.heatEntries())
      s.curves.setOverlay(e.curveId, e.points, heatColors(e.distances, range?.max ?? 0));
    // A preview the worker could not measure still shows, in its curve's colour.
    for (const p of this.previews ?? []) {
      if (p.distances) continue;
      const color = s.doc.getCurve(p.curveId)?.color ?? [1, 1, 1];
      const n = p.curve.curve.length / 3;
      const flat = new Float32Array(n * 3);
      for (let i = 0; i < n; i++) flat.set(color, i * 3);
      s.curves.setOverlay(p.curveId, p.curve.curve, flat);
    }
  }

  /**
   * The trade-off curve for the tuned strokes and the settings but the tolerance, once tuning started: one job
   * per tolerance, the next sent when the last answered, so a preview, a Vectorize or the metrics asked for
   * meanwhile wait for one tolerance at most, not for all of them. The chart fills in as points arrive; other
   * settings (or strokes) start it afresh and stop the old one.
   */
  private requestTradeoff(): void {
    const { eligible } = this.targets();
    if (!this.tradeoffWanted || !this.tuned || eligible.length === 0) return;
    const { tolerancePct: _, ...rest } = this.settings;
    const strokeIds = eligible.map((c) => c.sourceStrokeId as StrokeId);
    const key = JSON.stringify({ rest, strokeIds });
    if (key === this.tradeoffKey) return;
    this.tradeoffKey = key;
    this.tradeoffPending = true;
    this.tradeoffError = null;
    this.tradeoff = null;
    const settings = vectorizeSettingsOf(this.settings);
    delete settings.tolerance;
    const tolerances = tradeoffTolerances();
    const points: TradeoffPoint[] = [];
    const next = (): void => {
      if (key !== this.tradeoffKey) return;
      if (points.length === tolerances.length) {
        this.tradeoffPending = false;
        this.render();
        return;
      }
      this.vectorizer.tradeoff(strokeIds, settings, [tolerances[points.length]]).then(
        (answer) => {
          // Null: a newer trade-off superseded it in the worker (and runs instead).
          if (key !== this.tradeoffKey || !answer) return;
          points.push(...answer);
          this.tradeoff = points.slice();
          this.render();
          next();
        },
        (error: unknown) => {
          if (key !== this.tradeoffKey) return;
          this.tradeoffPending = false;
          this.tradeoffKey = '';
          this.tradeoffError = `Trade-off not computed: ${(error as Error).message}`;
          this.render();
        },
      );
    };
    next();
  }

  /** The current setting on the trade-off chart: the previews' size and deviation, else the toggle's curves'. */
  private marker(): { reductionPct: number; meanPctD: number; maxPctD: number } | null {
    const s = this.session;
    if (!s) return null;
    const decimals = coordinateDecimals(s.diagonal);
    const items = this.previews
      ? this.previews.map((p) => ({ strokeId: p.strokeId, keys: p.curve.keys, distances: p.distances }))
      : this.heatEntries().flatMap((e) => {
          const curve = s.doc.getCurve(e.curveId);
          return curve?.sourceStrokeId
            ? [{ strokeId: curve.sourceStrokeId, keys: curve.keys, distances: e.distances as Float64Array | null }]
            : [];
        });
    if (items.length === 0 || items.some((i) => i.distances === null)) return null;
    let before = 0;
    let after = 0;
    let sum = 0;
    let count = 0;
    let max = 0;
    for (const item of items) {
      before += this.freehandBytesOf(s, item.strokeId, decimals);
      after += minimalRowsBytes(item.strokeId, 'vector', 'key', item.keys, KEY_STRIDE, decimals);
      const r = distanceRange(item.distances as Float64Array);
      sum += r.mean * (item.distances as Float64Array).length;
      count += (item.distances as Float64Array).length;
      max = Math.max(max, r.max);
    }
    const pct = 100 / s.diagonal;
    return { reductionPct: reductionPct(before, after), meanPctD: count ? (sum / count) * pct : 0, maxPctD: max * pct };
  }

  private freehandBytesOf(s: ModelSession, id: StrokeId, decimals: number): number {
    let bytes = this.freehandBytes.get(id);
    if (bytes === undefined) {
      const samples = s.doc.getStroke(id)?.samples ?? new Float64Array(0);
      const n = samples.length / SAMPLE_STRIDE;
      const points = new Float64Array(n * 3);
      for (let i = 0; i < n; i++) {
        points[i * 3] = samples[i * SAMPLE_STRIDE + S.px];
        points[i * 3 + 1] = samples[i * SAMPLE_STRIDE + S.py];
        points[i * 3 + 2] = samples[i * SAMPLE_STRIDE + S.pz];
      }
      bytes = minimalRowsBytes(id, 'freehand', '', points, 3, decimals);
      this.freehandBytes.set(id, bytes);
    }
    return bytes;
  }

  /** The Vectors panel's Follow settings, the default corridor resolved as a new followed curve stores it. */
  private followSettings(s: ModelSession): FollowSettings | null {
    if (!this.settings.follow) return null;
    const f = this.drawing.follow.settings;
    const settings = { measures: f.measures, corridor: f.corridor };
    if (settings.corridor !== null) return settings;
    return { ...settings, corridor: corridorHalfWidth(settings, s.diagonal, s.projector.worldPerModel) / s.diagonal };
  }

  private parsed(read: () => Partial<TuningSettings>): void {
    let changes: Partial<TuningSettings>;
    try {
      changes = read();
    } catch (error) {
      this.refuse((error as Error).message);
      return;
    }
    this.change(changes, false);
  }

  /** A refused value: said in the panel and in the message area; the settings stay as they were. */
  private refuse(message: string): void {
    this.error = message;
    this.shell.showMessage('warning', message);
    this.render();
  }

  private render(): void {
    const s = this.session;
    const { eligible, excluded } = this.targets();
    const visible = !!s && eligible.length + excluded.length > 0;
    if (!s || !visible) {
      this.panel.render({ ...this.emptyState(), visible: false });
      return;
    }
    const units = s.model.units;
    const heat = this.heatShown();
    const busy = this.pendingJobs > 0 || this.debounce !== null;
    const plural = (n: number, what: string) => `${n} ${what}${n === 1 ? '' : 's'}`;
    const marker = this.marker();
    const markerKey = marker ? `${marker.reductionPct},${marker.meanPctD},${marker.maxPctD}` : '';
    if (this.tradeoffSource.points !== this.tradeoff || this.tradeoffSource.marker !== markerKey) {
      this.tradeoffSource = { points: this.tradeoff, marker: markerKey };
      this.shownTradeoff = this.tradeoff ? { points: this.tradeoff, marker } : null;
    }
    this.panel.render({
      visible,
      target:
        eligible.length > 0
          ? `Tuning ${plural(eligible.length, 'curve')} from ${eligible.length === 1 ? 'its freehand stroke' : 'their freehand strokes'}.`
          : 'Nothing to tune: no selected curve has a freehand stroke.',
      excluded: excluded.length
        ? `Excluded: ${excluded.map((e) => `${curveLabel(s, e.curve)} (${e.reason})`).join('; ')}.`
        : null,
      tunable: eligible.length > 0,
      settings: this.settings,
      toleranceLength: `= ${formatLength((this.settings.tolerancePct / 100) * s.diagonal, units)}`,
      heatmapOn: this.heatmapOn,
      legend: heat ? [formatLength(0, units), formatLength(heat.max / 2, units), formatLength(heat.max, units)] : null,
      status: this.statusText(s, busy),
      error: this.error,
      canAccept: !busy && this.previews !== null && !this.drawing.readOnly,
      canDiscard: this.previews !== null || busy,
      tradeoff: this.shownTradeoff,
      tradeoffStatus: this.tradeoffError
        ? this.tradeoffError
        : this.tradeoffPending
          ? `computing the trade-off… (${this.tradeoff?.length ?? 0} of ${tradeoffTolerances().length} tolerances)`
          : this.tradeoff
            ? `10 tolerances, 0.05–3 % of D${this.settings.follow ? ' (without Follow)' : ''}; ◆ current setting`
            : 'Shown once tuning starts.',
    });
  }

  private statusText(s: ModelSession, busy: boolean): string {
    if (busy) return 're-vectorizing…';
    if (this.previews) {
      const before = this.previews.reduce((n, p) => n + (s.doc.getCurve(p.curveId)?.keys.length ?? 0) / KEY_STRIDE, 0);
      const after = this.previews.reduce((n, p) => n + p.curve.keys.length / KEY_STRIDE, 0);
      const heat = this.heatShown();
      const far = heat ? ` · max ${formatLength(heat.max, s.model.units)} from the stroke` : '';
      return `Preview: ${before} → ${after} key points${far}. Accept or Discard.`;
    }
    if (this.heatPending > 0) return 'measuring the heat map…';
    return this.stale ?? 'Change a setting to preview.';
  }

  private emptyState(): TuningPanelState {
    return {
      visible: false,
      target: '',
      excluded: null,
      tunable: false,
      settings: this.settings,
      toleranceLength: '',
      heatmapOn: this.heatmapOn,
      legend: null,
      status: '',
      error: null,
      canAccept: false,
      canDiscard: false,
      tradeoff: null,
      tradeoffStatus: '',
    };
  }
}

/** A curve as the panel names it: its position in the drawing ("curve 3"). */
function curveLabel(s: ModelSession, curve: CurveRecord): string {
  return `curve ${s.doc.getCurves().indexOf(curve) + 1}`;
}
