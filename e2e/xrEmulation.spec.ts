import { expect, type Page, test } from '@playwright/test';
import type { XrDiagReport } from '../src/xr/diag';
import { collectErrors } from './helpers';

// The emulated devices of ?xr=emulate (src/xr/emulation), driven through raw WebXR: each test opens a
// session itself on a WebGL2 canvas with an XRWebGLLayer (not through the app's UI) and records what the
// page sees — events, and every frame's input sources with their poses in the reference space.

type Pose = { p: [number, number, number]; q: [number, number, number, number] };
interface SeenSource {
  targetRayMode: string;
  handedness: string;
  profiles: string[];
  /** 'null', 'undefined' or the joint count. */
  hand: string | number;
  gamepadButtons: number | null;
  ray: Pose | null;
  grip: Pose | null;
}
interface SeenEvent {
  type: string;
  handedness?: string;
  targetRayMode?: string;
  /** The source's target ray when the event fired. */
  ray?: Pose | null;
  added?: string[];
  removed?: string[];
}
interface XrLog {
  blend: string;
  enabledFeatures: string[];
  referenceSpace: string;
  frames: number;
  sources: SeenSource[];
  events: SeenEvent[];
  ended: boolean;
}
type TestWindow = Window & { __xrTest?: XrLog; __xrTestSession?: XRSession };

/** `query` starts with '?': relative to baseURL, so a deployed sub-path (E2E_BASE_URL=…/sub/path/) works. */
async function openEmulated(page: Page, query: string): Promise<void> {
  await page.goto(query);
  await page.waitForFunction(() => Boolean(window.__xrEmulator), null, { timeout: 120_000 });
}

/** Starts a session from page code and records into window.__xrTest; returns once the first frame ran. */
async function startSession(page: Page, mode: XRSessionMode, optionalFeatures: string[]): Promise<XrLog> {
  await page.evaluate(
    async ({ mode, optionalFeatures }) => {
      const w = window as TestWindow;
      const gl = document.createElement('canvas').getContext('webgl2', { xrCompatible: true })!;
      const session = await navigator.xr!.requestSession(mode, { optionalFeatures });
      session.updateRenderState({ baseLayer: new XRWebGLLayer(session, gl) });
      let type: XRReferenceSpaceType = 'local-floor';
      const space = await session.requestReferenceSpace(type).catch(() => {
        type = 'local';
        return session.requestReferenceSpace(type);
      });
      const log: XrLog = {
        blend: session.environmentBlendMode ?? '',
        enabledFeatures: Array.from(session.enabledFeatures ?? []),
        referenceSpace: type,
        frames: 0,
        sources: [],
        events: [],
        ended: false,
      };
      const pose = (frame: XRFrame, s: XRSpace | undefined): Pose | null => {
        const t = s ? frame.getPose(s, space)?.transform : undefined;
        if (!t) return null;
        const { x, y, z } = t.position;
        const o = t.orientation;
        return { p: [x, y, z], q: [o.x, o.y, o.z, o.w] };
      };
      const onInput = (e: Event) => {
        const { inputSource: s, frame } = e as XRInputSourceEvent;
        log.events.push({
          type: e.type,
          handedness: s.handedness,
          targetRayMode: s.targetRayMode,
          ray: pose(frame, s.targetRaySpace),
        });
      };
      for (const t of ['selectstart', 'select', 'selectend', 'squeezestart', 'squeeze', 'squeezeend']) {
        session.addEventListener(t, onInput);
      }
      session.addEventListener('inputsourceschange', (e) => {
        const { added, removed } = e as XRInputSourcesChangeEvent;
        log.events.push({
          type: e.type,
          added: added.map((s) => `${s.targetRayMode}/${s.handedness}`),
          removed: removed.map((s) => `${s.targetRayMode}/${s.handedness}`),
        });
      });
      session.addEventListener('end', () => {
        log.ended = true;
      });
      const onFrame = (_t: number, frame: XRFrame) => {
        log.frames++;
        log.sources = Array.from(session.inputSources, (s) => ({
          targetRayMode: s.targetRayMode,
          handedness: s.handedness,
          profiles: Array.from(s.profiles),
          hand: s.hand === null ? 'null' : s.hand === undefined ? 'undefined' : s.hand.size,
          gamepadButtons: s.gamepad ? s.gamepad.buttons.length : null,
          ray: pose(frame, s.targetRaySpace),
          grip: pose(frame, s.gripSpace),
        }));
        session.requestAnimationFrame(onFrame);
      };
      session.requestAnimationFrame(onFrame);
      w.__xrTest = log;
      w.__xrTestSession = session;
    },
    { mode, optionalFeatures },
  );
  await page.waitForFunction(() => ((window as TestWindow).__xrTest?.frames ?? 0) > 0);
  return log(page);
}

