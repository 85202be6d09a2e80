/**
 * This machine's floor for a per-frame paint submit: a page with nothing but one WebGL2 context
 * issues the smallest GL sequence a stamp pass needs — bind a render target, viewport, program,
 * vertex array, one 1 KB uniform array (64 vec4, as the stamp pass uploads), one multi-draw of a
 * single triangle into a 16 × 16 corner, and the state given back (vertex array, program, canvas
 * framebuffer, viewport): 10 calls; on every other frame also a composite pass that reads the stamped
 * texture into a second target (15 calls: a paint submit's shape, stamps then composite) — as the first
 * GL work of each requestAnimationFrame, timed with performance.now() (the page is served cross-origin
 * isolated: 5 µs ticks).
 *
 * Two figures: the sequence as the first GL work of a frame (what the app's submit is), and the
 * same sequence repeated within one task (the cost of the calls themselves, warm). With
 * `loadTriangles`, every frame also draws that many tiny triangles to the canvas, so software GL
 * spends about as long on each frame as on the app's big-mesh frames (the app's condition: the
 * GPU process has just spent a second or more rasterizing when the submit runs). The paint bench
 * reports these next to the app's own submit time.
 */
import type { Page } from '@playwright/test';

const IDLE_FRAMES = 240;
const LOADED_FRAMES = 40;
const REPEATS = 20;

export interface GlFloor {
  /** Median µs of the one-pass sequence (the stamps) as a frame's first GL work. */
  firstInFrameUs: number;
  /** Median µs of one sequence repeated {@link REPEATS} times in one task. */
  repeatedUs: number;
  /** The same for the two-pass sequence: the stamps, then a composite reading them (a paint submit's shape). */
  twoPassFirstInFrameUs: number;
  twoPassRepeatedUs: number;
  /** GL calls in the sequences. */
  calls: number;
  twoPassCalls: number;
  frames: number;
}

/**
 * The page, as one HTML file (written into the served build by the paint bench); `?load=N` draws N
 * tiny triangles per frame.
 */
export function glFloorPage(): string {
  return `<!doctype html><html lang="en"><head><meta charset="utf-8"><link rel="icon" href="data:,"><title>GL floor</title></head>
<body><canvas id="c" width="900" height="640"></canvas><script>
const load = Number(new URLSearchParams(location.search).get('load') || 0);
${PAGE_SCRIPT}(load ? ${LOADED_FRAMES} : ${IDLE_FRAMES}, ${REPEATS}, load);
</script></body></html>`;
}

/** Opens the floor page at `url` (with `loadTriangles` per frame, 0 for none) and waits for its figures. */
export async function measureGlFloor(page: Page, url: string, loadTriangles: number): Promise<GlFloor> {
  await page.goto(loadTriangles ? `${url}?load=${loadTriangles}` : url);
  const isolated = await page.evaluate(() => crossOriginIsolated);
  if (!isolated) throw new Error('the GL floor page is not cross-origin isolated');
  await page.waitForFunction(() => (window as { glFloor?: GlFloor }).glFloor !== undefined, null, {
    timeout: 600_000,
  });
  return page.evaluate(() => (window as unknown as { glFloor: GlFloor }).glFloor);
}

/**
 * Runs in the page, as plain JavaScript (a string: a transpiled function's source could name helpers
 * the page does not have).
 */
