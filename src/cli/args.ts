import { parseArgs } from 'node:util';
import {
  DEFAULT_FOLLOW,
  type FollowSettings,
  FollowSettingsError,
  MAX_CORRIDOR_FRACTION,
  parseFollowMeasures,
} from '../core/follow/followSettings';
import type { OrientationAxes, Vec3 } from '../core/orientation/planeFit';
import {
  CATMULL_ROM_KINDS,
  type CatmullRomKind,
  SMOOTHINGS,
  type Smoothing,
  type VectorizeSettings,
} from '../core/vectorize/options';
import { UsageError } from './errors';

export interface VectorizeArgs {
  model: string;
  input: string;
  output: string;
  /** Only the settings given on the command line; the vectorizer fills in its defaults. */
  settings: Partial<VectorizeSettings>;
  /** `--follow` (and `--corridor`): follow the visible feature near each stroke; null to vectorize as drawn. */
  follow: FollowSettings | null;
  /** `--up` and `--north` in model space (north made orthogonal to up), or null for the model's own. */
  orientationAxes: OrientationAxes | null;
}

export interface MetricsArgs {
  freehand: string;
  vector: string;
  model: string | null;
  json: boolean;
  /** `--up` and `--north` (see {@link VectorizeArgs.orientationAxes}); absent or null for the model's own. */
  orientationAxes?: OrientationAxes | null;
}

type Flags = Record<string, { type: 'string' | 'boolean'; short?: string }>;

/** `--help` of a command: true when asked (then nothing else is checked). */
export function wantsHelp(args: string[]): boolean {
  return args.includes('--help') || args.includes('-h');
}

export function parseVectorizeArgs(args: string[]): VectorizeArgs {
  const values = parseFlags('vectorize', args, {
    model: { type: 'string' },
    in: { type: 'string' },
    out: { type: 'string' },
    tolerance: { type: 'string' },
    smoothing: { type: 'string' },
    samples: { type: 'string' },
    'catmull-rom': { type: 'string' },
    follow: { type: 'string' },
    corridor: { type: 'string' },
    ...AXES_FLAGS,
  });
  const settings: Partial<VectorizeSettings> = {};
  const text = (flag: string) => (typeof values[flag] === 'string' ? (values[flag] as string) : undefined);
  const tolerance = text('tolerance');
  if (tolerance !== undefined) {
    const t = numberFlag('vectorize', 'tolerance', tolerance);
    if (!(t > 0 && t < 1)) {
      throw new UsageError(
        `--tolerance must be a fraction of the diagonal between 0 and 1 (e.g. 0.003), not ${tolerance}`,
        'vectorize',
      );
    }
    settings.tolerance = t;
  }
  const smoothing = text('smoothing');
  if (smoothing !== undefined) settings.smoothing = choiceFlag('smoothing', smoothing, SMOOTHINGS) as Smoothing;
  const catmullRom = text('catmull-rom');
  if (catmullRom !== undefined) {
    settings.catmullRomKind = choiceFlag('catmull-rom', catmullRom, CATMULL_ROM_KINDS) as CatmullRomKind;
  }
  const samples = text('samples');
  if (samples !== undefined) {
    const n = numberFlag('vectorize', 'samples', samples);
    if (!Number.isInteger(n) || n < 0 || n > 100) {
      throw new UsageError(`--samples must be a whole number from 0 to 100, not ${samples}`, 'vectorize');
    }
    settings.samplesPerSpan = n;
  }
  return {
    model: required('vectorize', values, 'model'),
    input: required('vectorize', values, 'in'),
    output: required('vectorize', values, 'out'),
    settings,
    follow: followFlags(text('follow'), text('corridor')),
    orientationAxes: axesFlags('vectorize', values),
  };
}

export function parseMetricsArgs(args: string[]): MetricsArgs {
  const values = parseFlags('metrics', args, {
    freehand: { type: 'string' },
    vector: { type: 'string' },
    model: { type: 'string' },
    json: { type: 'boolean' },
    ...AXES_FLAGS,
  });
  return {
    freehand: required('metrics', values, 'freehand'),
    vector: required('metrics', values, 'vector'),
    model: typeof values.model === 'string' ? values.model : null,
    json: values.json === true,
    orientationAxes: axesFlags('metrics', values),
  };
}

const AXES_FLAGS: Flags = { up: { type: 'string' }, north: { type: 'string' } };

/** `--follow darkness:0.7,gradient:0.3` and `--corridor 0.03` as follow settings; null without --follow. */
function followFlags(follow: string | undefined, corridor: string | undefined): FollowSettings | null {
  if (follow === undefined) {
    if (corridor !== undefined)
      throw new UsageError('--corridor is the corridor of --follow: give --follow too', 'vectorize');
    return null;
  }
  let measures: FollowSettings['measures'];
  try {
    measures = parseFollowMeasures(follow);
  } catch (error) {
    // Its messages start "follow: …": the flag's name.
    if (error instanceof FollowSettingsError) throw new UsageError(`--${error.message}`, 'vectorize');
    throw error;
  }
  if (corridor === undefined) return { measures, corridor: DEFAULT_FOLLOW.corridor };
  const half = numberFlag('vectorize', 'corridor', corridor);
  if (!(half > 0 && half <= MAX_CORRIDOR_FRACTION)) {
    throw new UsageError(
      `--corridor must be a half-width as a fraction of the diagonal, above 0 and at most ${MAX_CORRIDOR_FRACTION} (e.g. 0.02), not ${corridor}`,
      'vectorize',
    );
  }
  return { measures, corridor: half };
}

