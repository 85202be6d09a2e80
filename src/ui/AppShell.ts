import './app.css';

export type MessageLevel = 'error' | 'warning' | 'info';

/** The drawing menu's commands; each is also the button's test id. */
export const DRAWING_COMMANDS = [
  'save-drawing',
  'export-csv',
  'export-png',
  'export-glb',
  'export-dxf',
  'export-geojson',
  'export-zip',
  'georeference',
  'start-over',
] as const;
export type DrawingCommand = (typeof DRAWING_COMMANDS)[number];

export interface ShellMessage {
  level: MessageLevel;
  text: string;
}

/** How many messages stay on screen; older ones scroll out (the QA handle keeps a longer log). */
const VISIBLE_MESSAGES = 4;

/**
 * The desktop page around the 3D view: toolbar, mode banner, progress bar, messages, status
 * line and drag-and-drop. Plain DOM with stable `data-testid`s; it knows nothing of three.js.
 */
export class AppShell {
  readonly canvas: HTMLCanvasElement;
  readonly librarySelect: HTMLSelectElement;
  readonly fileInput: HTMLInputElement;
  readonly urlInput: HTMLInputElement;
  readonly log: ShellMessage[] = [];
  /** What `isSessionSupported` said (false until checked). */
  xrSupport = { ar: false, vr: false };
  /** Where side panels (drawing tools, layers) mount. */
  readonly panelHost: HTMLElement;

  private readonly root: HTMLElement;
  private readonly progress: HTMLElement;
  private readonly progressBar: HTMLElement;
  private readonly progressLabel: HTMLElement;
  private readonly progressCancel: HTMLButtonElement;
  /** What the progress bar's Cancel runs, while the work shown can be cancelled. */
  private cancelProgress: (() => void) | null = null;
  private readonly messages: HTMLElement;
  private readonly status: HTMLElement;
  private readonly banner: HTMLElement;
  private readonly dropOverlay: HTMLElement;

  onOpenFiles: (files: File[]) => void = () => {};
  onOpenUrl: (url: string) => void = () => {};
  onPickLibrary: (id: string) => void = () => {};
  onFrameModel: () => void = () => {};
  /** The toolbar's Analysis button. */
  onToggleAnalysis: () => void = () => {};
  /** The toolbar's ? button. */
  onHelp: () => void = () => {};
  /** A menu command of the drawing (save, open, export, start over). */
  onDrawingCommand: (command: DrawingCommand) => void = () => {};
  /** Files chosen with Open drawing…. */
  onOpenDrawing: (files: File[]) => void = () => {};
  /** Drawing ▸ Share live… (live collaboration). */
  onShare: () => void = () => {};
  readonly includeHidden: HTMLInputElement;
  readonly dxfFreehand: HTMLInputElement;
  private readonly autosaveStatus: HTMLElement;
  onEnterXr: (mode: 'immersive-ar' | 'immersive-vr') => void = () => {};
  onExitXr: () => void = () => {};
  /** The XR rendering settings changed (framebuffer scale, foveation); applied at the next session. */
  onXrSettings: (settings: { framebufferScaleFactor: number; foveation: number }) => void = () => {};