function log(page: Page): Promise<XrLog> {
  return page.evaluate(() => (window as TestWindow).__xrTest!);
}

/** Waits until the recorded events include one matching `type` (and handedness/mode when given). */
async function waitForEvent(page: Page, type: string, from = 0): Promise<void> {
  await page.waitForFunction(
    ({ type, from }) => (window as TestWindow).__xrTest!.events.slice(from).some((e) => e.type === type),
    { type, from },
  );
}

async function endSession(page: Page): Promise<void> {
  await page.evaluate(() => (window as TestWindow).__xrTestSession!.end());
  await page.waitForFunction(() => (window as TestWindow).__xrTest!.ended);
}

/** Rotates (0, 0, −1) by a quaternion: the ray direction of a pose. */
function forward([x, y, z, w]: Pose['q']): [number, number, number] {
  // v' = v + 2w(q×v) + 2q×(q×v), with v = (0, 0, −1)
  const cx = -y;
  const cy = x;
  const ccx = -z * cy;
  const ccy = z * cx;
  const ccz = x * cy - y * cx;
  return [2 * w * cx + 2 * ccx, 2 * w * cy + 2 * ccy, -1 + 2 * ccz];
}

function expectClose(actual: number[], expected: number[], digits = 3): void {
  expect(actual.length).toBe(expected.length);
  for (let i = 0; i < actual.length; i++) {
    expect(actual[i], `component ${i} of [${actual}] vs [${expected}]`).toBeCloseTo(expected[i], digits);
  }
}

test('hololens2: additive in both modes, joint-less hands whose air tap fires select', async ({ page }) => {
  const errors = collectErrors(page);
  await openEmulated(page, '?xr=emulate&device=hololens2');
  const supported = await page.evaluate(async () =>
    Promise.all(['immersive-ar', 'immersive-vr'].map((m) => navigator.xr!.isSessionSupported(m as XRSessionMode))),
  );
  expect(supported).toEqual([true, true]);

  const ar = await startSession(page, 'immersive-ar', ['local-floor', 'hand-tracking']);
  expect(ar.blend).toBe('additive');
  expect(ar.referenceSpace).toBe('local-floor');
  // 'hand-tracking' is granted, and still the hands have no joints (Edge ≥ 110).
  expect(ar.enabledFeatures).toContain('hand-tracking');
  await page.waitForFunction(() => (window as TestWindow).__xrTest!.sources.length === 2);
  for (const s of (await log(page)).sources) {
    expect(s).toMatchObject({
      targetRayMode: 'tracked-pointer',
      hand: 'null',
      profiles: ['generic-hand-select-grasp', 'generic-hand-select'],
      gamepadButtons: 5,
    });
  }
  expect((await log(page)).sources.map((s) => s.handedness)).toEqual(['left', 'right']);

  // setPose moves the hand's target ray at the next frame.
  await page.evaluate(async () => {
    window.__xrEmulator!.setPose('right', { x: 0.1, y: 1.4, z: -0.3 }, { x: 0, y: 0, z: 0, w: 1 });
    await window.__xrEmulator!.nextFrame();
  });
  const right = (await log(page)).sources.find((s) => s.handedness === 'right')!;
  expectClose(right.ray!.p, [0.1, 1.4, -0.3]);

  // Air tap: selectstart when the pinch rises, select then selectend when it returns to 0 (spec order).
  const before = (await log(page)).events.length;
  await page.evaluate(() => window.__xrEmulator!.pinch('right', 1));
  await waitForEvent(page, 'selectstart', before);
  await page.evaluate(() => window.__xrEmulator!.pinch('right', 0));
  await waitForEvent(page, 'selectend', before);
  const tap = (await log(page)).events.slice(before);
  expect(tap.map((e) => `${e.type}/${e.handedness}`)).toEqual(['selectstart/right', 'select/right', 'selectend/right']);
  expectClose(tap[0].ray!.p, [0.1, 1.4, -0.3]);
  await endSession(page);

  const vr = await startSession(page, 'immersive-vr', ['local-floor', 'hand-tracking']);
  expect(vr.blend).toBe('additive');
  await endSession(page);
  expect(await page.evaluate(() => window.__xrEmulator!.profile)).toBe('hololens2');
  expect(errors).toEqual([]);
});

