/**
 * The Compass-style vertex-path baseline (core/follow/vertexPathBaseline.ts) on tiny grids where the answer is
 * known: the seam of two charts is welded, the path takes the cheap detour and costs what an exhaustive
 * search says, a blocked column stops it, and the one-ring gradient of a linear colour is exact.
 */
import { describe, expect, it } from 'vitest';
import {
  nearestVertex,
  normalizeRobust,
  VERTEX_COST_FLOOR,
  type VertexGraph,
  vertexColourGradient,
  vertexGraph,
  vertexLeastCostPath,
  vertexPathPoints,
} from '../../../src/core/follow/vertexPathBaseline';

const COLUMNS = 7;
const ROWS = 5;

/**
 * A COLUMNS × ROWS grid of unit cells in the xy plane, laid as two charts (columns 0–3 and 3–6) that each
 * have their own copy of column 3, as a UV atlas lays a seam. `place` maps grid (i, j) to xyz.
 */
function twoChartGrid(place: (i: number, j: number) => [number, number, number] = (i, j) => [i, j, 0]) {
  const positions: number[] = [];
  const index: number[] = [];
  for (const [first, last] of [
    [0, 3],
    [3, COLUMNS - 1],
  ]) {
    const base = positions.length / 3;
    const width = last - first + 1;
    for (let j = 0; j < ROWS; j++) for (let i = first; i <= last; i++) positions.push(...place(i, j));
    for (let j = 0; j < ROWS - 1; j++)
      for (let i = 0; i < width - 1; i++) {
        const a = base + j * width + i;
        const c = a + width;
        if ((i + j) % 2 === 0) index.push(a, a + 1, c + 1, a, c + 1, c);
        else index.push(a, a + 1, c, a + 1, c + 1, c);
      }
  }
  return { positions: Float32Array.from(positions), index: Uint32Array.from(index) };
}

function vertexAt(graph: VertexGraph, i: number, j: number): number {
  return nearestVertex(graph, i, j, 0);
}

/** Exhaustive shortest path cost (Bellman–Ford over every edge until nothing changes), for comparison. */
function bruteForceCost(graph: VertexGraph, cost: Float64Array, from: number, to: number): number {
  const n = graph.positions.length / 3;
  const p = graph.positions;
  const total = new Float64Array(n).fill(Infinity);
  total[from] = 0;
  for (let changed = true; changed; ) {
    changed = false;
    for (let a = 0; a < n; a++) {
      if (!(total[a] < Infinity) || !(cost[a] < Infinity)) continue;
      for (let k = graph.offsets[a]; k < graph.offsets[a + 1]; k++) {
        const b = graph.neighbours[k];
        if (!(cost[b] < Infinity)) continue;
        const length = Math.hypot(p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]);
        const value = total[a] + (0.5 * (cost[a] + cost[b]) + VERTEX_COST_FLOOR) * length;
        if (value < total[b] - 1e-12) {
          total[b] = value;
          changed = true;
        }
      }
    }
  }
  return total[to];
}

describe('vertexGraph', () => {
  it('welds the duplicated seam column, so the two charts form one connected grid', () => {
    const { positions, index } = twoChartGrid();
    expect(positions.length / 3).toBe((4 + 4) * ROWS);
    const graph = vertexGraph(positions, index);
    expect(graph.positions.length / 3).toBe(COLUMNS * ROWS);
    // Both copies of a seam vertex map to one welded vertex.
    const seam = [...graph.weldedOf].filter((w) => graph.positions[w * 3] === 3);
    expect(seam.length).toBe(2 * ROWS);
    expect(new Set(seam).size).toBe(ROWS);
    // A seam vertex in the middle has neighbours in both charts: left, right, up, down and two diagonals.
    const middle = vertexAt(graph, 3, 2);
    const around = [...graph.neighbours.subarray(graph.offsets[middle], graph.offsets[middle + 1])];
    expect(around.length).toBe(6);
    expect(around).toContain(vertexAt(graph, 2, 2));
    expect(around).toContain(vertexAt(graph, 4, 2));
    // Every undirected edge once in each direction: the rows, the columns and one diagonal per cell.
    const edges = (COLUMNS - 1) * ROWS + COLUMNS * (ROWS - 1) + (COLUMNS - 1) * (ROWS - 1);
    expect(graph.neighbours.length).toBe(2 * edges);
  });
});

