import { existsSync, readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import type { TestContext } from 'vitest';

/** The shared scans, for Vitest: the same place and rules as e2e/sharedModels.ts. */
export interface SharedModel {
  file: string;
  format: string;
  meshes: number;
  triangles: number;
  uv: boolean;
  texture: boolean;
  bboxSize: [number, number, number];
}

/** ../shared/models beside the project, or where D2V_SHARED_MODELS points. */
export const SHARED_MODELS_DIR = resolve(
  process.env.D2V_SHARED_MODELS ?? fileURLToPath(new URL('../../../shared/models', import.meta.url)),
);

export function sharedModels(): SharedModel[] {
  const manifest = resolve(SHARED_MODELS_DIR, 'models.json');
  if (!existsSync(manifest)) return [];
  return JSON.parse(readFileSync(manifest, 'utf8')) as SharedModel[];
}

export function sharedModelPath(file: string): string {
  return resolve(SHARED_MODELS_DIR, file);
}

/**
 * Skips the test with the reason when the scan is missing, except under CI=true, where a missing
 * scan is a failure: CI must prove the real files work.
 */
export function requireSharedModel(ctx: TestContext, file: string): string {
  const path = sharedModelPath(file);
  if (existsSync(path)) return path;
  const reason = `shared scan ${file} not found in ${SHARED_MODELS_DIR} (set D2V_SHARED_MODELS or place ../shared beside the project)`;
  if (process.env.CI) throw new Error(reason);
  return ctx.skip(reason);
}
