import { DEFAULT_SETTINGS } from '../core/vectorize/options';
import { LIBRARY_MODEL_IDS } from './libraryModels';

const BUILT_IN = LIBRARY_MODEL_IDS.join(', ');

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
  -h, --help              show this help`;

export const METRICS_USAGE = `Usage: draw2vector metrics --freehand <csv> --vector <csv> [--model <file|id>] [--json]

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
  -h, --help              show this help`;

export const USAGES: Record<string, string> = { vectorize: VECTORIZE_USAGE, metrics: METRICS_USAGE };