test('hololens2-local: no local-floor, so a session falls back to local', async ({ page }) => {
  await openEmulated(page, '?xr=emulate&device=hololens2-local');
  const s = await startSession(page, 'immersive-ar', ['local-floor', 'hand-tracking']);
  expect(s.enabledFeatures).not.toContain('local-floor');
  expect(s.referenceSpace).toBe('local');
  await endSession(page);
});

test('an unknown device falls back to hololens2 with a warning naming the valid ones', async ({ page }) => {
  const warnings: string[] = [];
  page.on('console', (m) => {
    if (m.type() === 'warning') warnings.push(m.text());
  });
  await openEmulated(page, '?xr=emulate&device=hololens3');
  expect(await page.evaluate(() => window.__xrEmulator!.profile)).toBe('hololens2');
  expect(warnings.some((w) => w.includes('hololens3') && w.includes('quest3') && w.includes('visionpro'))).toBe(true);
});

test('quest3: controllers with gamepads and trigger select; jointed hands in hand mode', async ({ page }) => {
  const errors = collectErrors(page);
  await openEmulated(page, '?xr=emulate&device=quest3');
  const s = await startSession(page, 'immersive-vr', ['local-floor', 'hand-tracking']);
  expect(s.blend).toBe('opaque');
  await page.waitForFunction(() => (window as TestWindow).__xrTest!.sources.length === 2);
  for (const c of (await log(page)).sources) {
    expect(c.targetRayMode).toBe('tracked-pointer');
    expect(typeof c.hand).toBe('string'); // no joints
    expect(c.gamepadButtons).toBeGreaterThan(0);
  }

  let from = (await log(page)).events.length;
  await page.evaluate(() => window.__xrEmulator!.trigger('right', 1));
  await waitForEvent(page, 'selectstart', from);
  await page.evaluate(() => window.__xrEmulator!.trigger('right', 0));
  await waitForEvent(page, 'selectend', from);

  await page.evaluate(() => window.__xrEmulator!.setInputMode('hand'));
  await page.waitForFunction(() => {
    const sources = (window as TestWindow).__xrTest!.sources;
    return sources.length === 2 && sources.every((x) => x.hand === 25);
  });
  from = (await log(page)).events.length;
  await page.evaluate(() => window.__xrEmulator!.pinch('left', 1));
  await waitForEvent(page, 'selectstart', from);
  expect((await log(page)).events.slice(from).find((e) => e.type === 'selectstart')?.handedness).toBe('left');
  await page.evaluate(() => window.__xrEmulator!.pinch('left', 0));
  await waitForEvent(page, 'selectend', from);
  await endSession(page);
  expect(errors).toEqual([]);
});

