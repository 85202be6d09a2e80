import { existsSync, readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import type { TestContext } from 'vitest';
import { decideSharedScan } from './sharedScans';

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
 * The path of a shared scan; when it is missing the test is skipped with the reason, or fails where the scans
 * are required (D2V_REQUIRE_SHARED=1; see sharedScans.ts).
 */
export function requireSharedModel(
  ctx: Pick<TestContext, 'skip'>,
  file: string,
  env: Record<string, string | undefined> = process.env,
  dir: string = SHARED_MODELS_DIR,
): string {
  const path = resolve(dir, file);
  const decision = decideSharedScan(`shared scan ${file}`, dir, existsSync(path), env);
  if (decision.kind === 'fail') throw new Error(decision.reason);
  if (decision.kind === 'skip') return ctx.skip(decision.reason);
  return path;
}
