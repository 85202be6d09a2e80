/**
 * Composition root: the only module that wires everything together. Order matters only where
 * noted; everything else is plain construction.
 */
import { Ray } from 'three';
import { PresenceController } from './collab/presence/PresenceController';
import type { ParticipantRow } from './core/collab/presence';
import { boundsCenter, boundsDiagonal } from './core/model/inspectMesh';
import { attachMouseAdapter } from './input/mouseAdapter';
import { installQAHandle } from './qa/qaHandle';
import { CursorView } from './scene/CursorView';
import { createBrowserServices } from './scene/loading/browserServices';
import { SurfaceHit } from './scene/picking/SurfacePicker';
import { chooseAntialias } from './scene/softwareRenderer';
import { modelImages } from './scene/surface/meshLooks';
import { Viewer } from './scene/Viewer';
import { Autosave, type AutosaveState } from './storage/Autosave';
import { AutosaveStore } from './storage/AutosaveStore';
import { openStudyStorage } from './storage/StudyStore';
import type { AnalysisPanel } from './ui/AnalysisPanel';
import { AppShell } from './ui/AppShell';
import { CollabController } from './ui/CollabController';
import { DrawingController } from './ui/DrawingController';
import type { ExportController } from './ui/ExportController';
import { routeFiles } from './ui/fileRouting';
import { GeoreferenceDialog } from './ui/GeoreferenceDialog';
import { HelpOverlay } from './ui/HelpOverlay';
import { BUILT_IN_ENTRY, DEFAULT_MODEL_ID, type LibraryEntry, loadLibrary } from './ui/library';
import { ModelController } from './ui/ModelController';
import { ParticipantsPanel } from './ui/ParticipantsPanel';
import { PersistenceController } from './ui/PersistenceController';
import { StudyController } from './ui/StudyController';
import { TuningController } from './ui/TuningController';
import { VectorizeController } from './ui/VectorizeController';
import { detectXrSupport, loadXrSettings, saveXrSettings } from './ui/xrSupport';
import type { XrSessionController } from './xr/XrSessionController';

const VERSION = '0.1.0';

