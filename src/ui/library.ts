import type { RockSlabOptions } from '../core/model/rockSlab';
import type { ModelSource } from '../scene/loading/loadModel';

/** One entry of public/library.json. */
export interface LibraryEntry {
  id: string;
  name: string;
  source: ModelSource;
}

export const DEFAULT_MODEL_ID = 'rock-slab';

/** The built-in entry, used when the manifest cannot be read, so the app always opens on a model. */
export const BUILT_IN_ENTRY: LibraryEntry = {
  id: DEFAULT_MODEL_ID,
  name: 'Rock slab with a fault (generated)',
  source: { kind: 'generated', id: 'rock-slab' },
};

/**
 * Reads the library manifest. A broken manifest is reported and replaced by the built-in entry;
 * broken entries are skipped one by one, each with its reason.
 */
export async function loadLibrary(url: string): Promise<{ entries: LibraryEntry[]; problems: string[] }> {
  const problems: string[] = [];
  let json: unknown;
  try {
    const response = await fetch(url);
    if (!response.ok) throw new Error(`HTTP ${response.status}`);
    json = await response.json();
  } catch (error) {
    return {
      entries: [BUILT_IN_ENTRY],
      problems: [
        `Model library ${url} could not be read (${(error as Error).message}); only the built-in rock is listed.`,
      ],
    };
  }
  const models = (json as { models?: unknown }).models;
  if (!Array.isArray(models)) {
    return {
      entries: [BUILT_IN_ENTRY],
      problems: [`Model library ${url} has no "models" list; only the built-in rock is listed.`],
    };
  }
  const entries: LibraryEntry[] = [];
  models.forEach((raw: Record<string, unknown>, i) => {
    const where = `Model library entry ${i + 1}`;
    if (typeof raw?.id !== 'string' || typeof raw.name !== 'string') {
      problems.push(`${where} needs a string "id" and "name"; skipped.`);
      return;
    }
    if (raw.generated === 'rock-slab') {
      entries.push({
        id: raw.id,
        name: raw.name,
        source: { kind: 'generated', id: 'rock-slab', options: (raw.options ?? {}) as RockSlabOptions },
      });
    } else if (typeof raw.url === 'string') {
      entries.push({
        id: raw.id,
        name: raw.name,
        source: { kind: 'url', url: new URL(raw.url, new URL(url, location.href)).href },
      });
    } else {
      problems.push(`${where} ("${raw.id}") needs "url" or "generated"; skipped.`);
    }
  });
  if (!entries.some((e) => e.id === DEFAULT_MODEL_ID)) entries.unshift(BUILT_IN_ENTRY);
  return { entries, problems };
}
