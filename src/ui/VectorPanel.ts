/**
 * The vector side of the panel: the Vectorize action with what to do with the bitmap, the Tapline
 * controls and key-point snapping, the selected curve (measurements, colour, width, open/closed, smoothing, delete), and the
 * model's display scale. Plain DOM with stable `data-testid`s, redrawn from state; intents go out through
 * callbacks.
 */
import { FOLLOW_MEASURES, type FollowMeasure } from '../core/follow/followSettings';
import type { CurveSmoothing } from '../core/vectorize/options';

/** What happens to the paint of strokes once they are vectorized. */
export type BitmapPolicy = 'keep' | 'hide' | 'remove';

export interface SelectedCurveState {
  id: string;
  colorHex: string;
  width: number;
  closed: boolean;
  smoothing: CurveSmoothing;
  keyCount: number;
  selectedKey: number | null;
  /** Formatted, with units. */
  length: string;
  /** Formatted area for closed curves; the reason when it cannot be measured; null for open curves. */
  area: string | null;
  /** Its structural orientation in words ("dip 60° → 098° · planarity 0.93"), or why it has none. */
  orientation: string;
  /** True when the curve defines no plane (the text is then a warning). */
  orientationUndefined: boolean;
}

/** The Follow controls: on/off, the cost (one measure or a mix), the corridor. */
export interface FollowPanelState {
  enabled: boolean;
  /** The single measure in use, or 'mix' for a weighted mix. */
  measure: FollowMeasure | 'mix';
  /** The cost as the CLI writes it ("darkness", "darkness:0.7,gradient:0.3"). */
  mix: string;
  /** Corridor half-width in % of D, or null for the default. */
  corridorPercent: number | null;
  /** What the default corridor is here ("2 % of D = 4.7 cm"). */
  corridorDefault: string;
  /** How the last Vectorize with Follow went, or ''. */
  status: string;
}

export interface VectorPanelState {
  /** Strokes the Vectorize button would convert (visible, not yet vectorized). */
  vectorizable: number;
  vectorizing: boolean;
  bitmapPolicy: BitmapPolicy;
  /** Strokes that have a curve (the show/hide/remove buttons act on them). */
  vectorizedStrokes: number;
  /** Keys placed so far in the Tapline being drawn (0: none). */
  draftKeys: number;
  selected: SelectedCurveState | null;
  /** Curves selected together (Shift/Ctrl+tap), with their joint orientation; null with fewer than two. */
  group: { count: number; orientation: string; orientationUndefined: boolean } | null;
  follow: FollowPanelState;
  curveCount: number;
  modelScale: number;
  snapToKeys: boolean;
  /** Every curve's orientation is drawn as a disc on the model. */
  showDiscs: boolean;
}

export interface VectorPanelIntents {
  vectorize(): void;
  setBitmapPolicy(policy: BitmapPolicy): void;
  /** Applies a policy now to the paint of every stroke that already has a curve. */
  applyToVectorized(policy: BitmapPolicy): void;
  finishDraft(closed: boolean): void;
  cancelDraft(): void;
  setCurveColor(hex: string): void;
  setCurveWidth(width: number): void;
  setClosed(closed: boolean): void;
  setSmoothing(smoothing: CurveSmoothing): void;
  /** Changes the Follow settings (a mix is given as text, as the CLI takes it). */
  setFollow(changes: {
    enabled?: boolean;
    measure?: FollowMeasure;
    mix?: string;
    corridorPercent?: number | null;
  }): void;
  deleteKey(): void;
  deleteCurve(): void;
  setModelScale(scale: number): void;
  setSnapToKeys(on: boolean): void;
  setShowDiscs(on: boolean): void;
}

const MEASURE_LABELS: Record<FollowMeasure, string> = {
  darkness: 'darkness (dark trace)',
  lightness: 'lightness (light vein)',
  similarity: 'colour like the ends',
  gradient: 'colour change (contact)',
  valley: 'valley (surface crease)',
  ridge: 'ridge (surface edge)',
};

