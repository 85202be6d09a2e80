import library from '../../public/library.json';
import type { RockSlabOptions } from '../core/model/rockSlab';
import type { ModelSource } from '../scene/loading/loadModel';

/** An entry of public/library.json as far as the CLI reads it: generated models only (the others are URLs). */
interface ManifestEntry {
  id: string;
  generated?: string;
  options?: RockSlabOptions;
}

/**
 * The app's generated library models by id, with their options, from the same manifest the app fetches at run
 * time (public/library.json, bundled into the CLI), so `--model rock-slab-hd` is exactly the app's rock-slab-hd.
 */
const GENERATED = new Map<string, RockSlabOptions>(
  (library.models as ManifestEntry[])
    .filter((entry) => entry.generated === 'rock-slab')
    .map((entry) => [entry.id, entry.options ?? {}]),
);

/** The ids `--model` accepts instead of a file, in the manifest's order. */
export const LIBRARY_MODEL_IDS: readonly string[] = [...GENERATED.keys()];

/**
 * The `loadModel` source of a library id, or null when `value` is not one (then it is a file path). An id wins
 * over a file of the same name in the working folder; `./rock-slab` names the file.
 */
export function librarySource(value: string): Extract<ModelSource, { kind: 'generated' }> | null {
  const options = GENERATED.get(value);
  return options ? { kind: 'generated', id: 'rock-slab', options: { ...options } } : null;
}
