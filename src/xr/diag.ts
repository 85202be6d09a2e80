/**
 * `?xr=diag`: what this browser and headset really offer, shown on the page and downloadable as JSON, for
 * the first session on a real device (HoloLens 2 Edge first). Plain DOM and WebXR, no three. The report is
 * also `window.__xrDiagReport`; under `?xr=emulate,diag` it describes the emulated device (for tests).
 */

import { downloadBlob } from '../ui/download';

/** Optional features the session test asks for; the report says which were granted. */
const OPTIONAL_FEATURES = [
  'local-floor',
  'bounded-floor',
  'unbounded',
  'hand-tracking',
  'hit-test',
  'anchors',
  'layers',
  'dom-overlay',
];
const MODES: XRSessionMode[] = ['inline', 'immersive-vr', 'immersive-ar'];
const REFERENCE_SPACES: XRReferenceSpaceType[] = ['local-floor', 'local', 'bounded-floor', 'unbounded', 'viewer'];
/** How long each session runs to measure the frame rate and collect input sources. */
const MEASURE_MS = 2000;
const MAX_EVENTS = 50;

export interface XrDiagInput {
  handedness: string;
  targetRayMode: string;
  profiles: string[];
  /** null: no joints (`hand === null`); else the joint count. */
  hand: number | null;
  gripSpace: boolean;
  gamepad: { mapping: string; buttons: number; axes: number } | null;
}

export interface XrDiagSession {
  mode: XRSessionMode;
  optionalFeatures: string[];
  /** The request failed (with every optional feature, and again with 'local-floor' only). */
  error: string | null;
  /** null when the browser does not expose `enabledFeatures` (old Edge). */
  enabledFeatures: string[] | null;
  environmentBlendMode: string | null;
  interactionMode: string | null;
  /** What an app gets by asking local-floor, then local. */
  referenceSpace: 'local-floor' | 'local' | null;
  referenceSpaces: Partial<Record<XRReferenceSpaceType, boolean>>;
  supportedFrameRates: number[] | null;
  frameRate: number | null;
  /** Frames per second over the measurement, from the XR frame timestamps. */
  measuredFps: number | null;
  frames: number;
  views: number | null;
  nativeFramebufferScaleFactor: number | null;
  framebuffer: { width: number; height: number } | null;
  inputSources: XrDiagInput[];
  events: { ms: number; type: string; handedness: string; targetRayMode: string }[];
}

export interface XrDiagReport {
  schema: 'draw2vector-xr-diag/1';
  createdAt: string;
  url: string;
  /** The emulator profile under `?xr=emulate`, else null (a real device). */
  emulated: string | null;
  status: 'collecting' | 'ready' | 'running' | 'done';
  browser: {
    userAgent: string;
    brands: { brand: string; version: string }[] | null;
    fullVersionList: { brand: string; version: string }[] | null;
    platform: string | null;
    platformVersion: string | null;
    secureContext: boolean;
  };
  webgl: { maxTextureSize: number; maxRenderbufferSize: number; maxSamples: number; renderer: string } | null;
  navigatorXr: boolean;
  isSessionSupported: Partial<Record<XRSessionMode, boolean | string>>;
  sessions: XrDiagSession[];
  errors: string[];
}

/** The part of `navigator.userAgentData` we read (not in TypeScript's DOM types). */
interface UAData {
  brands?: { brand: string; version: string }[];
  platform?: string;
  getHighEntropyValues?(hints: string[]): Promise<Record<string, unknown>>;
}

declare global {
  interface Window {
    __xrDiagReport?: XrDiagReport;
  }
}

