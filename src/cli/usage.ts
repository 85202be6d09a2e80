import {
  DEFAULT_CORRIDOR_FRACTION,
  DEFAULT_CORRIDOR_WORLD_M,
  MAX_CORRIDOR_FRACTION,
} from '../core/follow/followSettings';
import { DEFAULT_SETTINGS } from '../core/vectorize/options';
import { LIBRARY_MODEL_IDS } from './libraryModels';

const BUILT_IN = LIBRARY_MODEL_IDS.join(', ');

/** --up and --north, the same for both commands. */
const AXES_OPTIONS = `  --up <x,y,z>            with --north: up in the model's axes, for dip and dip direction (default: the
                          model's: +Y for glTF and the built-in models, +Z for a Z-up file)
  --north <x,y,z>         with --up: north in the model's axes (made horizontal: only its part across up
                          counts; default −Z for a Y-up model, +Y for a Z-up one)`;

/** The overview `draw2vector --help` prints. */
export const MAIN_USAGE = `Usage: draw2vector <command> [options]

Turns freehand strokes drawn on a 3D model into on-surface vector curves, and measures the result.

Commands:
  vectorize   vectorize the freehand strokes of a CSV on a model, write freehand and vector rows
  metrics     compare freehand and vector strokes: data size, deviation, smoothness

Options:
  -h, --help      show this help (or a command's: draw2vector vectorize --help)
  -V, --version   show the version

Exit status: 0 done, 1 failed (the reason is on stderr), 2 bad command line.`;

export const VECTORIZE_USAGE = `Usage: draw2vector vectorize --model <file|id> --in <freehand.csv> --out <vector.csv> [options]

Vectorizes every stroke of --in (its freehand rows, when it has both stages) on the model's surface and
writes --out: the freehand rows and the vector rows (key and curve), in the model's coordinates. The file
is written only once complete. Lengths are fractions of the model's bounding-box diagonal D.

Options:
  --model <file|id>       the model the strokes were drawn on: .glb (Draco too), .gltf, .obj or .ply, or a
                          built-in model by id: ${BUILT_IN} (./<id> for a file)
  --in <file>             a strokes CSV
  --out <file>            the CSV to write (replaced if it exists)
  --tolerance <f>         largest distance of the curve from the stroke, a fraction of D (default ${DEFAULT_SETTINGS.tolerance})
  --smoothing <s>         catmull-rom | chaikin | none (default ${DEFAULT_SETTINGS.smoothing})
  --samples <n>           points the smoothing inserts per span between two keys (default ${DEFAULT_SETTINGS.samplesPerSpan})
  --catmull-rom <k>       centripetal | uniform | chordal (default ${DEFAULT_SETTINGS.catmullRomKind})
  --follow <measures>     follow the visible feature near each stroke, not the hand's drift: a measure or a
                          weighted mix (name:weight,…) of darkness, lightness, similarity, gradient (these
                          read the model's colour: PNG or JPEG textures, vertex colours), valley and ridge
                          (its shape), e.g. darkness or darkness:0.7,gradient:0.3. Where the corridor holds
                          no feature the stroke keeps its vectorized curve, and the output says why
  --corridor <f>          with --follow: the half-width searched on each side of the stroke, a fraction of D,
                          above 0 and at most ${MAX_CORRIDOR_FRACTION} (default ${DEFAULT_CORRIDOR_FRACTION} D or ${DEFAULT_CORRIDOR_WORLD_M} model units, the larger)
${AXES_OPTIONS}
  -h, --help              show this help

Each curve's orientation (dip and dip direction of its best-fit plane, or why it has none) is printed.

Example:
  draw2vector vectorize --model rock-slab --in strokes.csv --out traces.csv --follow darkness:0.7,gradient:0.3`;

export const METRICS_USAGE = `Usage: draw2vector metrics --freehand <csv> --vector <csv> [--model <file|id>] [options]

Compares each stroke's freehand rows (from --freehand) with its vector rows (from --vector; the same file
may be given to both): data size reduction, deviation of the curve from the stroke (mean, max, std, in
model units and in % of the diagonal D), smoothness before and after. D is the model's bounding-box
diagonal with --model, else that of all the points (the output says which).

Options:
  --freehand <file>       a strokes CSV with freehand rows
  --vector <file>         a strokes CSV with vector rows (key and curve)
  --model <file|id>       the model, for its diagonal: .glb, .gltf, .obj or .ply, or a built-in model
                          (${BUILT_IN})
  --json                  print JSON instead of tables
${AXES_OPTIONS}
  -h, --help              show this help

Example:
  draw2vector metrics --freehand traces.csv --vector traces.csv --model scan.ply --up 0,0,1 --north 1,0,0`;

export const USAGES: Record<string, string> = { vectorize: VECTORIZE_USAGE, metrics: METRICS_USAGE };
