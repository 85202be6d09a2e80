import type { Viewer } from '../scene/Viewer';
import { type PointerListener, PointerSample } from './pointer';

/**
 * Mouse, pen and touch on the canvas → {@link PointerSample}s. Moves are coalesced to one per
 * animation frame (the latest position), which is what the per-frame drawing path consumes;
 * presses and releases are delivered at once so no click is lost.
 *
 * `claim(sample)` decides on press whether the gesture draws (true) or navigates (false): a
 * claimed gesture disables the orbit controls until release. Listening in the capture phase
 * runs this before OrbitControls sees the press.
 */
export function attachMouseAdapter(
  viewer: Viewer,
  claim: (sample: PointerSample) => boolean,
  listener: PointerListener,
): () => void {
  const canvas = viewer.canvas;
  const sample = new PointerSample();
  let activeId: number | null = null;
  let pendingMove = false;
  let frame = 0;

  const fill = (e: PointerEvent, phase: PointerSample['phase']) => {
    sample.phase = phase;
    sample.pointerId = e.pointerId;
    sample.device = e.pointerType === 'pen' ? 'pen' : e.pointerType === 'touch' ? 'touch' : 'mouse';
    viewer.camera.updateMatrixWorld();
    viewer.rayFromClient(e.clientX, e.clientY, sample.ray);
    sample.penTip = null;
    sample.pressure = e.pointerType === 'mouse' || e.pressure === 0 ? 0.5 : e.pressure;
    sample.timeMs = e.timeStamp;
    sample.navigate = e.altKey;
    sample.addToSelection = e.shiftKey || e.ctrlKey || e.metaKey;
  };
  const lastMove = { x: 0, y: 0, event: null as PointerEvent | null };

  const onDown = (e: PointerEvent) => {
    if (activeId !== null || e.button !== 0) return;
    fill(e, 'down');
    sample.pressed = true;
    if (sample.navigate || !claim(sample)) return;
    activeId = e.pointerId;
    viewer.controls.enabled = false;
    canvas.setPointerCapture(e.pointerId);
    listener(sample);
  };
  const onMove = (e: PointerEvent) => {
    if (e.pointerId !== activeId) return;
    lastMove.event = e;
    if (pendingMove) return;
    pendingMove = true;
    frame = requestAnimationFrame(() => {
      pendingMove = false;
      if (activeId === null || !lastMove.event) return;
      fill(lastMove.event, 'move');
      sample.pressed = true;
      listener(sample);
    });
  };
  const finish = (e: PointerEvent, phase: 'up' | 'cancel') => {
    if (e.pointerId !== activeId) return;
    cancelAnimationFrame(frame);
    pendingMove = false;
    // Deliver the last coalesced move first, so the stroke ends where the pointer did.
    if (lastMove.event && phase === 'up') {
      fill(lastMove.event, 'move');
      sample.pressed = true;
      listener(sample);
    }
    fill(e, phase);
    sample.pressed = false;
    activeId = null;
    lastMove.event = null;
    viewer.controls.enabled = true;
    listener(sample);
  };
  const onUp = (e: PointerEvent) => finish(e, 'up');
  const onCancel = (e: PointerEvent) => finish(e, 'cancel');

  canvas.addEventListener('pointerdown', onDown, { capture: true });
  canvas.addEventListener('pointermove', onMove);
  canvas.addEventListener('pointerup', onUp);
  canvas.addEventListener('pointercancel', onCancel);
  canvas.addEventListener('lostpointercapture', onCancel);
  return () => {
    canvas.removeEventListener('pointerdown', onDown, { capture: true });
    canvas.removeEventListener('pointermove', onMove);
    canvas.removeEventListener('pointerup', onUp);
    canvas.removeEventListener('pointercancel', onCancel);
    canvas.removeEventListener('lostpointercapture', onCancel);
  };
}