  constructor(host: HTMLElement) {
    host.innerHTML = `
      <header class="toolbar">
        <span class="brand">Draw2Vector</span>
        <label class="field">Model
          <select data-testid="library-select" aria-label="Model library"></select>
        </label>
        <button type="button" data-testid="open-file" title="Open a model from disk: glTF/GLB (with Draco), OBJ (with MTL and textures), PLY; or drop the files on the view">Open file…</button>
        <input type="file" data-testid="file-input" multiple hidden
          accept=".glb,.gltf,.obj,.ply,.mtl,.bin,.png,.jpg,.jpeg,.webp,.ktx2" />
        <form class="url-form" data-testid="url-form">
          <input type="text" inputmode="url" spellcheck="false" data-testid="url-input" title="The address of a model file (.glb .gltf .obj .ply) to load" placeholder="Model URL" aria-label="Model URL" />
          <button type="submit" data-testid="url-load" title="Load the model at this address">Load</button>
        </form>
        <button type="button" data-testid="frame-model" title="Frame the whole model (F)">Frame model</button>
        <button type="button" data-testid="analysis-toggle" aria-pressed="false" title="The paper's metrics of every vectorized stroke, with charts (A)">Analysis</button>
        <button type="button" data-testid="help-toggle" class="help-toggle" title="Keyboard shortcuts and gestures (?)" aria-label="Help: keyboard shortcuts">?</button>
        <details class="file-menu" data-testid="file-menu">
          <summary title="Save, open and export the drawing">Drawing</summary>
          <div class="file-menu-body">
            <button type="button" data-testid="share-open" title="Draw on this model with others, live: a room with links, a QR code and a short code">Share live…</button>
            <button type="button" data-testid="save-drawing" title="Download the whole drawing as a session file (.d2v.json)">Save drawing</button>
            <button type="button" data-testid="open-drawing" title="Open a session file, a bundle (.zip) or a strokes CSV">Open drawing…</button>
            <input type="file" data-testid="drawing-input" hidden accept=".json,.zip,.csv,application/json,application/zip,text/csv" />
            <span class="file-menu-label">Export</span>
            <span class="export-buttons">
              <button type="button" data-testid="export-csv" title="Every point of every stroke and curve (strokes CSV) and one row per curve (curves CSV)">CSV</button>
              <button type="button" data-testid="export-png" title="Each paint layer as a texture map in the model's UV layout">PNG</button>
              <button type="button" data-testid="export-glb" title="The model with the paint baked in and the curves as lines">GLB</button>
              <button type="button" data-testid="export-dxf" title="Curves as 3D polylines for CAD">DXF</button>
              <button type="button" data-testid="export-geojson" title="Curves in WGS84 for GIS (georeferenced models)">GeoJSON</button>
              <button type="button" data-testid="export-zip" title="Everything in one ZIP: CSVs, PNGs, GLB, DXF, GeoJSON, metrics and the session file">ZIP</button>
            </span>
            <label class="check" title="Exports also include hidden layers, strokes and curves"><input type="checkbox" data-testid="include-hidden" /> Include hidden</label>
            <label class="check" title="Also write the freehand strokes to the DXF, on &lt;layer&gt;_freehand layers"><input type="checkbox" data-testid="dxf-freehand" /> Freehand strokes in DXF</label>
            <button type="button" data-testid="georeference" title="Set or check the model's georeference (origin and EPSG code)">Georeference…</button>
            <button type="button" data-testid="start-over" class="danger" title="Clear this model's drawing and its autosaved copy">Start over</button>
          </div>
        </details>
        <span class="autosave-status" data-testid="autosave-status" aria-live="polite"></span>
        <span class="xr-controls">
          <button type="button" data-testid="xr-enter-ar" hidden title="Draw on the model in augmented reality (HoloLens 2, Quest)">Enter AR</button>
          <button type="button" data-testid="xr-enter-vr" hidden title="Draw on the model in virtual reality">Enter VR</button>
          <button type="button" data-testid="xr-exit" hidden title="End the immersive session (the drawing is saved)">Exit XR</button>
          <details class="xr-settings" data-testid="xr-settings" hidden>
            <summary title="Rendering settings of immersive sessions">XR settings</summary>
            <label class="field" title="Render resolution of the headset, as a fraction of its native one (lower is faster)">Resolution
              <select data-testid="xr-framebuffer-scale" aria-label="XR framebuffer scale">
                <option value="1">100%</option><option value="0.9">90%</option><option value="0.8">80%</option>
                <option value="0.7">70%</option><option value="0.5">50%</option>
              </select>
            </label>
            <label class="field" title="Fixed foveated rendering: less detail at the edges of the view, for speed">Foveation
              <select data-testid="xr-foveation" aria-label="XR fixed foveation">
                <option value="0">off</option><option value="0.5">medium</option><option value="1">high</option>
              </select>
            </label>
          </details>
        </span>
      </header>
      <div class="workspace">
      <main class="viewport">
        <canvas data-testid="viewport" tabindex="0" aria-label="3D view of the model"></canvas>
        <div class="mode-banner" data-testid="mode-banner" aria-live="polite"></div>
        <span class="collab-status" data-testid="collab-status" aria-live="polite" hidden></span>
        <div class="drop-overlay" data-testid="drop-overlay" hidden>Drop a model file (with its MTL, textures or .bin) to open it, or a drawing (.d2v.json, .zip, strokes .csv)</div>
        <div class="progress" data-testid="progress" hidden role="progressbar" aria-valuemin="0" aria-valuemax="100">
          <div class="progress-bar"></div><span class="progress-label"></span>
          <button type="button" class="progress-cancel" data-testid="progress-cancel" hidden title="Stop this work; nothing drawn is lost">Cancel</button>
        </div>
        <ul class="messages" data-testid="messages" aria-live="assertive"></ul>
      </main>
      <div class="panel-host"></div>
      </div>
      <footer class="status" data-testid="status-line"></footer>`;
    this.root = host;
    const q = <T extends HTMLElement>(id: string) => host.querySelector(`[data-testid="${id}"]`) as T;
    this.canvas = q('viewport');
    this.librarySelect = q('library-select');
    this.fileInput = q('file-input');
    this.urlInput = q('url-input');
    this.progress = q('progress');
    this.progressBar = this.progress.querySelector('.progress-bar') as HTMLElement;
    this.progressLabel = this.progress.querySelector('.progress-label') as HTMLElement;
    this.progressCancel = q('progress-cancel');
    this.progressCancel.addEventListener('click', () => {
      const cancel = this.cancelProgress;
      this.setProgress(null);
      cancel?.();
    });
    this.messages = q('messages');
    this.status = q('status-line');
    this.banner = q('mode-banner');
    this.dropOverlay = q('drop-overlay');
    this.panelHost = host.querySelector('.panel-host') as HTMLElement;

    q<HTMLButtonElement>('open-file').addEventListener('click', () => this.fileInput.click());
    this.fileInput.addEventListener('change', () => {
      const files = [...(this.fileInput.files ?? [])];
      this.fileInput.value = '';
      if (files.length) this.onOpenFiles(files);
    });
    q<HTMLFormElement>('url-form').addEventListener('submit', (e) => {
      e.preventDefault();
      const url = this.urlInput.value.trim();
      if (url) this.onOpenUrl(url);
    });
    this.librarySelect.addEventListener('change', () => this.onPickLibrary(this.librarySelect.value));
    q<HTMLButtonElement>('frame-model').addEventListener('click', () => this.onFrameModel());
    q<HTMLButtonElement>('analysis-toggle').addEventListener('click', () => this.onToggleAnalysis());
    q<HTMLButtonElement>('help-toggle').addEventListener('click', () => this.onHelp());
    q<HTMLButtonElement>('share-open').addEventListener('click', () => {
      // The dialog opens where the menu was.
      q<HTMLDetailsElement>('file-menu').open = false;
      this.onShare();
    });
    this.includeHidden = q('include-hidden');
    this.dxfFreehand = q('dxf-freehand');
    this.autosaveStatus = q('autosave-status');
    for (const command of DRAWING_COMMANDS)
      q<HTMLButtonElement>(command).addEventListener('click', () => this.onDrawingCommand(command));
    const drawingInput = q<HTMLInputElement>('drawing-input');
    q<HTMLButtonElement>('open-drawing').addEventListener('click', () => drawingInput.click());
    drawingInput.addEventListener('change', () => {
      const files = [...(drawingInput.files ?? [])];
      drawingInput.value = '';
      if (files.length) this.onOpenDrawing(files);
    });
    q<HTMLButtonElement>('xr-enter-ar').addEventListener('click', () => this.onEnterXr('immersive-ar'));
    q<HTMLButtonElement>('xr-enter-vr').addEventListener('click', () => this.onEnterXr('immersive-vr'));
    q<HTMLButtonElement>('xr-exit').addEventListener('click', () => this.onExitXr());
    const scaleSelect = q<HTMLSelectElement>('xr-framebuffer-scale');
    const foveationSelect = q<HTMLSelectElement>('xr-foveation');
    const emitXrSettings = () =>
      this.onXrSettings({
        framebufferScaleFactor: Number(scaleSelect.value),
        foveation: Number(foveationSelect.value),
      });
    scaleSelect.addEventListener('change', emitXrSettings);
    foveationSelect.addEventListener('change', emitXrSettings);
    this.installDragAndDrop();
  }