/** The scale slider spans 1/10× … 10×, logarithmically. */
const SCALE_RANGE = 10;

export class VectorPanel {
  readonly element: HTMLElement;
  private readonly q: <T extends HTMLElement>(id: string) => T;
  private state: VectorPanelState | null = null;

  constructor(host: HTMLElement, intents: VectorPanelIntents) {
    const el = document.createElement('section');
    el.className = 'vector-panel';
    el.dataset.testid = 'vector-panel';
    el.innerHTML = `
      <header>Vectors</header>
      <div class="actions">
        <button type="button" data-testid="vectorize" title="Vectorize every visible stroke that has no curve yet (Shift+V)">Vectorize</button>
        <span data-testid="vectorize-status"></span>
      </div>
      <fieldset class="follow" data-testid="follow-controls">
        <label class="toggle" title="Vectorize and Tapline segments follow the visible feature (a fault trace, a contact) inside a corridor around the stroke (Shift+F)">
          <input type="checkbox" data-testid="follow-toggle" /> Follow the feature</label>
        <label class="row" title="What the followed feature looks like: darker or lighter than around it, a colour change (contact), a valley or a ridge">Cost
          <select data-testid="follow-measure" aria-label="What the followed feature looks like">
            ${FOLLOW_MEASURES.map((m) => `<option value="${m}">${MEASURE_LABELS[m]}</option>`).join('')}
            <option value="mix">mix…</option>
          </select></label>
        <label class="row" title="A weighted mix of measures, e.g. darkness:0.7,gradient:0.3">Mix
          <input type="text" data-testid="follow-mix" spellcheck="false" size="18" /></label>
        <label class="row" title="How far on each side of the stroke the feature is looked for, in % of the model diagonal (empty: the default)">Corridor %
          <input type="number" min="0.1" max="25" step="0.1" data-testid="follow-corridor" aria-label="Corridor half-width, % of the model diagonal" />
          <span data-testid="follow-corridor-default"></span></label>
        <p data-testid="follow-status" class="status"></p>
      </fieldset>
      <label class="row" title="What Vectorize does with the paint of the strokes it converts: keep it, hide it, or remove the strokes">Bitmap after
        <select data-testid="bitmap-policy" aria-label="What happens to the paint of vectorized strokes">
          <option value="keep">keep</option>
          <option value="hide">hide</option>
          <option value="remove">remove</option>
        </select>
      </label>
      <div class="actions" data-testid="vectorized-paint">
        <span>Paint of vectorized strokes:</span>
        <button type="button" data-testid="vectorized-show" data-policy="keep" title="Show the paint of every stroke that has a curve">Show</button>
        <button type="button" data-testid="vectorized-hide" data-policy="hide" title="Hide the paint of every stroke that has a curve (kept in the drawing)">Hide</button>
        <button type="button" data-testid="vectorized-remove" data-policy="remove" title="Remove every stroke that has a curve (undoable)">Remove</button>
      </div>
      <label class="row" title="Tapline taps and dragged key points join the key points of other curves nearby (S)">Snap to key points
        <input type="checkbox" data-testid="snap-keys" /></label>
      <div class="actions" data-testid="tapline-controls" hidden>
        <span data-testid="tapline-status"></span>
        <button type="button" data-testid="tapline-finish" title="Finish as an open curve (Enter)">Finish</button>
        <button type="button" data-testid="tapline-close" title="Close the curve (or tap its first point)">Close</button>
        <button type="button" data-testid="tapline-cancel" title="Cancel (Escape)">Cancel</button>
      </div>
      <div class="selection" data-testid="curve-selection" hidden>
        <p data-testid="curve-measure"></p>
        <label class="row" title="The selected curve's colour">Colour <input type="color" data-testid="curve-color" /></label>
        <label class="row" title="The selected curve's line width, screen pixels">Width <input type="range" min="1" max="12" step="0.5" data-testid="curve-width" /><span data-testid="curve-width-label"></span></label>
        <label class="row" title="How the curve runs between its key points: Catmull-Rom spline, Chaikin corner cutting, straight surface lines, or along the visible feature">Smoothing
          <select data-testid="curve-smoothing">
            <option value="catmull-rom">Catmull-Rom</option>
            <option value="chaikin">Chaikin</option>
            <option value="none">none (surface lines)</option>
            <option value="follow">follow the feature</option>
          </select>
        </label>
        <p data-testid="curve-orientation" title="Best-fit plane of the curve's points: dip and dip direction (clockwise from north)"></p>
        <label class="row" title="Join the last key point to the first (an outline; its area is measured)">Closed <input type="checkbox" data-testid="curve-closed" /></label>
        <div class="actions">
          <button type="button" data-testid="delete-key" title="Delete the selected key point (Delete)">Delete point</button>
          <button type="button" data-testid="delete-curve" title="Delete the curve (Delete with no point selected)">Delete curve</button>
        </div>
      </div>
      <p data-testid="group-orientation" hidden></p>
      <label class="row" title="Draw each curve's best-fit plane as a small disc on the model, with a tick down its dip">Orientation discs
        <input type="checkbox" data-testid="orientation-discs" /></label>
      <label class="row" title="Display scale of the model (curves and paint scale with it; the document keeps model units)">Model scale
        <input type="range" min="-1" max="1" step="0.01" data-testid="model-scale" aria-label="Model display scale" />
        <span data-testid="model-scale-label"></span>
      </label>`;
    host.append(el);
    this.element = el;
    this.q = <T extends HTMLElement>(id: string) => el.querySelector(`[data-testid="${id}"]`) as T;
    const q = this.q;
    q('vectorize').addEventListener('click', () => intents.vectorize());
    const policy = q<HTMLSelectElement>('bitmap-policy');
    policy.addEventListener('change', () => intents.setBitmapPolicy(policy.value as BitmapPolicy));
    for (const button of el.querySelectorAll<HTMLButtonElement>('[data-policy]'))
      button.addEventListener('click', () => intents.applyToVectorized(button.dataset.policy as BitmapPolicy));
    q('tapline-finish').addEventListener('click', () => intents.finishDraft(false));
    q('tapline-close').addEventListener('click', () => intents.finishDraft(true));
    q('tapline-cancel').addEventListener('click', () => intents.cancelDraft());
    const color = q<HTMLInputElement>('curve-color');
    color.addEventListener('change', () => intents.setCurveColor(color.value));
    const width = q<HTMLInputElement>('curve-width');
    width.addEventListener('change', () => intents.setCurveWidth(Number(width.value)));
    const smoothing = q<HTMLSelectElement>('curve-smoothing');
    smoothing.addEventListener('change', () => intents.setSmoothing(smoothing.value as CurveSmoothing));
    const closed = q<HTMLInputElement>('curve-closed');
    closed.addEventListener('change', () => intents.setClosed(closed.checked));
    q('delete-key').addEventListener('click', () => intents.deleteKey());
    q('delete-curve').addEventListener('click', () => intents.deleteCurve());
    q<HTMLInputElement>('follow-toggle').addEventListener('change', (e) =>
      intents.setFollow({ enabled: (e.target as HTMLInputElement).checked }),
    );
    const measure = q<HTMLSelectElement>('follow-measure');
    measure.addEventListener('change', () => {
      if (measure.value === 'mix') q<HTMLInputElement>('follow-mix').focus();
      else intents.setFollow({ measure: measure.value as FollowMeasure });
    });
    const mix = q<HTMLInputElement>('follow-mix');
    mix.addEventListener('change', () => intents.setFollow({ mix: mix.value }));
    const corridor = q<HTMLInputElement>('follow-corridor');
    corridor.addEventListener('change', () => {
      // An empty field is the default corridor; what the browser could not read as a number is refused (NaN).
      const empty = corridor.value.trim() === '' && !corridor.validity.badInput;
      intents.setFollow({ corridorPercent: empty ? null : Number(corridor.value || Number.NaN) });
    });
    const discs = q<HTMLInputElement>('orientation-discs');
    discs.addEventListener('change', () => intents.setShowDiscs(discs.checked));
    const snap = q<HTMLInputElement>('snap-keys');
    snap.addEventListener('change', () => intents.setSnapToKeys(snap.checked));
    const scale = q<HTMLInputElement>('model-scale');
    scale.addEventListener('input', () => intents.setModelScale(SCALE_RANGE ** Number(scale.value)));
  }

