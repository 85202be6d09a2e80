/**
 * The seeded corpus of simulated hand-drawn strokes that the vectorizer's quality targets are measured on
 * (issue 4): 24 strokes on each of the generated rock and five shared scans. Shared by the quality test, the
 * deviation-floor test and the baselines bench, so that they all score the same strokes.
 */
import { generateCorpus, type SimulatedStroke } from '../../src/core/corpus';
import { SHARED_MODELS_DIR, sharedModelPath, sharedModels } from './sharedModels';
import { decideSharedScan } from './sharedScans';
import { loadTestSurface, rockSlabSurface, type TestSurface } from './surfaces';

export const QUALITY_SEED = 20_261_213;
export const STROKES_PER_MODEL = 24;
/** Scans held to the targets, by file (those with textures are loaded without them). */
export const QUALITY_SCANS = [
  'stanford-bunny/stanford-bunny.obj',
  'nefertiti-lowres/nefertiti-lowres.obj',
  'lee-perry-smith-head/LeePerrySmith.glb',
  'demosthenes-photoscan/demosthenes-low-res.obj',
  'mars-landform-terrain/mars_terrain_lod3_merged.glb',
];

export interface CorpusModel {
  surface: TestSurface;
  corpus: SimulatedStroke[];
}

/** The quality corpus of one surface. */
export function qualityCorpusOf(surface: TestSurface): SimulatedStroke[] {
  return generateCorpus({
    seed: QUALITY_SEED,
    surface: surface.surface,
    bounds: surface.bounds,
    modelDiagonal: surface.diagonal,
    count: STROKES_PER_MODEL,
  });
}

/**
 * The rock and every quality scan found, each with its corpus. A missing scan is left out, except where the
 * scans are required (D2V_REQUIRE_SHARED=1), where it is an error.
 */
export async function loadQualityCorpus(): Promise<CorpusModel[]> {
  const out: CorpusModel[] = [];
  const rock = await rockSlabSurface();
  out.push({ surface: rock, corpus: qualityCorpusOf(rock) });
  const available = new Set(sharedModels().map((m) => m.file));
  for (const file of QUALITY_SCANS) {
    if (!available.has(file)) {
      const decision = decideSharedScan(`shared scan ${file}`, SHARED_MODELS_DIR, false);
      if (decision.kind === 'fail') throw new Error(decision.reason);
      continue;
    }
    const surface = await loadTestSurface(sharedModelPath(file));
    out.push({ surface, corpus: qualityCorpusOf(surface) });
  }
  return out;
}
