/**
 * The app's side of feature following: the Follow settings the panels edit (on/off, the cost measures, the
 * corridor), and each model's look (colours per mesh) for the main thread's live editing and, through the
 * vectorize controller, for the worker. A model's look is read once, when Follow is first used on it: the
 * generated rock's texture is used as it is; a file's textures are read back on the GPU (`readImages`).
 */
import {
  corridorHalfWidth,
  DEFAULT_FOLLOW,
  type FollowMeasures,
  type FollowSettings,
} from '../core/follow/followSettings';
import type { FollowContext } from '../core/follow/followStroke';
import { type MeshLook, meshAppearance, type TriangleSource } from '../core/surface/meshAppearance';
import type { SurfaceAppearance } from '../core/surface/SurfaceAppearance';
import type { UvImage } from '../core/surface/UvImage';
import type { LoadedModel } from '../scene/loading/loadModel';
import { modelImages, modelLooks } from '../scene/surface/meshLooks';
import type { FollowJob } from '../workers/vectorizeJob';

export interface FollowPanelSettings {
  /** Vectorize and new Tapline segments follow the feature. */
  enabled: boolean;
  measures: FollowMeasures;
  /** Corridor half-width as a fraction of D, or null for the default (2 % of D or 3 cm, the larger). */
  corridor: number | null;
}

export class FollowSupport {
  settings: FollowPanelSettings = { enabled: false, measures: DEFAULT_FOLLOW.measures, corridor: null };
  /** Reads each mesh's base-colour image (set by the composition root, which has the renderer). */
  readImages: (model: LoadedModel) => (UvImage | null)[] = (model) => modelImages(model, null);
  private readonly looks = new WeakMap<LoadedModel, (MeshLook | null)[]>();
  private readonly appearances = new WeakMap<TriangleSource, SurfaceAppearance>();

  /** The settings curves are followed with, while Follow is on; else null. */
  active(): FollowSettings | null {
    const s = this.settings;
    return s.enabled ? { measures: s.measures, corridor: s.corridor } : null;
  }

  /** Told once per model when its textures cannot be read (a lost WebGL context): Follow then reads shape only. */
  onLookProblem: (message: string) => void = () => {};

  /**
   * The model's look (read on first use, then kept with the model). When the textures cannot be read, the
   * look has the vertex colours only, and {@link onLookProblem} says so.
   */
  looksOf(model: LoadedModel): (MeshLook | null)[] {
    let looks = this.looks.get(model);
    if (!looks) {
      let images: (UvImage | null)[];
      try {
        images = this.readImages(model);
      } catch (error) {
        images = model.meshes.map(() => null);
        this.onLookProblem(
          `Follow: the textures of ${model.name} could not be read (${(error as Error).message}); only the surface's shape can be followed.`,
        );
      }
      looks = modelLooks(model, images);
      this.looks.set(model, looks);
    }
    return looks;
  }

  /** The look over a main-thread surface of the model (for live key edits and the Tapline preview). */
  appearanceOf(model: LoadedModel, surface: TriangleSource): SurfaceAppearance {
    let appearance = this.appearances.get(surface);
    if (!appearance) {
      appearance = meshAppearance(surface, this.looksOf(model));
      this.appearances.set(surface, appearance);
    }
    return appearance;
  }

  /** The worker's job for `settings` on a model of diagonal D shown at `worldPerModel` metres per model unit. */
  job(settings: FollowSettings, diagonal: number, worldPerModel: number): FollowJob {
    return { settings, halfWidth: corridorHalfWidth(settings, diagonal, worldPerModel) };
  }

  /** The main thread's context for `settings` (see {@link job}). */
  context(
    settings: FollowSettings,
    model: LoadedModel,
    surface: TriangleSource,
    diagonal: number,
    worldPerModel: number,
  ): FollowContext {
    return {
      settings,
      appearance: this.appearanceOf(model, surface),
      halfWidth: corridorHalfWidth(settings, diagonal, worldPerModel),
    };
  }
}