/** Adds the report panel to `host`, gathers what needs no session, and wires the two buttons. */
export function showDiagnostics(host: HTMLElement): XrDiagReport {
  const report: XrDiagReport = {
    schema: 'draw2vector-xr-diag/1',
    createdAt: new Date().toISOString(),
    url: location.href,
    emulated: window.__xrEmulator?.profile ?? null,
    status: 'collecting',
    browser: {
      userAgent: navigator.userAgent,
      brands: null,
      fullVersionList: null,
      platform: null,
      platformVersion: null,
      secureContext: window.isSecureContext,
    },
    webgl: readWebGL(),
    navigatorXr: Boolean(navigator.xr),
    isSessionSupported: {},
    sessions: [],
    errors: [],
  };
  window.__xrDiagReport = report;

  const panel = el('section', 'xr-diag');
  panel.style.cssText =
    'position:fixed;top:8px;left:8px;z-index:1000;max-width:min(560px,95vw);max-height:90vh;overflow:auto;' +
    'background:#fff;color:#000;font:13px/1.4 monospace;padding:10px;border:2px solid #000;';
  const title = el('h2');
  title.textContent = 'Draw2Vector XR diagnostics';
  title.style.cssText = 'margin:0 0 6px;font-size:16px;';
  const status = el('p', 'xr-diag-status');
  const run = button('Run session test', 'xr-diag-run');
  const download = button('Download JSON', 'xr-diag-download');
  const hint = el('p');
  hint.textContent = `Each immersive mode runs ${MEASURE_MS / 1000} s: keep both hands in view and air-tap once.`;
  const summary = el('pre', 'xr-diag-summary');
  summary.style.whiteSpace = 'pre-wrap';
  const details = el('details');
  const json = el('pre');
  details.append(Object.assign(el('summary'), { textContent: 'Full report (JSON)' }), json);
  // dom-overlay needs a root; this one is only ever shown if a browser grants the feature.
  const overlayRoot = el('div');
  panel.append(title, status, run, download, hint, summary, details, overlayRoot);
  host.append(panel);

  const render = () => {
    status.textContent = `status: ${report.status}`;
    summary.textContent = summarize(report);
    json.textContent = JSON.stringify(report, null, 2);
    run.disabled = report.status === 'collecting' || report.status === 'running';
  };
  render();

  run.addEventListener('click', async () => {
    report.status = 'running';
    render();
    // A real headset needs the click's user activation for each requestSession; modes that fail for want
    // of it can be run by pressing again.
    for (const mode of MODES) {
      if (mode === 'inline' || report.isSessionSupported[mode] !== true) continue;
      const result = await testSession(mode, overlayRoot);
      report.sessions = report.sessions.filter((s) => s.mode !== mode).concat(result);
      render();
    }
    report.status = 'done';
    render();
  });
  download.addEventListener('click', () => {
    const blob = new Blob([JSON.stringify(report, null, 2)], { type: 'application/json' });
    downloadBlob(blob, `xr-diag-${report.createdAt.replace(/[:.]/g, '-')}.json`);
  });

  void collect(report).then(render);
  return report;
}

async function collect(report: XrDiagReport): Promise<void> {
  const ua = (navigator as Navigator & { userAgentData?: UAData }).userAgentData;
  if (ua) {
    report.browser.brands = ua.brands?.map((b) => ({ brand: b.brand, version: b.version })) ?? null;
    report.browser.platform = ua.platform ?? null;
    try {
      const high = await ua.getHighEntropyValues?.(['fullVersionList', 'platformVersion']);
      report.browser.fullVersionList = (high?.fullVersionList as { brand: string; version: string }[]) ?? null;
      report.browser.platformVersion = (high?.platformVersion as string) ?? null;
    } catch (e) {
      report.errors.push(`userAgentData: ${String(e)}`);
    }
  }
  for (const mode of MODES) {
    try {
      report.isSessionSupported[mode] = navigator.xr ? await navigator.xr.isSessionSupported(mode) : false;
    } catch (e) {
      report.isSessionSupported[mode] = String(e);
    }
  }
  report.status = 'ready';
}

function readWebGL(): XrDiagReport['webgl'] {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return null;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const result = {
    maxTextureSize: gl.getParameter(gl.MAX_TEXTURE_SIZE) as number,
    maxRenderbufferSize: gl.getParameter(gl.MAX_RENDERBUFFER_SIZE) as number,
    maxSamples: gl.getParameter(gl.MAX_SAMPLES) as number,
    renderer: String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER)),
  };
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return result;
}