test('visionpro: a transient pointer exists only while pinched, starts on the gaze and follows the hand', async ({
  page,
}) => {
  const errors = collectErrors(page);
  await openEmulated(page, '?xr=emulate&device=visionpro');
  expect(await page.evaluate(() => navigator.xr!.isSessionSupported('immersive-ar'))).toBe(false);
  const s = await startSession(page, 'immersive-vr', ['local-floor', 'hand-tracking']);
  expect(s.blend).toBe('opaque');
  expect(s.enabledFeatures).not.toContain('hand-tracking');
  await page.evaluate(() => window.__xrEmulator!.nextFrame(3));
  expect((await log(page)).sources).toEqual([]);

  // Pinch: 'added', then selectstart, in one frame; the ray starts at the head looking ahead (−Z).
  let from = (await log(page)).events.length;
  await page.evaluate(() => window.__xrEmulator!.pinch('right', 1));
  await waitForEvent(page, 'selectstart', from);
  let events = (await log(page)).events.slice(from);
  expect(events.map((e) => e.type)).toEqual(['inputsourceschange', 'selectstart']);
  expect(events[0].added).toEqual(['transient-pointer/none']);
  const head = await page.evaluate(() => window.__xrEmulator!.headPose().position);
  expectClose(events[1].ray!.p, [head.x, head.y, head.z]);
  expectClose(forward(events[1].ray!.q), [0, 0, -1]);

  await page.waitForFunction(() => (window as TestWindow).__xrTest!.sources.length === 1);
  const pointer = (await log(page)).sources[0];
  expect(pointer).toMatchObject({
    targetRayMode: 'transient-pointer',
    handedness: 'none',
    hand: 'null',
    profiles: ['generic-button-invisible', 'generic-button'],
  });
  // The grip is the pinch point, at the right hand (±0.25, 1.5, −0.4 by default).
  const grip0 = pointer.grip!.p;
  expect(Math.hypot(grip0[0] - 0.25, grip0[1] - 1.5, grip0[2] + 0.4)).toBeLessThan(0.2);

  // Moving the hand moves the grip and the ray alike.
  await page.evaluate(async () => {
    window.__xrEmulator!.setPose('right', { x: 0.35, y: 1.45, z: -0.4 });
    await window.__xrEmulator!.nextFrame();
  });
  const moved = (await log(page)).sources[0];
  expectClose(moved.grip!.p, [grip0[0] + 0.1, grip0[1] - 0.05, grip0[2]]);
  expectClose(moved.ray!.p, [head.x + 0.1, head.y - 0.05, head.z]);

  // Release: select, selectend, then 'removed'.
  from = (await log(page)).events.length;
  await page.evaluate(() => window.__xrEmulator!.pinch('right', 0));
  await waitForEvent(page, 'inputsourceschange', from);
  events = (await log(page)).events.slice(from);
  expect(events.map((e) => e.type)).toEqual(['select', 'selectend', 'inputsourceschange']);
  expect(events[2].removed).toEqual(['transient-pointer/none']);
  await page.waitForFunction(() => (window as TestWindow).__xrTest!.sources.length === 0);

  // gazeAt aims the next pinch's first ray; the left hand works alike.
  from = (await log(page)).events.length;
  await page.evaluate(() => {
    const h = window.__xrEmulator!.headPose().position;
    window.__xrEmulator!.gazeAt({ x: h.x + 1, y: h.y, z: h.z - 1 });
    window.__xrEmulator!.pinch('left', 0.6);
  });
  await waitForEvent(page, 'selectstart', from);
  const start = (await log(page)).events.slice(from).find((e) => e.type === 'selectstart')!;
  expectClose(forward(start.ray!.q), [Math.SQRT1_2, 0, -Math.SQRT1_2]);
  await page.evaluate(() => window.__xrEmulator!.pinch('left', 0));
  await waitForEvent(page, 'selectend', from);
  await endSession(page);
  expect(errors).toEqual([]);
});

