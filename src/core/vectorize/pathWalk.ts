/**
 * Stage (b): path walking (the paper, after VTracer, Sanford 2020): walk along the polyline and merge
 * consecutive segments while their directions agree with the direction of the run being merged within
 * `maxAngleRad`. What remains are the points where the path really turns: the candidates for key points.
 * A short wiggle (hand tremor) shorter than `minRunLength` does not end a run: it is tested against the
 * run's overall direction, not the previous segment's, so noise does not chop straight runs into pieces.
 *
 * @returns indices (into the polyline) of the kept vertices, first and last included (closed: the first
 * only, the loop returns to it).
 */
export function pathWalk(points: Float64Array, closed: boolean, maxAngleRad: number, minRunLength: number): Int32Array {
  const n = points.length / 3;
  if (n <= 2) return Int32Array.from({ length: n }, (_, i) => i);
  const cosMax = Math.cos(maxAngleRad);
  const kept: number[] = [0];
  let start = 0;
  for (let i = 1; i < n; i++) {
    // Direction of the run start → i against the run start → i + 1: does adding the next point bend the run?
    const next = i + 1 < n ? i + 1 : closed ? 0 : -1;
    if (next < 0) break;
    const ax = points[i * 3] - points[start * 3];
    const ay = points[i * 3 + 1] - points[start * 3 + 1];
    const az = points[i * 3 + 2] - points[start * 3 + 2];
    const bx = points[next * 3] - points[i * 3];
    const by = points[next * 3 + 1] - points[i * 3 + 1];
    const bz = points[next * 3 + 2] - points[i * 3 + 2];
    const la = Math.sqrt(ax * ax + ay * ay + az * az);
    const lb = Math.sqrt(bx * bx + by * by + bz * bz);
    if (la < minRunLength || lb === 0) continue;
    const cos = (ax * bx + ay * by + az * bz) / (la * lb);
    if (cos < cosMax) {
      kept.push(i);
      start = i;
    }
  }
  if (!closed && kept[kept.length - 1] !== n - 1) kept.push(n - 1);
  return Int32Array.from(kept);
}
