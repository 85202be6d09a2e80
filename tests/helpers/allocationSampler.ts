/**
 * Allocation sampling for per-frame paths: V8's sampling heap profiler (through node:inspector, including objects
 * that minor and major collections freed) records the size of each sampled allocation and the stack it came from.
 * {@link objectSamples} counts samples with one of our functions (files matching `ours`) on the stack. One object per
 * frame (a Vector3, an array, a closure, an iterator) gives thousands of samples over a run.
 *
 * Not counted: boxed numbers (HeapNumbers, told apart by their size, calibrated first). The JIT boxes a double when
 * it crosses a call it did not inline, e.g. a three.js `dot()` result; whether it inlines depends on its heuristics
 * from run to run (0–4 boxes per frame), so no source change removes them for good. Also allowed by callers: a few
 * dozen one-off samples of any size while the JIT re-optimizes. Heap-growth counters are not used: too noisy.
 */
import { Session } from 'node:inspector';

interface ProfileNode {
  id: number;
  callFrame: { functionName: string; url: string };
  children: ProfileNode[];
}

interface Profile {
  head: ProfileNode;
  samples: { size: number; nodeId: number }[];
}

function post<T>(session: Session, method: string, params: object = {}): Promise<T> {
  return new Promise((resolve, reject) =>
    session.post(method, params, (error, result) => (error ? reject(error) : resolve(result as T))),
  );
}

async function sample(frame: (i: number) => void, frames: number): Promise<Profile> {
  for (let i = 0; i < frames; i++) frame(i); // warm-up: JIT and inline caches settle
  const session = new Session();
  session.connect();
  try {
    await post(session, 'HeapProfiler.enable');
    await post(session, 'HeapProfiler.startSampling', {
      samplingInterval: 64,
      includeObjectsCollectedByMajorGC: true,
      includeObjectsCollectedByMinorGC: true,
    });
    for (let i = 0; i < frames; i++) frame(i);
    return (await post<{ profile: Profile }>(session, 'HeapProfiler.stopSampling')).profile;
  } finally {
    session.disconnect();
  }
}

/** The sampled size of one boxed number on this V8 (it depends on pointer compression). */
async function boxedNumberSize(): Promise<number> {
  const holder: { x: unknown } = { x: 'tagged' };
  const profile = await sample((i) => {
    holder.x = i * 0.5;
  }, 5000);
  const counts = new Map<number, number>();
  for (const s of profile.samples) counts.set(s.size, (counts.get(s.size) ?? 0) + 1);
  return [...counts].sort((a, b) => b[1] - a[1])[0][0];
}

/** Samples of anything but boxed numbers allocated with our code on the stack. */
export async function objectSamples(frame: (i: number) => void, frames: number, ourFiles: RegExp): Promise<number> {
  const box = await boxedNumberSize();
  const profile = await sample(frame, frames);
  const ours = new Set<number>();
  const mark = (node: ProfileNode, inOurs: boolean) => {
    const here = inOurs || ourFiles.test(node.callFrame.url);
    if (here) ours.add(node.id);
    for (const child of node.children) mark(child, here);
  };
  mark(profile.head, false);
  let count = 0;
  for (const s of profile.samples) if (ours.has(s.nodeId) && s.size !== box) count++;
  return count;
}
