import { phaseTimes } from '../core/perf/phaseTimes';

/**
 * The part of three's WebGLProgram its first use reads: `getUniforms`/`getAttributes` query the link status, the
 * logs and the uniform and attribute locations once, each a round trip to the GPU process that waits behind every
 * command queued before it.
 */
export interface ThreeProgram {
  isReady(): boolean;
  getUniforms(): unknown;
  getAttributes(): unknown;
}

/**
 * Runs three's first-use queries of `program` now instead of in the frame that first draws with it. Call when the
 * GPU is idle (a GpuIdleProbe says so): then they answer at once; after a 1 M-triangle frame under software GL each
 * waits 0.3–0.6 s.
 */
export function finishFirstUse(program: ThreeProgram | null | undefined): void {
  if (!program) return;
  const started = phaseTimes.start('firstUse');
  program.getUniforms();
  program.getAttributes();
  phaseTimes.end('firstUse', started);
}
