import { boundsSize } from '../core/model/inspectMesh';
import { disposeModelTree } from '../scene/loading/disposeModel';
import {
  type LoadedModel,
  type LoadStage,
  loadModel,
  ModelLoadError,
  type ModelLoaderServices,
  type ModelSource,
} from '../scene/loading/loadModel';
import { yieldToMain } from '../scene/scheduling';
import { uploadInSteps } from '../scene/uploadInSteps';
import type { Viewer } from '../scene/Viewer';
import { isAbortError } from '../workers/abort';
import type { AppShell } from './AppShell';

/** Share of the progress bar per stage: download, parse, then checks and BVH build. */
const STAGE_SPAN: Record<LoadStage, [number, number]> = { download: [0, 0.4], parse: [0.4, 0.6], surface: [0.6, 1] };
const STAGE_LABEL: Record<LoadStage, string> = {
  download: 'Reading',
  parse: 'Parsing',
  surface: 'Checking and building BVH',
};

/**
 * Loads models into the viewer. A failed load leaves the current model (and everything drawn on
 * it) in place and says why; a newer load (or Cancel) supersedes one still running: its download is
 * aborted, its worker job abandoned, whatever it built freed, and it reports nothing.
 */
export class ModelController {
  loading = false;
  loadCount = 0;
  /** Loads that a newer load or Cancel superseded: aborted, or their late result dropped. */
  droppedLoads = 0;
  /** The library entry shown in the picker; null for a file or URL. */
  currentLibraryId: string | null = null;
  /** Where the current model came from (the files, URL or generator), for saving and reopening it. */
  currentSource: ModelSource | null = null;
  private generation = 0;
  /** Aborts the running load's download and worker jobs when a newer load or Cancel supersedes it. */
  private running: AbortController | null = null;
  onModelChanged: (model: LoadedModel) => void = () => {};

  constructor(
    private readonly viewer: Viewer,
    private readonly shell: AppShell,
    private readonly services: ModelLoaderServices,
  ) {}

  get model(): LoadedModel | null {
    return this.viewer.currentModel;
  }

  /** Resolves true when `source` became the current model, false when it failed or was superseded. */
  async load(source: ModelSource, libraryId: string | null = null): Promise<boolean> {
    const generation = ++this.generation;
    this.running?.abort();
    const running = new AbortController();
    this.running = running;
    this.loading = true;
    // With a model open, a load can be cancelled: the open model (and its drawing) simply stays.
    const cancel = this.model ? () => this.cancelLoad(generation) : undefined;
    this.shell.setProgress(0, 'Starting', cancel);
    const onProgress = (stage: LoadStage, fraction: number) => {
      if (generation !== this.generation) return;
      const [a, b] = STAGE_SPAN[stage];
      this.shell.setProgress(a + (b - a) * fraction, STAGE_LABEL[stage], cancel);
    };
    try {
      const model = await loadModel(source, this.services, onProgress, running.signal);
      const isCurrent = () => generation === this.generation;
      // The main thread's share of showing a model runs as several tasks, none long (issue 15): its
      // buffers and textures go to the GPU one per task, then the model is shown and the drawing set up on it
      // in a task of its own, then its shaders compile before the first frame that draws it.
      if (isCurrent()) this.shell.setProgress(1, 'Preparing the view', cancel);
      if (!isCurrent() || !(await uploadInSteps(this.viewer.renderer, model.root, isCurrent))) {
        // Superseded after its last checkpoint or while it was uploaded: never shown, so freed now.
        disposeModelTree(model.root);
        this.droppedLoads++;
        return false;
      }
      this.viewer.setModel(model);
      this.currentLibraryId = libraryId;
      this.currentSource = source;
      this.shell.selectLibrary(libraryId);
      this.shell.setStatus(describeModel(model));
      for (const w of model.warnings) this.shell.showMessage('warning', w);
      this.onModelChanged(model);
      // Shown now: a newer load or Cancel from here on replaces it like any open model.
      this.shell.setProgress(1, 'Preparing the view');
      await yieldToMain();
      await this.viewer.compileBeforeShowing(model.root);
      this.loadCount++;
      return true;
    } catch (error) {
      if (generation !== this.generation || (running.signal.aborted && isAbortError(error))) {
        this.droppedLoads++;
        return false;
      }
      const text =
        error instanceof ModelLoadError ? error.message : `Loading failed: ${(error as Error)?.message ?? error}`;
      const kept = this.model ? ` The current model (${this.model.name}) stays open.` : '';
      // Problems are worded to follow the file name and may end without a full stop; the next sentence needs one.
      const sentence = kept && !/[.!?]$/.test(text) ? `${text}.` : text;
      this.shell.showMessage('error', sentence + kept);
      this.shell.selectLibrary(this.currentLibraryId);
      console.warn(text);
      return false;
    } finally {
      if (this.running === running) this.running = null;
      if (generation === this.generation) {
        this.loading = false;
        this.shell.setProgress(null);
      }
    }
  }

  /** Cancel on the progress bar: the load is superseded (its result is dropped), the open model stays. */
  private cancelLoad(generation: number): void {
    if (generation !== this.generation) return;
    this.generation++;
    this.running?.abort();
    this.running = null;
    this.loading = false;
    this.shell.setProgress(null);
    this.shell.selectLibrary(this.currentLibraryId);
    this.shell.showMessage('info', `Loading cancelled: ${this.model?.name ?? 'the current model'} stays open.`);
  }
}

export function describeModel(m: LoadedModel): string {
  const unit = m.units ?? 'units';
  const size = boundsSize(m.bounds)
    .map((s) => formatLength(s))
    .join(' × ');
  const meshes = `${m.meshes.length.toLocaleString('en-US')} mesh${m.meshes.length === 1 ? '' : 'es'}`;
  return `${m.name} · ${meshes} · ${m.triangleCount.toLocaleString('en-US')} triangles · ${size} ${unit}`;
}

/** Four significant digits, whatever the scale (0.15 to 1600 units across the shared scans). */
function formatLength(x: number): string {
  return x >= 1000 ? x.toFixed(0) : x.toPrecision(4);
}
