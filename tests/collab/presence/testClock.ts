/**
 * A test's own clock and timers for the publisher (its `clock` and `schedule` options): time moves only when the
 * test says, and a timer runs when the clock passes its time, so rates are tested without sleeping.
 */
export interface TestClock {
  readonly now: () => number;
  readonly schedule: (tick: () => void, delayMs: number) => () => void;
  /** Moves the clock on by `ms`, runs the timers that came due, and returns the time. */
  advance(ms: number): number;
  /** Timers waiting. */
  readonly pending: () => number;
}

export function testClock(): TestClock {
  let now = 0;
  const timers = new Set<{ at: number; tick: () => void }>();
  return {
    now: () => now,
    schedule: (tick, delayMs) => {
      const timer = { at: now + delayMs, tick };
      timers.add(timer);
      return () => timers.delete(timer);
    },
    advance(ms) {
      now += ms;
      for (const timer of [...timers].sort((a, b) => a.at - b.at)) {
        if (timer.at > now) break;
        timers.delete(timer);
        timer.tick();
      }
      return now;
    },
    pending: () => timers.size,
  };
}
