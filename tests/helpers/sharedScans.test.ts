import { readdirSync, readFileSync } from 'node:fs';
import { join, relative } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { requireSharedModel } from './sharedModels';
import { decideSharedScan, sharedScansRequired } from './sharedScans';

const ROOT = fileURLToPath(new URL('../..', import.meta.url));

/** A Vitest context stand-in that records the skip (Vitest's own throws to stop the test). */
function recordingContext() {
  const skipped: string[] = [];
  return {
    skipped,
    ctx: {
      skip: ((reason?: string) => {
        skipped.push(reason ?? '');
        throw new Error('skipped');
      }) as never,
    },
  };
}

describe('shared scans: skipped on a fresh clone, required only by D2V_REQUIRE_SHARED=1', () => {
  it('decides use, skip or fail, and CI=true alone does not require the scans', () => {
    expect(decideSharedScan('scan a.glb', '/x', true, {})).toEqual({ kind: 'use' });
    const skip = decideSharedScan('scan a.glb', '/x', false, { CI: 'true' });
    expect(skip.kind).toBe('skip');
    expect(skip.kind === 'skip' && skip.reason).toBe(
      'scan a.glb not found in /x (set D2V_SHARED_MODELS or place ../shared beside the project)',
    );
    const fail = decideSharedScan('scan a.glb', '/x', false, { D2V_REQUIRE_SHARED: '1' });
    expect(fail.kind).toBe('fail');
    expect(fail.kind === 'fail' && fail.reason).toMatch(
      /^scan a\.glb not found in \/x .*D2V_REQUIRE_SHARED=1 requires it$/,
    );
    expect(sharedScansRequired({ D2V_REQUIRE_SHARED: '0' })).toBe(false);
    expect(sharedScansRequired({ CI: 'true' })).toBe(false);
  });

  it('requireSharedModel gives the path, skips naming the scan, or throws when required', () => {
    const present = recordingContext();
    expect(requireSharedModel(present.ctx, 'package.json', {}, ROOT)).toBe(join(ROOT, 'package.json'));
    expect(present.skipped).toEqual([]);
    const missing = recordingContext();
    expect(() => requireSharedModel(missing.ctx, 'no-such/scan.glb', {}, ROOT)).toThrow('skipped');
    expect(missing.skipped).toEqual([
      `shared scan no-such/scan.glb not found in ${ROOT} (set D2V_SHARED_MODELS or place ../shared beside the project)`,
    ]);
    const required = recordingContext();
    expect(() => requireSharedModel(required.ctx, 'no-such/scan.glb', { D2V_REQUIRE_SHARED: '1' }, ROOT)).toThrow(
      /D2V_REQUIRE_SHARED=1 requires it/,
    );
    expect(required.skipped).toEqual([]);
  });

  it('every test and e2e file reaches the shared scans only through the helpers', () => {
    const files: string[] = [];
    const walk = (dir: string) => {
      for (const entry of readdirSync(dir, { withFileTypes: true })) {
        const path = join(dir, entry.name);
        if (entry.isDirectory()) walk(path);
        else if (/\.(ts|mjs)$/.test(entry.name)) files.push(path);
      }
    };
    walk(join(ROOT, 'tests'));
    walk(join(ROOT, 'e2e'));
    const helpers = new Set(['tests/helpers/sharedModels.ts', 'tests/helpers/sharedScans.ts', 'e2e/sharedModels.ts']);
    const problems: string[] = [];
    for (const path of files) {
      const name = relative(ROOT, path).split('\\').join('/');
      if (helpers.has(name) || name === 'tests/helpers/sharedScans.test.ts') continue;
      const text = readFileSync(path, 'utf8');
      // Paths to the scans are made by the helpers (D2V_SHARED_MODELS, ../shared/models).
      if (/D2V_SHARED_MODELS|shared\/models['"`/]/.test(text.replace(/\/\/.*|\/\*[\s\S]*?\*\//g, '')))
        problems.push(`${name}: builds a shared-scan path itself`);
      // A scan used by path must be checked first (skipped by name, or required).
      if (/sharedModelPath\(/.test(text) && !/requireSharedModels?\(|decideSharedScan\(/.test(text))
        problems.push(`${name}: uses sharedModelPath without requireSharedModel(s)`);
      // Whether scans are required is D2V_REQUIRE_SHARED's call, never CI's (e2e/run.mjs uses CI for the browser).
      if (name !== 'e2e/run.mjs' && /process\.env\.CI\b/.test(text)) problems.push(`${name}: reads process.env.CI`);
    }
    expect(problems).toEqual([]);
    expect(files.length).toBeGreaterThan(50);
  });
});