/**
 * Below this angle (degrees) between north and up, north is refused: what is left of it once made horizontal
 * is mostly rounding, so the dip direction would be arbitrary.
 */
const MIN_NORTH_TO_UP_DEG = 1;

/**
 * `--up x,y,z --north x,y,z`: unit up, and north made horizontal (Gram–Schmidt against up) and unit, so that
 * what is printed and reported is the frame the dip directions are measured in. Both or neither.
 */
function axesFlags(command: string, values: Record<string, string | boolean | undefined>): OrientationAxes | null {
  const upText = typeof values.up === 'string' ? values.up : undefined;
  const northText = typeof values.north === 'string' ? values.north : undefined;
  if (upText === undefined && northText === undefined) return null;
  if (upText === undefined || northText === undefined) {
    throw new UsageError('--up and --north go together: give both (directions in model space)', command);
  }
  const up = unitVector(command, 'up', upText);
  const n = unitVector(command, 'north', northText);
  const along = n[0] * up[0] + n[1] * up[1] + n[2] * up[2];
  const h = [n[0] - along * up[0], n[1] - along * up[1], n[2] - along * up[2]];
  const length = Math.hypot(h[0], h[1], h[2]);
  if (!(length > Math.sin((MIN_NORTH_TO_UP_DEG * Math.PI) / 180))) {
    throw new UsageError(`--north ${northText} is parallel to --up ${upText}: north must point across up`, command);
  }
  // + 0 turns −0 into 0, so that "north +X" stays axis-aligned when printed.
  const north: Vec3 = [h[0] / length + 0, h[1] / length + 0, h[2] / length + 0];
  return { up, north };
}

/** "x,y,z": three finite numbers, not all zero, as a unit vector. */
function unitVector(command: string, flag: string, text: string): Vec3 {
  const parts = text.split(',').map((p) => p.trim());
  const v = parts.map(Number);
  if (parts.length !== 3 || parts.some((p) => p === '') || !v.every(Number.isFinite)) {
    throw new UsageError(`--${flag} must be a direction x,y,z (three numbers, e.g. 0,1,0), not "${text}"`, command);
  }
  const length = Math.hypot(v[0], v[1], v[2]);
  if (!(length > 0) || !Number.isFinite(length)) {
    throw new UsageError(`--${flag} must be a direction, not the zero vector "${text}"`, command);
  }
  return [v[0] / length + 0, v[1] / length + 0, v[2] / length + 0];
}

/** node:util's parseArgs, strict, with its errors turned into short UsageErrors. */
function parseFlags(command: string, args: string[], options: Flags): Record<string, string | boolean | undefined> {
  try {
    return parseArgs({ args, options, strict: true, allowPositionals: false }).values as Record<
      string,
      string | boolean | undefined
    >;
  } catch (error) {
    const code = (error as { code?: string }).code;
    const message = error instanceof Error ? error.message : String(error);
    const quoted = /'([^']+)'/.exec(message)?.[1] ?? '';
    if (code === 'ERR_PARSE_ARGS_UNKNOWN_OPTION')
      throw new UsageError(`unknown option ${quoted} for ${command}`, command);
    if (code === 'ERR_PARSE_ARGS_INVALID_OPTION_VALUE') {
      const flag = quoted.split(' ')[0];
      const takesValue = options[flag.replace(/^--?/, '')]?.type === 'string';
      throw new UsageError(takesValue ? `${flag} needs a value` : `${flag} takes no value`, command);
    }
    if (code === 'ERR_PARSE_ARGS_UNEXPECTED_POSITIONAL') {
      throw new UsageError(`unexpected argument "${quoted}" (options are written --name value)`, command);
    }
    throw new UsageError(message, command);
  }
}

function required(command: string, values: Record<string, string | boolean | undefined>, flag: string): string {
  const value = values[flag];
  if (typeof value !== 'string' || value === '') throw new UsageError(`${command} needs --${flag} <file>`, command);
  return value;
}

function numberFlag(command: string, flag: string, text: string): number {
  const value = Number(text);
  if (text.trim() === '' || !Number.isFinite(value))
    throw new UsageError(`--${flag} must be a number, not "${text}"`, command);
  return value;
}

function choiceFlag(flag: string, text: string, choices: readonly string[]): string {
  if (!choices.includes(text))
    throw new UsageError(`--${flag} must be ${choices.join(', ')}, not "${text}"`, 'vectorize');
  return text;
}