async function start(): Promise<void> {
  // ?xr=emulate[&device=hololens2|quest3|visionpro] installs the emulated XR runtime (a lazy chunk, also in
  // production builds so QA can test a deployed URL); ?xr=diag reports what a real headset offers. Both may be
  // combined (?xr=emulate,diag). The emulator must be in place before the renderer or navigator.xr is touched.
  const params = new URLSearchParams(location.search);
  const xrParam = params.get('xr')?.split(',') ?? [];
  if (xrParam.includes('emulate'))
    await (await import('./xr/emulation')).installEmulator(params.get('device') ?? 'hololens2');
  if (xrParam.includes('diag')) (await import('./xr/diag')).showDiagnostics(document.body);
  const shell = new AppShell(document.getElementById('app')!);
  const viewer = new Viewer(shell.canvas, chooseAntialias(location.search));
  const services = createBrowserServices(viewer.renderer);
  const models = new ModelController(viewer, shell, services);
  const cursor = new CursorView();
  viewer.scene.add(cursor.object);

  // Cursor: the latest pointer position is picked once per rendered frame, not per DOM event.
  const pointer = { x: 0, y: 0, inside: false };
  const ray = new Ray();
  const hit = new SurfaceHit();
  shell.canvas.addEventListener('pointermove', (e) => {
    pointer.x = e.clientX;
    pointer.y = e.clientY;
    pointer.inside = true;
    viewer.requestRender();
  });
  shell.canvas.addEventListener('pointerleave', () => {
    pointer.inside = false;
    viewer.requestRender();
  });
  const drawing = new DrawingController(viewer, shell);
  attachMouseAdapter(
    viewer,
    // In XR the headset's sources draw; a click on the page (the emulator's, a desktop beside) starts nothing.
    (sample) => !viewer.inXr && drawing.claim(sample),
    (sample) => drawing.handlePointer(sample),
  );
  // The XR controller, once its chunk has loaded (declared here: presence reads its pointer from the first frame on).
  let xr: XrSessionController | null = null;
  // Presence in a room (issue 16): the others' cursors, heads, rays and live strokes; this participant's, published.
  let presenceCursor: SurfaceHit | null = null;
  const presence = new PresenceController({
    scene: viewer.scene,
    camera: viewer.camera,
    controls: viewer.controls,
    requestRender: () => viewer.requestRender(),
    modelRoot: () => models.model?.root ?? null,
    cursor: () => (viewer.inXr ? (xr?.presencePointer()?.hit ?? null) : presenceCursor),
    xrPointer: () => (viewer.inXr ? (xr?.presencePointer() ?? null) : null),
    liveStroke: () => drawing.session?.tool.liveSamples ?? null,
    brush: () => drawing.brush,
    inXr: () => viewer.inXr,
  });
  viewer.beforeRender = () => {
    // In XR the session controller runs the frame's drawing work itself (viewer.xrFrame), with its own cursors;
    // presence runs in every frame, after the XR work (the pointers are this frame's).
    if (!viewer.inXr) desktopFrame();
    presence.frame(performance.now());
  };
  const desktopFrame = () => {
    drawing.frame();
    const head = drawing.strokeHead;
    // While a stroke is drawn the cursor sits on its head: no pick needed, except for vector mode's hover.
    const needsPick = !head || drawing.toolMode === 'vector';
    // One main-thread picker serves the cursor and the drawing tools: the projector's.
    const picker = drawing.session?.projector.picker;
    const isOnSurface =
      needsPick && pointer.inside && !!picker?.pick(viewer.rayFromClient(pointer.x, pointer.y, ray), hit);
    if (head) cursor.showAt(head);
    else if (isOnSurface) cursor.showAt(hit);
    else cursor.hide();
    presenceCursor = head ?? (isOnSurface ? hit : null);
    // The Tapline's rubber band follows the cursor.
    if (drawing.toolMode === 'vector') drawing.vectorTool?.hover(isOnSurface ? hit : null);
  };

  // Brush sizes are in model units; the cursor lives in world space, scaled with the model.
  drawing.onBrushRadius = (radius) => {
    cursor.setRadius(radius * viewer.modelScale);
    viewer.requestRender();
  };
  drawing.onToolMode = (mode) => cursor.setMode(mode);
  // Vectorization runs in a worker holding a copy of the model's surface, sent once per load.
  const vectorizer = new VectorizeController(drawing, shell);
  // Study mode (the paper's user study): its own panel section, toolbar button and autosave.
  const study = new StudyController(
    viewer,
    drawing,
    models,
    shell,
    document.querySelector('.toolbar'),
    openStudyStorage(),
  );
  // Live tuning of the selected curves, under the Vectors panel: previews re-vectorized in the worker.
  const tuning = new TuningController(drawing, vectorizer, shell, drawing.vectorPanel.element);

  // Autosave: IndexedDB when the browser offers it; without it the drawing lives in memory and the UI says so.
  const store = await AutosaveStore.open().catch((error: unknown) => {
    console.warn('Autosave unavailable', error);
    shell.showMessage(
      'warning',
      `Autosave is unavailable in this browser (${(error as Error)?.message ?? error}): save or export the drawing to keep it.`,
    );
    return null;
  });
  const autosave = new Autosave(store, {
    onFailure: (message) =>
      shell.showMessage(
        'warning',
        `Autosave failed (${message}): the drawing is kept in memory only. Free some browser storage, or export it (Drawing ▸ ZIP) to keep it.`,
      ),
    onRecovered: () => shell.showMessage('info', 'Autosave works again: the whole drawing is saved.'),
    onState: (state) => shell.setAutosaveStatus(...autosaveStatus(state)),
  });
  drawing.curveActions.vectorizeStroke = (id, follow) => vectorizer.vectorizeStrokeTimed(id, {}, follow);
  // Follow reads a file's textures back on the GPU, once per model, when first used.
  drawing.follow.readImages = (model) => modelImages(model, viewer.renderer);
  drawing.curveActions.measureArea = (id, points) => vectorizer.measureArea(id, points);
  // XR: the buttons show where the browser offers a mode; the XR chunk loads as soon as one is offered, so that
  // Enter AR/VR requests the session within the click's user activation.
  const xrSettings = loadXrSettings();
  shell.showXrSettings(xrSettings);
  shell.onXrSettings = (settings) => {
    Object.assign(xrSettings, settings);
    saveXrSettings(xrSettings);
  };
  let xrLoading: Promise<XrSessionController> | null = null;
  const loadXr = () => {
    xrLoading ??= import('./xr/XrSessionController').then(({ XrSessionController }) => {
      xr = new XrSessionController(viewer, drawing, models, xrSettings);
      xr.study = study;
      // The panel's Room row: Share, Follow (the model placed to be seen from there), Join by code on the page.
      xr.onShare = () => collab.shareFromXr();
      xr.onRoomFollow = (clientId) => presence.seeFromPlacement(clientId, viewer.placement);
      xr.onJoinByCode = () => void xr?.exit().then(() => collab.openJoinByCode());
      xr.setRoomRows(participantRows, collab.roomNote);
      // The panel's "Next model": the library in order (a headset has no file picker in the scene).
      xr.onNextModel = () => {
        const i = library.findIndex((e) => e.id === models.currentLibraryId);
        openEntry(library[(i + 1) % library.length].id);
      };
      xr.onDrawingCommand = (command) => {
        if (command === 'save') void persistence.saveDrawing(false);
        else if (command === 'export-all') shell.onDrawingCommand('export-zip');
        else persistence.startOver(true);
      };
      xr.onExit = () => {
        shell.setXrPresenting(false);
        cursor.hide();
        // Ending a session saves the drawing and offers the export (a headset user takes the files at the desk).
        void persistence.saveDrawing(false).then((saved) => {
          if (saved)
            shell.showMessage('info', 'The drawing made in XR is saved.', {
              label: 'Export all (ZIP)',
              testId: 'offer-export-all',
              run: () => shell.onDrawingCommand('export-zip'),
            });
        });
      };
      return xr;
    });
    return xrLoading;
  };
  shell.onEnterXr = (mode) => {
    void loadXr()
      .then(async (controller) => {
        cursor.hide();
        await controller.enter(mode);
        shell.setXrPresenting(true);
      })
      .catch((error) => shell.showMessage('error', `Could not enter ${mode}: ${(error as Error)?.message ?? error}`));
  };
  shell.onExitXr = () => void xr?.exit();
  void detectXrSupport().then(({ ar, vr }) => {
    shell.setXrSupport(ar, vr);
    if (ar || vr) void loadXr();
  });

  models.onModelChanged = (model) => {
    // First: gestures under way in XR end on the old model (drags end, a stroke is cancelled with its session).
    xr?.onModelChanged();
    drawing.setModel(model);
    // After the drawing: the vectorizer reads strokes from the new model's document.
    vectorizer.setModel(model);
    study.setModel(model);
    presence.setModel(model.root, boundsCenter(model.bounds), boundsDiagonal(model.bounds));
    cursor.hide();
    void persistence.modelOpened(model);
    // Last: a room on another model ends here (its own model loads, and a room's awaited file, go on joining).
    collab.modelChanged(model);
  };

  let library: LibraryEntry[] = [BUILT_IN_ENTRY];
  const openEntry = (id: string) => {
    const entry = library.find((e) => e.id === id);
    if (entry) void models.load(entry.source, entry.id);
  };
  // The exporters (GLTFExporter, PNG, ZIP, CSV import) are a chunk of their own, loaded on first use.
  let exporterLoading: Promise<ExportController> | null = null;
  const exporter = () =>
    (exporterLoading ??= import('./ui/ExportController').then(
      ({ ExportController }) => new ExportController(drawing, shell, () => persistence),
    ));
  const persistence = new PersistenceController({
    store,
    autosave,
    drawing,
    models,
    shell,
    library: () => library,
    appVersion: VERSION,
    openModel: (source, libraryId) => models.load(source, libraryId),
    importCsv: async (file) => (await exporter()).importCsv(file),
    sessionFromBundle: async (file) => (await exporter()).sessionFromBundle(file),
  });
  // Drops and the file picker take models and drawings alike: each file is routed by its name and content.
  shell.onOpenFiles = (files) =>
    void routeFiles(files).then(({ drawings, modelFiles }) => {
      if (drawings.length === 0) {
        void models.load({ kind: 'files', files: modelFiles });
        return;
      }
      const opened = modelFiles.length > 0 ? models.load({ kind: 'files', files: modelFiles }) : Promise.resolve(true);
      // Drawings dropped with their model open once that model is in, never onto the previous one.
      void opened.then((ok) => {
        if (ok) void persistence.openDrawings(drawings.map((d) => d.file));
        else
          shell.showMessage(
            'error',
            `${drawings.map((d) => d.file.name).join(', ')} not opened: the model dropped with ${drawings.length === 1 ? 'it' : 'them'} did not load.`,
          );
      });
    });
  shell.onOpenDrawing = (files) => void persistence.openDrawings(files);
  // Live collaboration: Share, room links and codes; a room is joined once the first model is open.
  const collab = new CollabController({
    drawing,
    models,
    persistence,
    shell,
    library: () => library,
    pageUrl: () => location.href,
  });
  collab.onSession = (session) => {
    const awareness = session?.awareness;
    if (awareness && session) presence.join(awareness, session.role);
    else presence.leave();
  };
  // The participant list: in the side panel while in a room, and the XR panel's Room row.
  const participants = new ParticipantsPanel(shell.panelHost);
  // First in the side panel: who is in the room and Follow stay in view above the long tool sections.
  shell.panelHost.prepend(participants.element);
  participants.element.hidden = true;
  let participantRows: readonly ParticipantRow[] = [];
  presence.onRows = (rows) => {
    participantRows = rows;
    participants.element.hidden = rows.length === 0;
    participants.render(rows);
    xr?.setRoomRows(rows, collab.roomNote);
  };
  participants.onFollow = (clientId) => presence.follow(clientId);
  participants.onRename = (name) => presence.rename(name);
  collab.onRoomNote = (note) => xr?.setRoomRows(participantRows, note);
  const georeferenceDialog = new GeoreferenceDialog(document.body);
  georeferenceDialog.current = () => models.model?.frame ?? null;
  georeferenceDialog.onApply = (g) => persistence.setUserGeoreference(g);
  shell.onDrawingCommand = (command) => {
    if (command.startsWith('export-')) {
      void exporter()
        .then((e) => e.run(command))
        .catch((error) => shell.showMessage('error', `Export failed: ${(error as Error)?.message ?? error}`));
      return;
    }
    if (command === 'save-drawing') void persistence.saveDrawing();
    else if (command === 'start-over') persistence.startOver(false);
    else if (command === 'georeference') georeferenceDialog.open();
  };
  shell.onOpenUrl = (url) => void models.load({ kind: 'url', url });
  shell.onPickLibrary = openEntry;
  shell.onFrameModel = () => viewer.frameModel();
  // The Analysis panel (and Chart.js) is a chunk of its own, loaded when first opened.
  let analysis: AnalysisPanel | null = null;
  let analysisLoading: Promise<AnalysisPanel> | null = null;
  const toggleAnalysis = () => {
    analysisLoading ??= import('./ui/AnalysisPanel').then(
      ({ AnalysisPanel }) => (analysis = new AnalysisPanel({ drawing, vectorizer, viewer, shell })),
    );
    analysisLoading
      .then((panel) => panel.toggle())
      .catch((error) => {
        analysisLoading = null;
        shell.showMessage('error', `The Analysis panel could not be loaded: ${(error as Error)?.message ?? error}`);
      });
  };
  shell.onToggleAnalysis = toggleAnalysis;
  const help = new HelpOverlay(document.body);
  shell.onHelp = () => help.toggle();
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement) return;
    // Behind the modal help every key rests, undo included; ? (or Escape, natively) closes it.
    if (help.isOpen) {
      if (e.key === '?') {
        e.preventDefault();
        help.close();
      }
      return;
    }
    // Undo: Ctrl+Z (⌘Z); redo: Ctrl+Shift+Z or Ctrl+Y.
    if ((e.ctrlKey || e.metaKey) && !e.altKey) {
      const key = e.key.toLowerCase();
      if (key === 'z' || key === 'y') {
        e.preventDefault();
        if (key === 'y' || e.shiftKey) drawing.redo();
        else drawing.undo();
      }
      return;
    }
    if (e.altKey) return;
    if (e.target instanceof HTMLSelectElement || e.target instanceof HTMLTextAreaElement) return;
    if (e.key === '?') {
      e.preventDefault();
      help.open();
      return;
    }
    if (drawing.handleKey(e)) {
      e.preventDefault();
      return;
    }
    if (e.key === 'f' || e.key === 'F') viewer.frameModel();
    else if (e.key === 'a' || e.key === 'A') toggleAnalysis();
  });

  let ready = false;
  installQAHandle({
    version: VERSION,
    viewer,
    shell,
    models,
    cursor,
    drawing,
    vectorizer,
    tuning: () => tuning.qaState(),
    isReady: () => ready,
    autosave: () => autosave.state,
    xr: () => xr,
    study: () => study.qaState(),
    analysis: () => analysis?.qaState() ?? null,
    collab: () => collab.qaState(),
    presence: () => presence.qaState(),
  });

  const manifest = await loadLibrary(`${import.meta.env.BASE_URL}library.json`);
  library = manifest.entries;
  for (const p of manifest.problems) shell.showMessage('warning', p);

  // ?model=<library id or URL>; a failed ?model= falls back to the default so the app is usable.
  const requested = new URLSearchParams(location.search).get('model');
  const requestedEntry = requested ? library.find((e) => e.id === requested) : undefined;
  shell.setLibrary(library, requestedEntry?.id ?? (requested ? null : DEFAULT_MODEL_ID));
  let loaded = false;
  if (requestedEntry) loaded = await models.load(requestedEntry.source, requestedEntry.id);
  else if (requested) loaded = await models.load({ kind: 'url', url: requested });
  else {
    // No ?model=: reopen what was open last (its drawing is restored with it); a model from disk cannot reopen
    // itself, so the last one is offered (also after another model was opened since).
    const { last, lastFile } = await persistence.lastOpened();
    const lastEntry = last?.model.libraryId ? library.find((e) => e.id === last.model.libraryId) : undefined;
    if (last && lastEntry && last.model.kind === 'library') loaded = await models.load(lastEntry.source, lastEntry.id);
    else if (last?.model.kind === 'url' && last.model.url)
      loaded = await models.load({ kind: 'url', url: last.model.url });
    if (lastFile) persistence.offerReopen(lastFile);
  }
  if (!loaded) {
    const fallback = library.find((e) => e.id === DEFAULT_MODEL_ID) ?? BUILT_IN_ENTRY;
    await models.load(fallback.source, fallback.id);
  }
  await persistence.attached;
  ready = true;
  await collab.joinFromPage();
}

