/**
 * What a test does when a shared scan (../shared/models, or where D2V_SHARED_MODELS points) is missing: on a
 * fresh clone it is skipped, with a reason that names the scan and where it was looked for; where the scans
 * are required (D2V_REQUIRE_SHARED=1, which .ci/run sets) it fails, because CI must prove the real files work.
 * An explicit variable, not CI=true, which other CI systems set too. Pure: Vitest's and Playwright's helpers
 * (tests/helpers/sharedModels.ts, e2e/sharedModels.ts) both decide through it.
 */
export type SharedScanDecision = { kind: 'use' } | { kind: 'skip'; reason: string } | { kind: 'fail'; reason: string };

/** Whether missing shared scans are a failure rather than a skip. */
export function sharedScansRequired(env: Record<string, string | undefined> = process.env): boolean {
  return env.D2V_REQUIRE_SHARED === '1';
}

/** Use a scan that exists; skip or fail (by {@link sharedScansRequired}) one that does not. */
export function decideSharedScan(
  what: string,
  dir: string,
  exists: boolean,
  env: Record<string, string | undefined> = process.env,
): SharedScanDecision {
  if (exists) return { kind: 'use' };
  const reason = `${what} not found in ${dir} (set D2V_SHARED_MODELS or place ../shared beside the project)`;
  return sharedScansRequired(env)
    ? { kind: 'fail', reason: `${reason}; D2V_REQUIRE_SHARED=1 requires it` }
    : { kind: 'skip', reason };
}