test('visionpro-hands: jointed hands that never select, besides the transient pointer', async ({ page }) => {
  await openEmulated(page, '?xr=emulate&device=visionpro-hands');
  const s = await startSession(page, 'immersive-vr', ['local-floor', 'hand-tracking']);
  expect(s.enabledFeatures).toContain('hand-tracking');
  await page.waitForFunction(() => (window as TestWindow).__xrTest!.sources.length === 2);
  expect((await log(page)).sources.map((x) => x.hand)).toEqual([25, 25]);
  const from = (await log(page)).events.length;
  await page.evaluate(() => window.__xrEmulator!.pinch('right', 1));
  await waitForEvent(page, 'selectstart', from);
  await page.waitForFunction(() => (window as TestWindow).__xrTest!.sources.length === 3);
  const pointer = (await log(page)).sources.find((x) => x.targetRayMode === 'transient-pointer')!;
  expect(pointer.profiles).toEqual(['generic-button']);
  await page.evaluate(() => window.__xrEmulator!.pinch('right', 0));
  await waitForEvent(page, 'selectend', from);
  const selects = (await log(page)).events.slice(from).filter((e) => e.type.startsWith('select'));
  expect(selects.every((e) => e.targetRayMode === 'transient-pointer')).toBe(true);
  await endSession(page);
});

test('?xr=emulate,diag reports the emulated HoloLens 2 and downloads the report as JSON', async ({ page }) => {
  const errors = collectErrors(page);
  await page.goto('?xr=emulate,diag');
  await page.waitForFunction(() => window.__xrDiagReport?.status === 'ready', null, { timeout: 120_000 });
  let report = (await page.evaluate(() => window.__xrDiagReport!)) as XrDiagReport;
  expect(report.emulated).toBe('hololens2');
  expect(report.isSessionSupported).toEqual({ inline: true, 'immersive-vr': true, 'immersive-ar': true });
  expect(report.webgl?.maxTextureSize).toBeGreaterThan(0);

  await page.getByTestId('xr-diag-run').click();
  await page.waitForFunction(() => window.__xrDiagReport!.status === 'done', null, { timeout: 60_000 });
  report = (await page.evaluate(() => window.__xrDiagReport!)) as XrDiagReport;
  expect(report.sessions.map((s) => s.mode)).toEqual(['immersive-vr', 'immersive-ar']);
  for (const s of report.sessions) {
    expect(s.error).toBeNull();
    expect(s.environmentBlendMode).toBe('additive');
    expect(s.referenceSpace).toBe('local-floor');
    expect(s.enabledFeatures).toEqual(expect.arrayContaining(['local-floor', 'hand-tracking']));
    expect(s.enabledFeatures).not.toContain('layers');
    expect(s.supportedFrameRates).toEqual([60]);
    expect(s.frames).toBeGreaterThan(1);
    expect(s.measuredFps).not.toBeNull();
    expect(s.nativeFramebufferScaleFactor).not.toBeNull();
    expect(s.inputSources.map((i) => [i.handedness, i.targetRayMode, i.hand])).toEqual([
      ['left', 'tracked-pointer', null],
      ['right', 'tracked-pointer', null],
    ]);
    expect(s.inputSources[0].profiles).toEqual(['generic-hand-select-grasp', 'generic-hand-select']);
  }
  await expect(page.getByTestId('xr-diag-summary')).toContainText('hand null');

  const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('xr-diag-download').click()]);
  expect(download.suggestedFilename()).toMatch(/^xr-diag-.+\.json$/);
  const { readFile } = await import('node:fs/promises');
  const saved = JSON.parse(await readFile(await download.path(), 'utf8')) as XrDiagReport;
  expect(saved.schema).toBe('draw2vector-xr-diag/1');
  expect(saved.sessions).toEqual(report.sessions);
  expect(errors).toEqual([]);
});
