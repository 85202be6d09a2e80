import { describe, expect, it, vi } from 'vitest';
import { GPU_POLL_MS, GPU_WAIT_MAX_MS, GpuFence, gpuCaughtUp } from '../../src/scene/gpuFence';

const SIGNALED = 0x9119;
const UNSIGNALED = 0x9118;

/** The WebGL2 calls gpuCaughtUp makes, recorded: the fence signals after `pollsUntilSignaled` polls. */
function fakeGl(
  pollsUntilSignaled: number,
  options: { noFence?: boolean; lostAfterPolls?: number; staleAfterPolls?: number } = {},
) {
  const calls: string[] = [];
  let polls = 0;
  const fence = { fence: true };
  const gl = {
    SYNC_GPU_COMMANDS_COMPLETE: 0x9117,
    SYNC_STATUS: 0x9114,
    SIGNALED,
    fenceSync: vi.fn(() => {
      calls.push('fence');
      return options.noFence ? null : fence;
    }),
    flush: vi.fn(() => calls.push('flush')),
    getSyncParameter: vi.fn((sync: unknown) => {
      expect(sync).toBe(fence);
      polls++;
      calls.push('poll');
      // WebGL answers null for a sync object of a context that was lost and restored since.
      if (options.staleAfterPolls !== undefined && polls > options.staleAfterPolls) return null;
      return polls >= pollsUntilSignaled ? SIGNALED : UNSIGNALED;
    }),
    deleteSync: vi.fn((sync: unknown) => {
      expect(sync).toBe(fence);
      calls.push('delete');
    }),
    isContextLost: vi.fn(() => options.lostAfterPolls !== undefined && polls >= options.lostAfterPolls),
  };
  const nextFrame = vi.fn(async () => {
    calls.push('frame');
  });
  return { gl: gl as unknown as WebGL2RenderingContext, calls, nextFrame };
}

describe('gpuCaughtUp', () => {
  /** A timer poll, recorded. */
  const pollOf = (calls: string[]) =>
    vi.fn(async () => {
      calls.push('wait');
    });

  it('waits for a frame, then fences behind its render and asks between timer waits until the GPU signals it', async () => {
    const { gl, calls, nextFrame } = fakeGl(3);
    const poll = pollOf(calls);
    await gpuCaughtUp(gl, nextFrame, poll);
    // The fence comes after the frame: a slice must not be queued behind that frame's render.
    expect(calls).toEqual(['frame', 'fence', 'flush', 'poll', 'wait', 'poll', 'wait', 'poll', 'delete']);
    expect(nextFrame).toHaveBeenCalledTimes(1);
    expect(poll).toHaveBeenCalledTimes(2);
  });

  it('always lets one frame pass, and waits no timer when the fence has passed at the first ask', async () => {
    const { gl, calls, nextFrame } = fakeGl(1);
    const poll = pollOf(calls);
    await gpuCaughtUp(gl, nextFrame, poll);
    expect(calls).toEqual(['frame', 'fence', 'flush', 'poll', 'delete']);
    expect(poll).not.toHaveBeenCalled();
  });

  it('stops waiting when the context is lost (its fence will never signal)', async () => {
    const { gl, calls, nextFrame } = fakeGl(Number.POSITIVE_INFINITY, { lostAfterPolls: 2 });
    await gpuCaughtUp(gl, nextFrame, pollOf(calls));
    expect(calls.filter((c) => c === 'poll')).toHaveLength(2);
    // Nothing more is asked of a lost context (WebGL would ignore it): no delete.
    expect(calls.slice(-2)).toEqual(['poll', 'wait']);
    expect(calls).not.toContain('delete');
  });

  it('waits one frame when no fence can be made', async () => {
    const { gl, calls, nextFrame } = fakeGl(1, { noFence: true });
    await gpuCaughtUp(gl, nextFrame, pollOf(calls));
    expect(calls).toEqual(['frame', 'fence']);
  });

  it('gives up on a fence that never signals after its longest wait, and deletes it', async () => {
    vi.useFakeTimers({ toFake: ['performance'] });
    try {
      const { gl, calls, nextFrame } = fakeGl(Number.POSITIVE_INFINITY);
      const poll = vi.fn(async () => {
        calls.push('wait');
        vi.advanceTimersByTime(1000);
      });
      await gpuCaughtUp(gl, nextFrame, poll);
      expect(poll).toHaveBeenCalledTimes(GPU_WAIT_MAX_MS / 1000);
      expect(calls.at(-1)).toBe('delete');
    } finally {
      vi.useRealTimers();
    }
  });

  it('polls by a real timer by default, so the thread is free while the GPU works', async () => {
    vi.useFakeTimers({ toFake: ['setTimeout'] });
    try {
      const { gl, calls, nextFrame } = fakeGl(2);
      let done = false;
      const waiting = gpuCaughtUp(gl, nextFrame).then(() => {
        done = true;
      });
      await vi.advanceTimersByTimeAsync(GPU_POLL_MS - 1);
      expect(done).toBe(false);
      await vi.advanceTimersByTimeAsync(1);
      await waiting;
      expect(calls).toEqual(['frame', 'fence', 'flush', 'poll', 'poll', 'delete']);
    } finally {
      vi.useRealTimers();
    }
  });
});

describe('GpuFence', () => {
  it('is issued and flushed at once, reads its status without blocking, and is deleted once passed', () => {
    const { gl, calls } = fakeGl(3);
    const fence = new GpuFence(gl);
    expect(calls).toEqual(['fence', 'flush']);
    expect(fence.signaled).toBe(false);
    expect(fence.signaled).toBe(false);
    expect(fence.signaled).toBe(true);
    // Passed for good: no more queries, deleted once.
    expect(fence.signaled).toBe(true);
    expect(calls).toEqual(['fence', 'flush', 'poll', 'poll', 'poll', 'delete']);
  });

  it('counts as passed once its context was lost and restored (WebGL answers null), and is not deleted then', () => {
    const { gl, calls } = fakeGl(Number.POSITIVE_INFINITY, { staleAfterPolls: 1 });
    const fence = new GpuFence(gl);
    expect(fence.signaled).toBe(false);
    expect(fence.signaled).toBe(true);
    fence.dispose();
    expect(calls).toEqual(['fence', 'flush', 'poll', 'poll']);
  });

  it('counts as passed when the context is lost, or when no fence could be made', () => {
    const lost = fakeGl(Number.POSITIVE_INFINITY, { lostAfterPolls: 1 });
    const fence = new GpuFence(lost.gl);
    expect(fence.signaled).toBe(false);
    expect(fence.signaled).toBe(true);
    expect(new GpuFence(fakeGl(1, { noFence: true }).gl).signaled).toBe(true);
  });

  it('counts as passed after its longest wait, so that a driver that never signals holds nothing back', () => {
    vi.useFakeTimers({ toFake: ['performance'] });
    try {
      const { gl } = fakeGl(Number.POSITIVE_INFINITY);
      const fence = new GpuFence(gl);
      expect(fence.signaled).toBe(false);
      vi.advanceTimersByTime(GPU_WAIT_MAX_MS + 1);
      expect(fence.signaled).toBe(true);
    } finally {
      vi.useRealTimers();
    }
  });
});
