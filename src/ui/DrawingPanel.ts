/**
 * The drawing side panel: tool palette, brush colour and size, projection method, clear, and
 * the layers list. Plain DOM with stable `data-testid`s; it reports intents through callbacks
 * and is redrawn from state by {@link DrawingPanel.render}, never holding state of its own.
 */
export interface PanelLayer {
  id: string;
  name: string;
  visible: boolean;
  strokeCount: number;
}

export interface PanelState {
  tool: 'freehand' | 'vector' | 'eraser';
  colorHex: string;
  /** Brush radius in model units, and the slider's range. */
  radius: number;
  radiusMin: number;
  radiusMax: number;
  units: 'm' | null;
  projection: 'spraycan' | 'mimicry';
  layers: PanelLayer[];
  activeLayerId: string;
  paintable: boolean;
  canUndo: boolean;
  canRedo: boolean;
}

export interface PanelIntents {
  setTool(mode: 'freehand' | 'vector' | 'eraser'): void;
  setColor(hex: string): void;
  setRadius(radius: number): void;
  setProjection(p: 'spraycan' | 'mimicry'): void;
  clearLayer(): void;
  undo(): void;
  redo(): void;
  addLayer(): void;
  selectLayer(id: string): void;
  setLayerVisible(id: string, visible: boolean): void;
  renameLayer(id: string, name: string): void;
  deleteLayer(id: string): void;
}

/** "12 mm", "3.4 cm", "1.20 m" for metres; plain numbers with "units" otherwise. */
export function formatBrush(length: number, units: 'm' | null): string {
  if (units !== 'm') return `${length.toPrecision(3)} units`;
  if (length < 0.01) return `${(length * 1000).toFixed(1)} mm`;
  if (length < 0.1) return `${(length * 1000).toFixed(0)} mm`;
  if (length < 1) return `${(length * 100).toFixed(1)} cm`;
  return `${length.toFixed(2)} m`;
}

const SLIDER_STEPS = 1000;

export class DrawingPanel {
  readonly element: HTMLElement;
  private readonly color: HTMLInputElement;
  private readonly size: HTMLInputElement;
  private readonly sizeLabel: HTMLElement;
  private readonly projection: HTMLSelectElement;
  private readonly layers: HTMLElement;
  private readonly notice: HTMLElement;
  private readonly undoButton: HTMLButtonElement;
  private readonly redoButton: HTMLButtonElement;
  private state: PanelState | null = null;