async function testSession(mode: XRSessionMode, overlayRoot: HTMLElement): Promise<XrDiagSession> {
  const r: XrDiagSession = {
    mode,
    optionalFeatures: OPTIONAL_FEATURES,
    error: null,
    enabledFeatures: null,
    environmentBlendMode: null,
    interactionMode: null,
    referenceSpace: null,
    referenceSpaces: {},
    supportedFrameRates: null,
    frameRate: null,
    measuredFps: null,
    frames: 0,
    views: null,
    nativeFramebufferScaleFactor: null,
    framebuffer: null,
    inputSources: [],
    events: [],
  };
  const xr = navigator.xr!;
  let session: XRSession;
  try {
    session = await xr.requestSession(mode, { optionalFeatures: OPTIONAL_FEATURES, domOverlay: { root: overlayRoot } });
  } catch (first) {
    // Some browsers reject a request over one feature they dislike; the minimal request still tells a lot.
    try {
      r.optionalFeatures = ['local-floor'];
      session = await xr.requestSession(mode, { optionalFeatures: r.optionalFeatures });
    } catch (second) {
      r.error = `${String(first)} / ${String(second)}`;
      return r;
    }
  }
  try {
    r.enabledFeatures = session.enabledFeatures ? Array.from(session.enabledFeatures) : null;
    r.environmentBlendMode = session.environmentBlendMode ?? null;
    r.interactionMode = session.interactionMode ?? null;
    r.supportedFrameRates = session.supportedFrameRates ? Array.from(session.supportedFrameRates) : null;
    r.frameRate = session.frameRate ?? null;
    const gl = document.createElement('canvas').getContext('webgl2', { xrCompatible: true })!;
    await gl.makeXRCompatible();
    r.nativeFramebufferScaleFactor = XRWebGLLayer.getNativeFramebufferScaleFactor(session);
    const layer = new XRWebGLLayer(session, gl);
    session.updateRenderState({ baseLayer: layer });
    r.framebuffer = { width: layer.framebufferWidth, height: layer.framebufferHeight };
    let space: XRReferenceSpace | null = null;
    for (const type of REFERENCE_SPACES) {
      const s = await session.requestReferenceSpace(type).catch(() => null);
      r.referenceSpaces[type] = s !== null;
      if (s && !space && (type === 'local-floor' || type === 'local')) {
        space = s;
        r.referenceSpace = type;
      }
    }
    await measure(session, gl, layer, space, r);
  } catch (e) {
    r.error = String(e);
  } finally {
    await session.end().catch(() => {});
  }
  return r;
}

/** Runs the session for MEASURE_MS, clearing each frame (black: nothing on an additive display). */
function measure(
  session: XRSession,
  gl: WebGL2RenderingContext,
  layer: XRWebGLLayer,
  space: XRReferenceSpace | null,
  r: XrDiagSession,
): Promise<void> {
  const seen = new Map<XRInputSource, XrDiagInput>();
  const t0 = performance.now();
  const log = (e: Event) => {
    if (r.events.length >= MAX_EVENTS) return;
    const source = (e as XRInputSourceEvent).inputSource;
    const ms = Math.round(performance.now() - t0);
    if (source) r.events.push({ ms, type: e.type, handedness: source.handedness, targetRayMode: source.targetRayMode });
    else r.events.push({ ms, type: e.type, handedness: '', targetRayMode: '' });
  };
  const types = ['inputsourceschange', 'selectstart', 'select', 'selectend', 'squeezestart', 'squeeze', 'squeezeend'];
  for (const t of types) session.addEventListener(t, log);
  let first = 0;
  let last = 0;
  return new Promise((resolve) => {
    const onFrame = (time: number, frame: XRFrame) => {
      if (r.frames === 0) first = time;
      last = time;
      r.frames++;
      if (space) {
        const pose = frame.getViewerPose(space);
        if (pose) r.views = pose.views.length;
      }
      for (const source of session.inputSources) {
        const entry = seen.get(source) ?? describeSource(source);
        if (!seen.has(source)) {
          seen.set(source, entry);
          r.inputSources.push(entry);
        } else if (source.hand) entry.hand = source.hand.size;
      }
      gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
      gl.clearColor(0, 0, 0, 0);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      if (time - first < MEASURE_MS || r.frames < 2) session.requestAnimationFrame(onFrame);
      else {
        r.measuredFps = Math.round(((r.frames - 1) * 1000 * 10) / (last - first)) / 10;
        for (const t of types) session.removeEventListener(t, log);
        resolve();
      }
    };
    session.requestAnimationFrame(onFrame);
    session.addEventListener('end', () => resolve(), { once: true });
  });
}