describe('vertexLeastCostPath', () => {
  // The direct row y = 0 is dear (cost 1); the U up column 0, along row 3 and down column 6 is free.
  const { positions, index } = twoChartGrid();
  const graph = vertexGraph(positions, index);
  const cheap = (x: number, y: number) => (x === 0 || x === COLUMNS - 1 ? y <= 3 : y === 3);
  const cost = new Float64Array(COLUMNS * ROWS);
  for (let v = 0; v < cost.length; v++) cost[v] = cheap(graph.positions[3 * v], graph.positions[3 * v + 1]) ? 0 : 1;

  it('takes the cheap detour between the two ends, at the exhaustive search’s cost', () => {
    const from = vertexAt(graph, 0, 0);
    const to = vertexAt(graph, COLUMNS - 1, 0);
    const path = vertexLeastCostPath(graph, cost, from, to);
    expect(path).not.toBeNull();
    if (!path) return;
    expect(path.vertices[0]).toBe(from);
    expect(path.vertices[path.vertices.length - 1]).toBe(to);
    for (const v of path.vertices) expect(cost[v], `vertex ${v}`).toBe(0);
    expect(path.cost).toBeCloseTo(bruteForceCost(graph, cost, from, to), 12);
    // The U is 12 long (3 + 6 + 3) and free but for the floor; diagonals at its corners may cut it shorter.
    expect(path.cost).toBeLessThanOrEqual(12 * VERTEX_COST_FLOOR + 1e-12);
    expect(path.cost).toBeGreaterThan(10 * VERTEX_COST_FLOOR);
    // Consecutive path vertices are graph edges.
    for (let k = 1; k < path.vertices.length; k++) {
      const a = path.vertices[k - 1];
      expect([...graph.neighbours.subarray(graph.offsets[a], graph.offsets[a + 1])]).toContain(path.vertices[k]);
    }
    const points = vertexPathPoints(graph, path.vertices);
    expect(Array.from(points.subarray(0, 3))).toEqual([0, 0, 0]);
    expect(Array.from(points.subarray(points.length - 3))).toEqual([COLUMNS - 1, 0, 0]);
  });

  it('goes straight where the cost is flat (the floor makes length count)', () => {
    const flat = new Float64Array(COLUMNS * ROWS).fill(0.3);
    const path = vertexLeastCostPath(graph, flat, vertexAt(graph, 0, 2), vertexAt(graph, COLUMNS - 1, 2));
    expect(path?.vertices.length).toBe(COLUMNS);
    expect(path?.cost).toBeCloseTo((0.3 + VERTEX_COST_FLOOR) * (COLUMNS - 1), 12);
  });

  it('finds no path across a blocked column', () => {
    const blocked = cost.slice();
    for (let v = 0; v < blocked.length; v++) if (graph.positions[3 * v] === 3) blocked[v] = Infinity;
    expect(vertexLeastCostPath(graph, blocked, vertexAt(graph, 0, 0), vertexAt(graph, COLUMNS - 1, 0))).toBeNull();
    expect(vertexLeastCostPath(graph, blocked, vertexAt(graph, 0, 0), vertexAt(graph, 2, 4))).not.toBeNull();
  });
});

describe('vertexColourGradient', () => {
  it('is exact for a linear colour over a flat grid, tilted in space', () => {
    // The grid on a tilted plane: unit steps along u = (1, 0, 0) and w = (0, 0.6, 0.8).
    const { positions, index } = twoChartGrid((i, j) => [i, 0.6 * j, 0.8 * j]);
    const graph = vertexGraph(positions, index);
    const n = graph.positions.length / 3;
    const colours = new Float64Array(n * 3);
    for (let v = 0; v < n; v++) {
      const i = graph.positions[3 * v];
      const j = graph.positions[3 * v + 2] / 0.8;
      colours.set([0.1 * i, 0.2 * j, 0.05 * (i + j)], 3 * v);
    }
    colours.fill(Number.NaN, 0, 3); // one vertex without colour
    const gradient = vertexColourGradient(graph, colours);
    const expected = Math.sqrt(0.1 ** 2 + 0.2 ** 2 + 2 * 0.05 ** 2);
    expect(gradient[0]).toBeNaN();
    for (let v = 1; v < n; v++) expect(gradient[v], `vertex ${v}`).toBeCloseTo(expected, 6);
  });
});

describe('normalizeRobust', () => {
  it('maps the 5–95 % range to 0..1, clamps outside and makes NaN neutral', () => {
    // 0 … 100 and one NaN: the 5th and 95th percentiles of the 101 finite values are 5 and 95.
    const values = new Float64Array(102);
    for (let k = 0; k <= 100; k++) values[k] = k;
    values[101] = Number.NaN;
    const range = normalizeRobust(values);
    expect(range).toBe(95 - 5);
    expect(values[0]).toBe(0);
    expect(values[5]).toBe(0);
    expect(values[40]).toBeCloseTo(35 / 90, 12);
    expect(values[95]).toBe(1);
    expect(values[100]).toBe(1);
    expect(values[101]).toBe(0.5);
  });
});
