/**
 * Composition root: the only module that wires everything together. Order matters only where
 * noted; everything else is plain construction.
 */
import { Ray } from 'three';
import { attachMouseAdapter } from './input/mouseAdapter';
import { installQAHandle } from './qa/qaHandle';
import { CursorView } from './scene/CursorView';
import { createBrowserServices } from './scene/loading/browserServices';
import { SurfaceHit } from './scene/picking/SurfacePicker';
import { Viewer } from './scene/Viewer';
import { AppShell } from './ui/AppShell';
import { DrawingController } from './ui/DrawingController';
import { BUILT_IN_ENTRY, DEFAULT_MODEL_ID, type LibraryEntry, loadLibrary } from './ui/library';
import { ModelController } from './ui/ModelController';
import { VectorizeController } from './ui/VectorizeController';

const VERSION = '0.1.0';

async function start(): Promise<void> {
  const shell = new AppShell(document.getElementById('app')!);
  const viewer = new Viewer(shell.canvas);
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
    (sample) => drawing.claim(sample),
    (sample) => drawing.handlePointer(sample),
  );
  viewer.beforeRender = () => {
    drawing.frame();
    const head = drawing.strokeHead;
    // While a stroke is drawn the cursor sits on its head: no pick needed, except for vector mode's hover.
    const needsPick = !head || drawing.toolMode === 'vector';
    const isOnSurface =
      needsPick && pointer.inside && !!models.picker?.pick(viewer.rayFromClient(pointer.x, pointer.y, ray), hit);
    if (head) cursor.showAt(head);
    else if (isOnSurface) cursor.showAt(hit);
    else cursor.hide();
    // The Tapline's rubber band follows the cursor.
    if (drawing.toolMode === 'vector') drawing.vectorTool?.hover(isOnSurface ? hit : null);
  };

  // The cursor's picker caches each mesh's world transform: a new display scale moves the meshes.
  drawing.onModelScale = () => models.picker?.updateTransforms();
  // Brush sizes are in model units; the cursor lives in world space, scaled with the model.
  drawing.onBrushRadius = (radius) => {
    cursor.setRadius(radius * viewer.modelScale);
    viewer.requestRender();
  };
  drawing.onToolMode = (mode) => cursor.setMode(mode);
  // Vectorization runs in a worker holding a copy of the model's surface, sent once per load.
  const vectorizer = new VectorizeController(drawing, shell);
  drawing.curveActions.vectorizeStroke = (id) => vectorizer.vectorizeStroke(id);
  drawing.curveActions.measureArea = (id, points) => vectorizer.measureArea(id, points);
  models.onModelChanged = (model) => {
    drawing.setModel(model);
    // After the drawing: the vectorizer reads strokes from the new model's document.
    vectorizer.setModel(model);
    cursor.hide();
  };

  let library: LibraryEntry[] = [BUILT_IN_ENTRY];
  const openEntry = (id: string) => {
    const entry = library.find((e) => e.id === id);
    if (entry) void models.load(entry.source, entry.id);
  };
  shell.onOpenFiles = (files) => void models.load({ kind: 'files', files });
  shell.onOpenUrl = (url) => void models.load({ kind: 'url', url });
  shell.onPickLibrary = openEntry;
  shell.onFrameModel = () => viewer.frameModel();
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement) return;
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
    if (drawing.handleKey(e)) {
      e.preventDefault();
      return;
    }
    if (e.key === 'f' || e.key === 'F') viewer.frameModel();
  });

  let ready = false;
  installQAHandle({ version: VERSION, viewer, shell, models, cursor, drawing, vectorizer, isReady: () => ready });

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
  if (!loaded) {
    const fallback = library.find((e) => e.id === DEFAULT_MODEL_ID) ?? BUILT_IN_ENTRY;
    await models.load(fallback.source, fallback.id);
  }
  ready = true;
}

start().catch((error) => {
  console.error(error);
  const note = document.createElement('p');
  note.setAttribute('role', 'alert');
  note.style.cssText = 'padding:16px;color:#ffb4ab;font:16px system-ui';
  note.textContent = `Draw2Vector could not start: ${(error as Error).message}. WebGL2 is required.`;
  document.body.prepend(note);
});