/** The autosave indicator's text, whether it shows a problem, and its tooltip (the whole story). */
function autosaveStatus(state: AutosaveState): [string, boolean, string] {
  if (!state.writable)
    return ['Read-only: open in another tab', true, 'Another tab holds this drawing: edit it there.'];
  if (state.lastError) {
    const text = /quota/i.test(state.lastError) ? 'Not saved: storage full' : 'Not saved';
    return [text, true, `${text} (${state.lastError}). Save or export the drawing to keep it.`];
  }
  if (state.pending > 0 || state.savedRevision < state.revision)
    return ['Saving…', false, 'Saving the drawing in this browser…'];
  // The storage kind goes into the tooltip: the toolbar keeps one row at 1280 px.
  const where =
    state.persisted === true
      ? 'persistent storage: the browser keeps it'
      : state.persisted === false
        ? 'best-effort storage: the browser may clear it when space runs low; export to be safe'
        : 'this browser';
  return ['✓ Saved', false, `Every change is saved in ${where}.`];
}

start().catch((error) => {
  console.error(error);
  const note = document.createElement('p');
  note.setAttribute('role', 'alert');
  note.style.cssText = 'padding:16px;color:#ffb4ab;font:16px system-ui';
  note.textContent = `Draw2Vector could not start: ${(error as Error).message}. WebGL2 is required.`;
  document.body.prepend(note);
});