function describeSource(source: XRInputSource): XrDiagInput {
  const gp = source.gamepad;
  return {
    handedness: source.handedness,
    targetRayMode: source.targetRayMode,
    profiles: Array.from(source.profiles),
    hand: source.hand ? source.hand.size : null,
    gripSpace: Boolean(source.gripSpace),
    gamepad: gp ? { mapping: gp.mapping, buttons: gp.buttons.length, axes: gp.axes.length } : null,
  };
}

function summarize(r: XrDiagReport): string {
  const lines = [
    `browser: ${r.browser.userAgent}`,
    `brands: ${(r.browser.fullVersionList ?? r.browser.brands ?? []).map((b) => `${b.brand} ${b.version}`).join(', ') || '—'}`,
    `platform: ${r.browser.platform ?? '—'} ${r.browser.platformVersion ?? ''}  secure context: ${r.browser.secureContext}`,
    `emulated: ${r.emulated ?? 'no (real device)'}`,
    `WebGL2: ${r.webgl ? `maxTextureSize ${r.webgl.maxTextureSize}, maxSamples ${r.webgl.maxSamples}, ${r.webgl.renderer}` : 'none'}`,
    `navigator.xr: ${r.navigatorXr}`,
    ...MODES.map((m) => `isSessionSupported('${m}'): ${r.isSessionSupported[m] ?? '…'}`),
  ];
  for (const s of r.sessions) {
    lines.push('', `— ${s.mode} —`);
    if (s.error) lines.push(`error: ${s.error}`);
    lines.push(
      `blend: ${s.environmentBlendMode}  reference space: ${s.referenceSpace}`,
      `enabledFeatures: ${s.enabledFeatures?.join(', ') ?? 'not exposed'}`,
      `frameRate: ${s.frameRate ?? '—'} of [${s.supportedFrameRates?.join(', ') ?? '—'}], measured ${s.measuredFps ?? '—'} fps (${s.frames} frames, ${s.views ?? '?'} views)`,
      `framebuffer: ${s.framebuffer ? `${s.framebuffer.width}×${s.framebuffer.height}` : '—'}, native scale factor ${s.nativeFramebufferScaleFactor ?? '—'}`,
    );
    for (const i of s.inputSources) {
      const gp = i.gamepad
        ? `gamepad ${i.gamepad.mapping || '""'} ${i.gamepad.buttons}b/${i.gamepad.axes}a`
        : 'no gamepad';
      lines.push(
        `input ${i.handedness} ${i.targetRayMode} [${i.profiles.join(', ')}] hand ${i.hand === null ? 'null' : `${i.hand} joints`}, ${gp}`,
      );
    }
    if (s.events.length) lines.push(`events: ${s.events.map((e) => `${e.type}(${e.handedness})`).join(' ')}`);
  }
  if (r.errors.length) lines.push('', ...r.errors);
  return lines.join('\n');
}

function el<K extends keyof HTMLElementTagNameMap>(tag: K, testId?: string): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  if (testId) e.dataset.testid = testId;
  return e;
}

function button(label: string, testId: string): HTMLButtonElement {
  const b = el('button', testId);
  b.type = 'button';
  b.textContent = label;
  b.style.marginRight = '8px';
  return b;
}
