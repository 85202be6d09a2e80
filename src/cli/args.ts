import { parseArgs } from 'node:util';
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
}

export interface MetricsArgs {
  freehand: string;
  vector: string;
  model: string | null;
  json: boolean;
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
  };
}

export function parseMetricsArgs(args: string[]): MetricsArgs {
  const values = parseFlags('metrics', args, {
    freehand: { type: 'string' },
    vector: { type: 'string' },
    model: { type: 'string' },
    json: { type: 'boolean' },
  });
  return {
    freehand: required('metrics', values, 'freehand'),
    vector: required('metrics', values, 'vector'),
    model: typeof values.model === 'string' ? values.model : null,
    json: values.json === true,
  };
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