  setLibrary(entries: { id: string; name: string }[], selectedId: string | null): void {
    this.librarySelect.innerHTML = '';
    for (const e of entries) this.librarySelect.add(new Option(e.name, e.id, false, e.id === selectedId));
    this.librarySelect.add(new Option('(opened file or URL)', '', false, selectedId === null));
    this.librarySelect.lastElementChild!.setAttribute('disabled', '');
    this.selectLibrary(selectedId);
  }

  selectLibrary(id: string | null): void {
    this.librarySelect.value = id ?? '';
    // The select is narrower than the longest names: its tooltip has the whole one.
    this.librarySelect.title = this.librarySelect.selectedOptions[0]?.text ?? '';
  }

  /** The mode banner (the paper's always-visible mode and brush line); `mode` picks its colours. */
  setBanner(text: string, mode = 'freehand'): void {
    this.banner.textContent = text;
    this.banner.title = text;
    this.banner.dataset.mode = mode;
  }

  /** Shows the Enter AR / Enter VR buttons the browser supports (`isSessionSupported`), and the XR settings. */
  setXrSupport(ar: boolean, vr: boolean): void {
    this.xrSupport = { ar, vr };
    const q = (id: string) => this.root.querySelector(`[data-testid="${id}"]`) as HTMLElement;
    q('xr-enter-ar').hidden = !ar;
    q('xr-enter-vr').hidden = !vr;
    q('xr-settings').hidden = !(ar || vr);
  }

  /** While a session presents, the enter buttons give way to Exit XR. */
  setXrPresenting(presenting: boolean): void {
    const q = (id: string) => this.root.querySelector(`[data-testid="${id}"]`) as HTMLButtonElement;
    q('xr-exit').hidden = !presenting;
    q('xr-enter-ar').disabled = presenting;
    q('xr-enter-vr').disabled = presenting;
  }

