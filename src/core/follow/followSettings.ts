/**
 * The settings of feature following, stored on a followed curve (smoothing `follow`) so that its spans can be
 * followed again when a key moves. The cost is a weighted mix of measures; each is normalized over the
 * corridor (robust 5–95 % range) before mixing, so the weights compare like with like.
 */

/**
 * - darkness: dark lines (fault traces, fractures, shadowed joints) are cheap.
 * - lightness: light lines (veins, calcite fill) are cheap.
 * - similarity: colours like the one under the guide's ends are cheap (a vein of one mineral).
 * - gradient: strong colour change is cheap: the contact between two layers.
 * - valley / ridge: concave / convex creases of the surface itself (curvature): for untextured scans.
 */
export type FollowMeasure = 'darkness' | 'lightness' | 'similarity' | 'gradient' | 'valley' | 'ridge';
export const FOLLOW_MEASURES: readonly FollowMeasure[] = [
  'darkness',
  'lightness',
  'similarity',
  'gradient',
  'valley',
  'ridge',
];
/** The measures that read the model's colour (the others read its shape). */
export const COLOUR_MEASURES: readonly FollowMeasure[] = ['darkness', 'lightness', 'similarity', 'gradient'];

export type FollowMeasures = Readonly<Partial<Record<FollowMeasure, number>>>;

export interface FollowSettings {
  /** Weights (> 0) of the measures in the mix; at least one. */
  readonly measures: FollowMeasures;
  /**
   * Half-width of the corridor searched on each side of the guide, a fraction of the model diagonal D, or
   * null for the default: 2 % of D or 3 cm in the world at the display scale, whichever is larger.
   */
  readonly corridor: number | null;
}

export const DEFAULT_FOLLOW: FollowSettings = Object.freeze({
  measures: Object.freeze({ darkness: 1 }),
  corridor: null,
});

/** The default corridor half-width as a fraction of D (see {@link FollowSettings.corridor}). */
export const DEFAULT_CORRIDOR_FRACTION = 0.02;
/** The default corridor's floor in the world (metres), so a small model seen large still gets a usable corridor. */
export const DEFAULT_CORRIDOR_WORLD_M = 0.03;
/** A corridor wider than this fraction of D is refused: the search would cover the model, not a trace. */
export const MAX_CORRIDOR_FRACTION = 0.25;

export class FollowSettingsError extends Error {
  override name = 'FollowSettingsError';
}

/**
 * The corridor half-width in model units.
 * @param worldPerModelUnit metres in the world per model unit at the current display scale (1 in the CLI).
 */
export function corridorHalfWidth(settings: FollowSettings, modelDiagonal: number, worldPerModelUnit = 1): number {
  if (settings.corridor !== null) return settings.corridor * modelDiagonal;
  const floor = worldPerModelUnit > 0 ? DEFAULT_CORRIDOR_WORLD_M / worldPerModelUnit : 0;
  return Math.min(Math.max(DEFAULT_CORRIDOR_FRACTION * modelDiagonal, floor), MAX_CORRIDOR_FRACTION * modelDiagonal);
}

/** "darkness" or "darkness:0.7,gradient:0.3" → weights; throws a {@link FollowSettingsError} naming the bad part. */
export function parseFollowMeasures(text: string): FollowMeasures {
  const out: Partial<Record<FollowMeasure, number>> = {};
  const parts = text
    .split(',')
    .map((p) => p.trim())
    .filter((p) => p !== '');
  if (parts.length === 0) throw new FollowSettingsError(`follow: name a measure (${FOLLOW_MEASURES.join(', ')})`);
  for (const part of parts) {
    const [name, weightText, ...rest] = part.split(':').map((p) => p.trim());
    if (!FOLLOW_MEASURES.includes(name as FollowMeasure))
      throw new FollowSettingsError(`follow: unknown measure "${name}" (use ${FOLLOW_MEASURES.join(', ')})`);
    const weight = weightText === undefined ? 1 : Number(weightText);
    if (rest.length > 0 || !Number.isFinite(weight) || weight <= 0)
      throw new FollowSettingsError(`follow: the weight of ${name} must be a number > 0 (got "${part}")`);
    if (name in out) throw new FollowSettingsError(`follow: ${name} is named twice`);
    out[name as FollowMeasure] = weight;
  }
  return out;
}

/** The inverse of {@link parseFollowMeasures}: "darkness" for a single weight-1 measure, else "name:w,…". */
export function formatFollowMeasures(measures: FollowMeasures): string {
  const entries = FOLLOW_MEASURES.filter((m) => measures[m] !== undefined).map(
    (m) => [m, measures[m] as number] as const,
  );
  if (entries.length === 1 && entries[0][1] === 1) return entries[0][0];
  return entries.map(([m, w]) => `${m}:${Number(w.toPrecision(4))}`).join(',');
}

/** Checks settings from anywhere (a saved document, a worker message); throws naming the bad field. */
export function checkFollowSettings(value: unknown, where = 'follow'): FollowSettings {
  if (typeof value !== 'object' || value === null) throw new FollowSettingsError(`${where}: must be an object`);
  const { measures, corridor } = value as Record<string, unknown>;
  if (typeof measures !== 'object' || measures === null || Array.isArray(measures))
    throw new FollowSettingsError(`${where}.measures: must be an object of weights`);
  const out: Partial<Record<FollowMeasure, number>> = {};
  for (const [name, weight] of Object.entries(measures)) {
    if (!FOLLOW_MEASURES.includes(name as FollowMeasure))
      throw new FollowSettingsError(`${where}.measures: unknown measure "${name}"`);
    if (typeof weight !== 'number' || !Number.isFinite(weight) || weight <= 0)
      throw new FollowSettingsError(`${where}.measures.${name}: must be a number > 0`);
    out[name as FollowMeasure] = weight;
  }
  if (Object.keys(out).length === 0) throw new FollowSettingsError(`${where}.measures: name at least one measure`);
  if (
    corridor !== null &&
    (typeof corridor !== 'number' || !Number.isFinite(corridor) || corridor <= 0 || corridor > MAX_CORRIDOR_FRACTION)
  )
    throw new FollowSettingsError(
      `${where}.corridor: must be null or a fraction of D in (0, ${MAX_CORRIDOR_FRACTION}]`,
    );
  return { measures: out, corridor: corridor as number | null };
}

/** Whether any measure of `measures` reads the model's colour. */
export function needsColour(measures: FollowMeasures): boolean {
  return COLOUR_MEASURES.some((m) => measures[m] !== undefined);
}
