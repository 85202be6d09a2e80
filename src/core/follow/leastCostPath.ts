/**
 * The least-cost path through a corridor (corridor.ts): one node per station, moving at most `maxStep` lanes
 * per station, so the path runs along the guide and never turns back (a trace drawn as one stroke does not).
 * That makes the graph a DAG and the search a dynamic programme: O(nodes), exact, no heap — Dijkstra's
 * answer for this graph at a fraction of its cost. Edge cost: the mean node cost over the edge's world
 * length, so a detour costs what it crosses.
 */
import type { Corridor } from './corridor';

export interface LanePath {
  /** The chosen lane at each station. */
  lanes: Int32Array;
  /** Mean cost per unit length along it. */
  meanCost: number;
}

/**
 * @param cost per node (corridor order), Infinity where not allowed.
 * @param pinned start and end on the centre lane (a span between two keys); otherwise either end is free.
 * @param maxStep lanes the path may move sideways from one station to the next.
 * @returns null when no path crosses the corridor (every lane blocked at some station).
 */
export function leastCostPath(c: Corridor, cost: Float64Array, pinned: boolean, maxStep = 1): LanePath | null {
  const { stations, lanes, positions: p } = c;
  const n = stations * lanes;
  const total = new Float64Array(n).fill(Infinity);
  const from = new Int8Array(n);
  for (let j = 0; j < lanes; j++) if (!pinned || j === c.centre) total[j] = cost[j] < Infinity ? 0 : Infinity;
  for (let i = 1; i < stations; i++) {
    for (let j = 0; j < lanes; j++) {
      const k = i * lanes + j;
      const ck = cost[k];
      if (!(ck < Infinity)) continue;
      let best = Infinity;
      let bestStep = 0;
      for (let step = -maxStep; step <= maxStep; step++) {
        const jj = j + step;
        if (jj < 0 || jj >= lanes) continue;
        const q = k - lanes + step;
        const before = total[q];
        if (!(before < Infinity)) continue;
        const length = Math.hypot(p[k * 3] - p[q * 3], p[k * 3 + 1] - p[q * 3 + 1], p[k * 3 + 2] - p[q * 3 + 2]);
        const value = before + 0.5 * (ck + cost[q]) * length;
        if (value < best) {
          best = value;
          bestStep = step;
        }
      }
      total[k] = best;
      from[k] = bestStep;
    }
  }
  const last = (stations - 1) * lanes;
  let end = -1;
  for (let j = 0; j < lanes; j++) {
    if (pinned && j !== c.centre) continue;
    if (total[last + j] < Infinity && (end < 0 || total[last + j] < total[last + end])) end = j;
  }
  if (end < 0) return null;
  const out = new Int32Array(stations);
  let j = end;
  let length = 0;
  for (let i = stations - 1; i >= 0; i--) {
    out[i] = j;
    if (i > 0) {
      const k = i * lanes + j;
      const q = k - lanes + from[k];
      length += Math.hypot(p[k * 3] - p[q * 3], p[k * 3 + 1] - p[q * 3 + 1], p[k * 3 + 2] - p[q * 3 + 2]);
      j += from[k];
    }
  }
  return { lanes: out, meanCost: length > 0 ? total[last + end] / length : cost[out[0]] };
}