  render(s: VectorPanelState): void {
    this.state = s;
    const q = this.q;
    const vectorize = q<HTMLButtonElement>('vectorize');
    vectorize.disabled = s.vectorizing || s.vectorizable === 0;
    q('vectorize-status').textContent = s.vectorizing
      ? 'vectorizing…'
      : `${s.vectorizable} stroke${s.vectorizable === 1 ? '' : 's'} to vectorize · ${s.curveCount} curve${s.curveCount === 1 ? '' : 's'}`;
    q<HTMLSelectElement>('bitmap-policy').value = s.bitmapPolicy;
    q('vectorized-paint').hidden = s.vectorizedStrokes === 0;
    q('tapline-controls').hidden = s.draftKeys === 0;
    q('tapline-status').textContent = `Tapline: ${s.draftKeys} point${s.draftKeys === 1 ? '' : 's'}`;
    q<HTMLButtonElement>('tapline-close').disabled = s.draftKeys < 3;
    q<HTMLInputElement>('snap-keys').checked = s.snapToKeys;
    q<HTMLInputElement>('orientation-discs').checked = s.showDiscs;
    const f = s.follow;
    q<HTMLInputElement>('follow-toggle').checked = f.enabled;
    const measure = q<HTMLSelectElement>('follow-measure');
    if (document.activeElement !== measure) measure.value = f.measure;
    const mix = q<HTMLInputElement>('follow-mix');
    if (document.activeElement !== mix) mix.value = f.mix;
    const corridor = q<HTMLInputElement>('follow-corridor');
    if (document.activeElement !== corridor)
      corridor.value = f.corridorPercent === null ? '' : String(f.corridorPercent);
    corridor.placeholder = 'auto';
    q('follow-corridor-default').textContent = f.corridorPercent === null ? `(${f.corridorDefault})` : '';
    q('follow-status').textContent = f.status;
    const group = q('group-orientation');
    group.hidden = s.group === null;
    if (s.group) {
      group.textContent = `${s.group.count} curves selected · ${s.group.orientation}`;
      group.classList.toggle('warning', s.group.orientationUndefined);
    }
    const sel = s.selected;
    q('curve-selection').hidden = sel === null;
    if (sel) {
      const keyText = sel.selectedKey === null ? '' : ` · point ${sel.selectedKey + 1} selected`;
      q('curve-measure').textContent =
        `Length ${sel.length}${sel.area !== null ? ` · area ${sel.area}` : ''} · ${sel.keyCount} key point${sel.keyCount === 1 ? '' : 's'}${keyText}`;
      const color = q<HTMLInputElement>('curve-color');
      if (document.activeElement !== color) color.value = sel.colorHex;
      const width = q<HTMLInputElement>('curve-width');
      if (document.activeElement !== width) width.value = String(sel.width);
      q('curve-width-label').textContent = `${sel.width} px`;
      q<HTMLSelectElement>('curve-smoothing').value = sel.smoothing;
      const orientation = q('curve-orientation');
      orientation.textContent = sel.orientation;
      orientation.classList.toggle('warning', sel.orientationUndefined);
      const closed = q<HTMLInputElement>('curve-closed');
      closed.checked = sel.closed;
      closed.disabled = !sel.closed && sel.keyCount < 3;
      q<HTMLButtonElement>('delete-key').disabled = sel.selectedKey === null || sel.keyCount <= 1;
    }
    const scale = q<HTMLInputElement>('model-scale');
    if (document.activeElement !== scale) scale.value = String(Math.log(s.modelScale) / Math.log(SCALE_RANGE));
    q('model-scale-label').textContent = `${s.modelScale.toFixed(2)}×`;
  }

  get current(): VectorPanelState | null {
    return this.state;
  }
}
