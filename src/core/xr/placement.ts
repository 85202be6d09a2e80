/**
 * Where a model appears when an immersive session starts. A model up to {@link LIFE_SIZE_LIMIT_M} across is
 * shown at 1:1 (unit-less OBJ/PLY files are read as metres); a larger one is scaled down to a
 * {@link SCALED_EXTENT_M} largest extent (the 323 m Mars terrain: about 1:215). Its centre is placed
 * {@link PLACEMENT_DISTANCE_M} in front of the head, at head height minus a little so the user looks slightly
 * down at it, facing the user (rotation about the vertical only: the model stays upright).
 */
export const LIFE_SIZE_LIMIT_M = 2;
/**
 * Relief and rounding make a nominal 2 m scan a little larger (the built-in rock, the size of the paper's study
 * model, measures 2.016 m): up to this factor over the limit it still shows life size.
 */
export const LIFE_SIZE_TOLERANCE = 1.025;
export const SCALED_EXTENT_M = 1.5;
export const PLACEMENT_DISTANCE_M = 1.2;
export const PLACEMENT_DROP_M = 0.15;

export interface Placement {
  /** World position of the model's bounding-box centre (metres, XR reference space). */
  position: [number, number, number];
  /** Rotation about the world vertical (+Y), radians. */
  yaw: number;
  /** World units (metres) per model unit. */
  scale: number;
}

/** World metres per model unit: 1 up to 2 m largest extent (in model units read as metres), else 1.5 m / extent. */
export function placementScale(size: readonly [number, number, number]): number {
  const extent = Math.max(size[0], size[1], size[2]);
  if (!(extent > 0) || !Number.isFinite(extent)) return 1;
  return extent <= LIFE_SIZE_LIMIT_M * LIFE_SIZE_TOLERANCE ? 1 : SCALED_EXTENT_M / extent;
}

/**
 * The placement in front of a head at `head` looking along `forward` (world; only its horizontal part
 * counts, a head looking straight down faces −Z).
 */
export function initialPlacement(
  size: readonly [number, number, number],
  head: readonly [number, number, number],
  forward: readonly [number, number, number],
): Placement {
  let fx = forward[0];
  let fz = forward[2];
  const horizontal = Math.hypot(fx, fz);
  if (horizontal < 1e-6) {
    fx = 0;
    fz = -1;
  } else {
    fx /= horizontal;
    fz /= horizontal;
  }
  return {
    position: [head[0] + fx * PLACEMENT_DISTANCE_M, head[1] - PLACEMENT_DROP_M, head[2] + fz * PLACEMENT_DISTANCE_M],
    // The model's front (+Z, as the desktop view shows it) turns towards the user.
    yaw: Math.atan2(-fx, -fz),
    scale: placementScale(size),
  };
}

/** "1 : N" for a world-per-model scale: "1 : 1", "1 : 215", "2 : 1" for enlargements. */
export function formatScaleRatio(worldPerModel: number): string {
  if (!(worldPerModel > 0) || !Number.isFinite(worldPerModel)) return '—';
  if (worldPerModel >= 1) return `${roundRatio(worldPerModel)} : 1`;
  return `1 : ${roundRatio(1 / worldPerModel)}`;
}

function roundRatio(r: number): string {
  if (r >= 10) return Math.round(r).toLocaleString('en-US');
  return (Math.round(r * 100) / 100).toString();
}
