/**
 * How coordinates are written to CSV. One precision per model, so that the freehand and the vector rows of
 * a file (and the data-size metric comparing them) use the same number of decimals: a step of about a
 * millionth of the model's bounding-box diagonal (2.4 m rock → 6 decimals, µm; a 1.9 m-unit… 1,940-unit
 * statue → 3 decimals).
 */
export function coordinateDecimals(modelDiagonal: number): number {
  if (!(modelDiagonal > 0) || !Number.isFinite(modelDiagonal)) return 6;
  return Math.min(12, Math.max(0, Math.ceil(-Math.log10(modelDiagonal * 1e-6))));
}

/** A number with fixed decimals, without trailing zeros ("1.250000" → "1.25", "-0.000" → "0"). */
export function formatNumber(value: number, decimals: number): string {
  let text = value.toFixed(decimals);
  if (text.includes('.')) text = text.replace(/\.?0+$/, '');
  return text === '-0' ? '0' : text;
}
