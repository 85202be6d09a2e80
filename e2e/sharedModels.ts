import { existsSync, readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { test } from '@playwright/test';
import { decideSharedScan } from '../tests/helpers/sharedScans';

/** One entry of ../shared/models/models.json: a real scan and the figures a loader must reproduce. */
export interface SharedModel {
  file: string;
  format: string;
  draco?: boolean;
  meshes: number;
  triangles: number;
  uv: boolean;
  texture: boolean;
  bboxSize: [number, number, number];
  license: string;
}

/** The shared scans live beside the project (../shared/models) or where D2V_SHARED_MODELS points. */
export const SHARED_MODELS_DIR = resolve(
  process.env.D2V_SHARED_MODELS ?? fileURLToPath(new URL('../../shared/models', import.meta.url)),
);

export function sharedModels(): SharedModel[] {
  const manifest = resolve(SHARED_MODELS_DIR, 'models.json');
  if (!existsSync(manifest)) return [];
  return JSON.parse(readFileSync(manifest, 'utf8')) as SharedModel[];
}

/**
 * Skips the current test with a visible reason when the scans are missing, or fails it where the scans are
 * required (D2V_REQUIRE_SHARED=1, as .ci/run sets): CI must prove every model loads.
 */
export function requireSharedModels(): void {
  const present = existsSync(resolve(SHARED_MODELS_DIR, 'models.json'));
  const decision = decideSharedScan('the shared scans (models.json)', SHARED_MODELS_DIR, present);
  if (decision.kind === 'fail') throw new Error(decision.reason);
  if (decision.kind === 'skip') test.skip(true, decision.reason);
}

export function sharedModelPath(file: string): string {
  return resolve(SHARED_MODELS_DIR, file);
}