  constructor(host: HTMLElement, intents: PanelIntents) {
    const el = document.createElement('aside');
    el.className = 'drawing-panel';
    el.dataset.testid = 'drawing-panel';
    el.innerHTML = `
      <section class="tools" aria-label="Tools">
        <button type="button" class="tool" data-tool="freehand" data-testid="tool-freehand" title="Freehand brush (B)">Freehand</button>
        <button type="button" class="tool" data-tool="vector" data-testid="tool-vector" title="Vector mode: Tapline and curve editing (V)">Vector</button>
        <button type="button" class="tool" data-tool="eraser" data-testid="tool-eraser" title="Eraser: paint and curves (E)">Eraser</button>
      </section>
      <section class="history" aria-label="History">
        <button type="button" data-testid="undo" title="Undo (Ctrl+Z)" disabled>Undo</button>
        <button type="button" data-testid="redo" title="Redo (Ctrl+Shift+Z, Ctrl+Y)" disabled>Redo</button>
      </section>
      <p class="notice" data-testid="paint-notice" hidden></p>
      <label class="row" title="The colour new strokes are painted in">Colour <input type="color" data-testid="brush-color" /></label>
      <label class="row" title="Brush (or eraser) diameter on the surface, in model units">Brush
        <input type="range" min="0" max="${SLIDER_STEPS}" data-testid="brush-size" aria-label="Brush size" />
        <span data-testid="brush-size-label"></span>
      </label>
      <label class="row" title="Spraycan: paint where the pointer ray meets the surface. Mimicry: the stroke follows the surface under the hand (the XR default)">Projection
        <select data-testid="projection" aria-label="Projection method">
          <option value="spraycan">Spraycan (ray)</option>
          <option value="mimicry">Mimicry (follows the surface)</option>
        </select>
      </label>
      <button type="button" data-testid="clear-layer" title="Remove every stroke of the active layer (undoable)">Clear layer</button>
      <section class="layers" aria-label="Layers">
        <header>Layers <button type="button" data-testid="layer-add" title="Add a layer">+ Layer</button></header>
        <ul data-testid="layer-list"></ul>
      </section>`;
    host.append(el);
    this.element = el;
    const q = <T extends HTMLElement>(id: string) => el.querySelector(`[data-testid="${id}"]`) as T;
    this.color = q('brush-color');
    this.size = q('brush-size');
    this.sizeLabel = q('brush-size-label');
    this.projection = q('projection');
    this.layers = q('layer-list');
    this.notice = q('paint-notice');
    for (const button of el.querySelectorAll<HTMLButtonElement>('[data-tool]'))
      button.addEventListener('click', () => intents.setTool(button.dataset.tool as PanelState['tool']));
    this.color.addEventListener('input', () => intents.setColor(this.color.value));
    this.size.addEventListener('input', () => {
      const s = this.state;
      if (!s) return;
      // Logarithmic: brushes from fine lines to broad fills on one slider.
      const t = Number(this.size.value) / SLIDER_STEPS;
      intents.setRadius(s.radiusMin * (s.radiusMax / s.radiusMin) ** t);
    });
    this.projection.addEventListener('change', () =>
      intents.setProjection(this.projection.value as 'spraycan' | 'mimicry'),
    );
    q('clear-layer').addEventListener('click', () => intents.clearLayer());
    this.undoButton = q('undo');
    this.redoButton = q('redo');
    this.undoButton.addEventListener('click', () => intents.undo());
    this.redoButton.addEventListener('click', () => intents.redo());
    q('layer-add').addEventListener('click', () => intents.addLayer());
    this.layers.addEventListener('click', (e) => {
      const target = e.target as HTMLElement;
      const item = target.closest('li') as HTMLElement | null;
      if (!item) return;
      const id = item.dataset.layerId!;
      const action = target.dataset.action;
      if (action === 'delete') intents.deleteLayer(id);
      else if (action === 'rename') {
        const name = prompt('Layer name', item.dataset.layerName ?? '');
        if (name?.trim()) intents.renameLayer(id, name.trim());
      } else if (action !== 'visible') intents.selectLayer(id);
    });
    this.layers.addEventListener('change', (e) => {
      const input = e.target as HTMLInputElement;
      const id = (input.closest('li') as HTMLElement).dataset.layerId!;
      if (input.dataset.action === 'visible') intents.setLayerVisible(id, input.checked);
    });
  }

  render(s: PanelState): void {
    this.state = s;
    for (const button of this.element.querySelectorAll<HTMLButtonElement>('[data-tool]')) {
      const active = button.dataset.tool === s.tool;
      button.classList.toggle('active', active);
      button.setAttribute('aria-pressed', String(active));
    }
    if (document.activeElement !== this.color) this.color.value = s.colorHex;
    const t = Math.log(s.radius / s.radiusMin) / Math.log(s.radiusMax / s.radiusMin);
    if (document.activeElement !== this.size) this.size.value = String(Math.round(t * SLIDER_STEPS));
    this.sizeLabel.textContent = `Ø ${formatBrush(2 * s.radius, s.units)}`;
    this.projection.value = s.projection;
    this.undoButton.disabled = !s.canUndo;
    this.redoButton.disabled = !s.canRedo;
    this.notice.hidden = s.paintable;
    this.notice.textContent = s.paintable
      ? ''
      : 'This model has no texture coordinates, so it cannot be painted yet (UV atlas generation is on its way). Strokes are still recorded.';
    this.layers.innerHTML = '';
    for (const l of s.layers) {
      const li = document.createElement('li');
      li.dataset.testid = 'layer-item';
      li.dataset.layerId = l.id;
      li.dataset.layerName = l.name;
      li.className = l.id === s.activeLayerId ? 'active' : '';
      li.setAttribute('aria-selected', String(l.id === s.activeLayerId));
      const visible = document.createElement('input');
      visible.type = 'checkbox';
      visible.checked = l.visible;
      visible.dataset.action = 'visible';
      visible.dataset.testid = 'layer-visible';
      visible.title = 'Show or hide this layer';
      const name = document.createElement('span');
      name.className = 'name';
      name.dataset.testid = 'layer-name';
      name.textContent = `${l.name} (${l.strokeCount})`;
      const rename = document.createElement('button');
      rename.type = 'button';
      rename.textContent = '✎';
      rename.title = 'Rename';
      rename.dataset.action = 'rename';
      rename.dataset.testid = 'layer-rename';
      const del = document.createElement('button');
      del.type = 'button';
      del.textContent = '✕';
      del.title = 'Delete layer';
      del.dataset.action = 'delete';
      del.dataset.testid = 'layer-delete';
      del.disabled = s.layers.length === 1;
      li.append(visible, name, rename, del);
      this.layers.append(li);
    }
  }
}