const PAGE_SCRIPT = `
(function (frames, repeats, loadTriangles) {
  const canvas = document.getElementById('c');
  const gl = canvas.getContext('webgl2');
  const shader = (type, source) => {
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    return s;
  };
  const program = gl.createProgram();
  gl.attachShader(program, shader(gl.VERTEX_SHADER, '#version 300 es\\nin vec2 p; void main() { gl_Position = vec4(p, 0, 1); }'));
  gl.attachShader(program, shader(gl.FRAGMENT_SHADER,
    '#version 300 es\\nprecision highp float; uniform vec4 stamps[64]; out vec4 o; void main() { o = stamps[0]; }'));
  gl.linkProgram(program);
  const stampsLocation = gl.getUniformLocation(program, 'stamps');
  const vao = gl.createVertexArray();
  gl.bindVertexArray(vao);
  gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, 0, 1]), gl.STATIC_DRAW);
  gl.enableVertexAttribArray(0);
  gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
  gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, gl.createBuffer());
  gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, new Uint32Array([0, 1, 2]), gl.STATIC_DRAW);
  gl.bindVertexArray(null);
  const texture = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, texture);
  gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, 1024, 1024);
  const framebuffer = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  // The composite's target and program: it reads the stamped texture, as the display pass reads a layer.
  const displayTexture = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, displayTexture);
  gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, 1024, 1024);
  gl.bindTexture(gl.TEXTURE_2D, null);
  const displayFramebuffer = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, displayFramebuffer);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, displayTexture, 0);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  const composite = gl.createProgram();
  gl.attachShader(composite, shader(gl.VERTEX_SHADER, '#version 300 es\\nin vec2 p; void main() { gl_Position = vec4(p, 0, 1); }'));
  gl.attachShader(composite, shader(gl.FRAGMENT_SHADER,
    '#version 300 es\\nprecision highp float; uniform sampler2D layer; out vec4 o; void main() { o = texelFetch(layer, ivec2(gl_FragCoord.xy), 0); }'));
  gl.linkProgram(composite);
  const multiDraw = gl.getExtension('WEBGL_multi_draw');
  const stamps = new Float32Array(256);
  const counts = new Int32Array([3]);
  const offsets = new Int32Array([0]);
  // The load: tiny triangles scattered over the canvas (the same program; positions only).
  const loadVao = gl.createVertexArray();
  if (loadTriangles) {
    const xy = new Float32Array(loadTriangles * 6);
    for (let i = 0; i < xy.length; i += 6) {
      const x = Math.random() * 2 - 1;
      const y = Math.random() * 2 - 1;
      xy.set([x, y, x + 0.004, y, x, y + 0.004], i);
    }
    gl.bindVertexArray(loadVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, xy, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
  }
  // One pass (10 calls): the stamps. Two passes (15 calls): then the composite into the display texture.
  const submit = (twoPasses) => {
    gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
    gl.viewport(0, 0, 16, 16);
    gl.useProgram(program);
    gl.bindVertexArray(vao);
    stamps[0] = Math.random();
    gl.uniform4fv(stampsLocation, stamps);
    multiDraw.multiDrawElementsWEBGL(gl.TRIANGLES, counts, 0, gl.UNSIGNED_INT, offsets, 0, 1);
    if (twoPasses) {
      gl.bindFramebuffer(gl.FRAMEBUFFER, displayFramebuffer);
      gl.useProgram(composite);
      gl.bindTexture(gl.TEXTURE_2D, texture);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
      gl.bindTexture(gl.TEXTURE_2D, null);
    }
    gl.bindVertexArray(null);
    gl.useProgram(null);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, canvas.width, canvas.height);
  };
  // Odd frames submit one pass, even frames two: each frame's first GL work is one of them.
  const first = [[], []];
  const repeated = [[], []];
  const median = (xs) => xs.slice().sort((a, b) => a - b)[xs.length >> 1];
  let frame = 0;
  const tick = () => {
    const two = frame % 2;
    let t = performance.now();
    submit(two === 1);
    first[two].push(performance.now() - t);
    t = performance.now();
    for (let i = 0; i < repeats; i++) submit(two === 1);
    repeated[two].push((performance.now() - t) / repeats);
    // Something to show, like an app's frame.
    gl.clearColor(0.2, 0.2, 0.2, 1);
    gl.clear(gl.COLOR_BUFFER_BIT);
    if (loadTriangles) {
      gl.useProgram(program);
      gl.bindVertexArray(loadVao);
      gl.drawArrays(gl.TRIANGLES, 0, loadTriangles * 3);
      gl.bindVertexArray(null);
    }
    if (++frame < frames) requestAnimationFrame(tick);
    else window.glFloor = {
      firstInFrameUs: median(first[0].slice(3)) * 1000,
      repeatedUs: median(repeated[0].slice(3)) * 1000,
      twoPassFirstInFrameUs: median(first[1].slice(3)) * 1000,
      twoPassRepeatedUs: median(repeated[1].slice(3)) * 1000,
      calls: 10,
      twoPassCalls: 15,
      frames: frames - 6,
    };
  };
  requestAnimationFrame(tick);
})`;