  /** Shows stored XR settings in the selects. */
  showXrSettings(settings: { framebufferScaleFactor: number; foveation: number }): void {
    const q = (id: string) => this.root.querySelector(`[data-testid="${id}"]`) as HTMLSelectElement;
    q('xr-framebuffer-scale').value = String(settings.framebufferScaleFactor);
    q('xr-foveation').value = String(settings.foveation);
  }

  setStatus(text: string): void {
    this.status.textContent = text;
  }

  /**
   * Shows the progress bar at `fraction` (0..1) with a label, or hides it with null. With `cancel`, the bar
   * carries a Cancel button that hides it and runs `cancel` (work that can stop without losing anything).
   */
  /** Whether the bar shows work that can be cancelled (a load, an export): background work leaves it alone. */
  get progressCancellable(): boolean {
    return this.cancelProgress !== null && !this.progress.hidden;
  }

  setProgress(fraction: number | null, label = '', cancel?: () => void): void {
    this.cancelProgress = fraction === null ? null : (cancel ?? null);
    this.progressCancel.hidden = this.cancelProgress === null;
    if (fraction === null) {
      this.progress.hidden = true;
      return;
    }
    const percent = Math.round(Math.min(1, Math.max(0, fraction)) * 100);
    this.progress.hidden = false;
    this.progress.setAttribute('aria-valuenow', String(percent));
    this.progressBar.style.width = `${percent}%`;
    this.progressLabel.textContent = `${label} ${percent}%`;
  }

  /** The autosave indicator beside the menu ("Saved", "Saving…", "Not saved: storage full"). */
  setAutosaveStatus(text: string, problem: boolean, detail = text): void {
    this.autosaveStatus.textContent = text;
    this.autosaveStatus.title = detail;
    this.autosaveStatus.dataset.problem = String(problem);
  }

  /** The room chip (live collaboration): its text, its state for styling, the whole story as tooltip; null hides it. */
  setCollabStatus(text: string | null, state = '', detail = text ?? ''): void {
    const chip = this.root.querySelector('[data-testid="collab-status"]') as HTMLElement;
    chip.hidden = text === null;
    chip.textContent = text ?? '';
    chip.title = detail;
    chip.dataset.state = state;
  }

  /**
   * Shows a message; with `action`, it carries a button (e.g. "Reopen outcrop.glb") that runs the action and
   * dismisses the message. Messages with an action stay until used or dismissed.
   */
  showMessage(level: MessageLevel, text: string, action?: { label: string; testId: string; run: () => void }): void {
    this.log.push({ level, text });
    const item = document.createElement('li');
    item.className = `message ${level}`;
    item.dataset.testid = `message-${level}`;
    item.setAttribute('role', level === 'error' ? 'alert' : 'status');
    const body = document.createElement('span');
    body.textContent = text;
    const close = document.createElement('button');
    close.type = 'button';
    close.textContent = '×';
    close.title = 'Dismiss';
    close.setAttribute('aria-label', 'Dismiss message');
    close.addEventListener('click', () => item.remove());
    item.append(body);
    if (action) {
      const button = document.createElement('button');
      button.type = 'button';
      button.className = 'message-action';
      button.textContent = action.label;
      button.title = action.label;
      button.dataset.testid = action.testId;
      button.addEventListener('click', () => {
        item.remove();
        action.run();
      });
      item.append(button);
    }
    item.append(close);
    this.messages.append(item);
    while (this.messages.children.length > VISIBLE_MESSAGES) this.messages.firstElementChild!.remove();
    // Information fades; errors, warnings and offers stay until dismissed.
    if (level === 'info' && !action) setTimeout(() => item.remove(), 6000);
  }

  clearMessages(): void {
    this.messages.innerHTML = '';
  }

  private installDragAndDrop(): void {
    let depth = 0;
    const hasFiles = (e: DragEvent) => Boolean(e.dataTransfer?.types.includes('Files'));
    this.root.addEventListener('dragenter', (e) => {
      if (!hasFiles(e)) return;
      e.preventDefault();
      depth++;
      this.dropOverlay.hidden = false;
    });
    this.root.addEventListener('dragover', (e) => {
      if (!hasFiles(e)) return;
      e.preventDefault();
      e.dataTransfer!.dropEffect = 'copy';
    });
    this.root.addEventListener('dragleave', () => {
      depth = Math.max(0, depth - 1);
      if (depth === 0) this.dropOverlay.hidden = true;
    });
    this.root.addEventListener('drop', (e) => {
      e.preventDefault();
      depth = 0;
      this.dropOverlay.hidden = true;
      const files = [...(e.dataTransfer?.files ?? [])];
      if (files.length) this.onOpenFiles(files);
    });
  }
}
