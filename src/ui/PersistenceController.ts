/**
 * Keeping drawings: autosave and restore per model, session files (Save drawing / Open drawing…), drops of
 * drawings, Start over, and reopening what was open last. The document itself stays the DrawingController's;
 * this controller only reads it, loads snapshots into it, and tells the Autosave which drawing is open.
 */
import { buildCurve, splineOptions } from '../core/curves/buildCurve';
import { DrawingDocument } from '../core/document/DrawingDocument';
import type { DocumentSnapshot } from '../core/document/records';
import { classifyFile, type FileRole, SNIFF_BYTES } from '../core/files/classifyFile';
import { sanitizeFileStem } from '../core/files/fileNames';
import type { SignedAxis, UpAxis } from '../core/georef/modelFrame';
import { boundsDiagonal } from '../core/model/inspectMesh';
import { phaseTimes } from '../core/perf/phaseTimes';
import { reprojectSnapshot } from '../core/session/reproject';
import {
  checkSessionSize,
  SESSION_EXTENSION,
  type SessionFile,
  type SessionModelRef,
  type SessionSettings,
  sessionMatchesModel,
  writeSessionFile,
} from '../core/session/sessionFile';
import type { LoadedModel, ModelSource } from '../scene/loading/loadModel';
import { bvhSignatureOf } from '../scene/surface/bvhSignature';
import { surfaceUvReader } from '../scene/surface/surfaceUv';
import type { Autosave, AutosaveState } from '../storage/Autosave';
import { type AutosaveStore, type LastOpened, MAX_STORED_FILE_BYTES } from '../storage/AutosaveStore';
import { isAbortError } from '../workers/abort';
import { SessionFileClient } from '../workers/SessionFileClient';
import type { AppShell } from './AppShell';
import type { DrawingController } from './DrawingController';
import { downloadBlob } from './download';
import type { UserGeoreference } from './GeoreferenceDialog';
import type { LibraryEntry } from './library';
import type { ModelController } from './ModelController';

/** Points of a session re-projected onto another model farther than this share of D from it are dropped. */
export const REPROJECT_TOLERANCE = 0.01;

export interface PersistenceDeps {
  store: AutosaveStore | null;
  autosave: Autosave;
  drawing: DrawingController;
  models: ModelController;
  shell: AppShell;
  library: () => readonly LibraryEntry[];
  appVersion: string;
  /** Opens a library entry (with its id) or a source; resolves true once it is the current model. */
  openModel(source: ModelSource, libraryId: string | null): Promise<boolean>;
  /** The strokes CSV importer (see CsvImport): adds the file's strokes and curves to the open drawing. */
  importCsv(file: File): Promise<void>;
  /** The bundle reader: returns the session file inside a bundle ZIP, or throws naming the problem. */
  sessionFromBundle(file: File): Promise<{ name: string; text: string }>;
}

export class PersistenceController {
  /** A session waiting for its model to open ("Open its model"), applied once that model is the current one. */
  private pendingSession: { session: SessionFile; fileName: string } | null = null;
  /** Resolves when the current model's drawing is attached (restored or created in the store); never rejects. */
  attached: Promise<void> = Promise.resolve();
  private attachGeneration = 0;
  /** Session files are read, parsed and decoded in a worker: a 5,000-stroke one took ~10 s of this thread. */
  private readonly sessionReader = new SessionFileClient();

  constructor(private readonly deps: PersistenceDeps) {}

  get state(): AutosaveState {
    return this.deps.autosave.state;
  }

  /** The reference a session file or the autosave keeps of the current model. */
  modelRef(model: LoadedModel): SessionModelRef {
    const { models } = this.deps;
    const source = models.currentSource;
    const base = {
      name: model.name,
      contentHash: model.contentHash,
      triangleCount: model.triangleCount,
      diagonal: boundsDiagonal(model.bounds),
    };
    if (models.currentLibraryId) return { kind: 'library', libraryId: models.currentLibraryId, ...base };
    if (source?.kind === 'url') return { kind: 'url', url: source.url, ...base };
    if (source?.kind === 'generated') return { kind: 'generated', ...base };
    return { kind: 'file', ...base };
  }

  /** Called after every model change: restores or starts autosaving its drawing. */
  modelOpened(model: LoadedModel): Promise<void> {
    this.attached = this.attach(model);
    return this.attached;
  }

  private async attach(model: LoadedModel): Promise<void> {
    const { drawing, autosave, shell, store } = this.deps;
    const doc = drawing.session?.doc;
    if (!doc) return;
    // A newer model change supersedes this attach: after each await, only the current one goes on.
    const generation = ++this.attachGeneration;
    const current = () => generation === this.attachGeneration && drawing.session?.doc === doc;
    const ref = this.modelRef(model);
    const key = drawingKey(ref);
    // No stroke may start while the stored drawing is read back: it would race the restore.
    drawing.readOnly = true;
    try {
      const { restored, stored } = await autosave.attach({
        key,
        doc,
        model: ref,
        bvh: bvhSignatureOf(model),
        settings: () => this.settings(),
        // Stored under another BVH build (a three-mesh-bvh upgrade): the points stand, faces are re-derived.
        // Stored for another version of the file: every point is re-projected.
        prepare: (snapshot, stored) => {
          // The library's or the URL's file changed since the drawing was saved: put it onto the new surface.
          if (stored.model.contentHash !== model.contentHash) {
            const result = this.reprojected(snapshot, model, true);
            shell.showMessage(
              'warning',
              `${model.name} changed since its drawing was saved: ${plural(result.movedPoints, 'point')} were re-projected onto it, ${plural(result.droppedPoints, 'point')} farther than ${REPROJECT_TOLERANCE * 100}% of its size dropped.`,
            );
            return result.snapshot;
          }
          const b = stored.bvh;
          const now = bvhSignatureOf(model);
          if (b.library === now.library && b.options === now.options && b.triangleCount === now.triangleCount)
            return snapshot;
          shell.showMessage(
            'info',
            `The drawing of ${model.name} was saved with ${b.library}: its faces were re-derived.`,
          );
          return this.reprojected(snapshot, model, false).snapshot;
        },
      });
      if (!current()) return;
      if (stored?.settings.georeference && model.frame.georeference?.source !== 'gltf-extras')
        applyGeoreference(model, stored.settings.georeference);
      if (restored) {
        const strokes = restored.records.filter((r) => r.typeName === 'stroke' && !r.erase).length;
        const curves = restored.records.filter((r) => r.typeName === 'curve').length;
        if (strokes + curves > 0)
          shell.showMessage(
            'info',
            `Restored ${plural(strokes, 'stroke')} and ${plural(curves, 'curve')} of ${model.name} from the autosave. The undo history is not restored: it starts from here.`,
          );
      }
    } catch (error) {
      if (!current()) return;
      shell.showMessage(
        'warning',
        `The autosaved drawing of ${model.name} could not be read (${(error as Error).message}); drawing goes on in memory, export it to keep it.`,
      );
    } finally {
      if (current()) {
        drawing.readOnly = !autosave.state.writable;
        drawing.refresh();
      }
    }
    if (!autosave.state.writable)
      shell.showMessage(
        'warning',
        `${model.name} is open in another tab, which holds its drawing: this tab shows it read-only. Close the other tab and reload this one to draw here.`,
      );
    if (store) await this.rememberOpened(ref, key).catch(() => {});
    if (!current()) return;
    const pending = this.pendingSession;
    if (pending && pending.session.model.contentHash === model.contentHash) {
      this.pendingSession = null;
      // A failure here must not reject `attached` (drops wait on it).
      await this.applySession(pending.session, pending.fileName, model).catch((error: unknown) =>
        shell.showMessage('error', `${pending.fileName}: ${(error as Error).message}`),
      );
    } else if (pending) {
      this.pendingSession = null;
      shell.showMessage(
        'warning',
        `${pending.fileName} was not opened: ${model.name} is not the model it was drawn on.`,
      );
    }
  }

  /**
   * Records what is open for the next start, and keeps the bytes of a file opened from disk. A file is also
   * remembered on its own (`lastFile`), so that opening the default model afterwards does not hide its offer.
   */
  private async rememberOpened(ref: SessionModelRef, key: string): Promise<void> {
    const store = this.deps.store!;
    const source = this.deps.models.currentSource;
    let bytesStored = false;
    if (ref.kind === 'file' && source?.kind === 'files') {
      const size = source.files.reduce((sum, f) => sum + f.size, 0);
      if (size <= MAX_STORED_FILE_BYTES) {
        try {
          bytesStored = await store.hasFiles(ref.contentHash);
          if (!bytesStored) {
            await store.putFiles({
              hash: ref.contentHash,
              name: ref.name,
              files: source.files.map((f) => ({ name: f.name, blob: f })),
              size,
              savedAt: Date.now(),
            });
            bytesStored = true;
          }
        } catch {
          // A full quota: the file is asked for again next time; its drawing is still stored.
          bytesStored = false;
        }
      }
    }
    const doc = this.deps.drawing.session?.doc;
    const last: LastOpened = {
      drawingKey: key,
      model: ref,
      strokeCount: doc ? doc.getStrokes().filter((s) => !s.erase).length : 0,
      bytesStored,
    };
    await store.setLast(last);
    if (ref.kind === 'file') await store.setLastFile(last);
  }

  /**
   * At start: what was open last. A library entry or URL is reopened by the caller; a file opened from disk is
   * offered ("Reopen outcrop.glb (37 strokes)") when its bytes are stored, else the user is asked to open it
   * again (its drawing is restored when a file with that content is opened).
   */
  async lastOpened(): Promise<{ last: LastOpened | null; lastFile: LastOpened | null }> {
    const store = this.deps.store;
    if (!store) return { last: null, lastFile: null };
    // The stroke count as it is now (these rows are written when the model opens).
    const withCount = async (entry: LastOpened | undefined): Promise<LastOpened | null> => {
      if (!entry) return null;
      const drawing = await store.getDrawing(entry.drawingKey);
      return drawing ? { ...entry, strokeCount: drawing.strokeCount } : null;
    };
    try {
      return { last: await withCount(await store.getLast()), lastFile: await withCount(await store.getLastFile()) };
    } catch {
      return { last: null, lastFile: null };
    }
  }

  /** Shows the offer for a file opened from disk last time. */
  offerReopen(last: LastOpened): void {
    const { shell, store } = this.deps;
    if (last.strokeCount === 0) return;
    const what = `${last.model.name} (${plural(last.strokeCount, 'stroke')})`;
    if (last.bytesStored && store) {
      shell.showMessage('info', `You drew on ${what}, a file from this computer.`, {
        label: `Reopen ${what}`,
        testId: 'reopen-last',
        run: () =>
          void store.getFiles(last.model.contentHash).then((stored) => {
            if (!stored) {
              shell.showMessage(
                'error',
                `${last.model.name} is no longer stored: open it again to restore its drawing.`,
              );
              return;
            }
            const files = stored.files.map((f) => new File([f.blob], f.name));
            void this.deps.openModel({ kind: 'files', files }, null);
          }),
      });
    } else if (last.strokeCount > 0) {
      shell.showMessage(
        'info',
        `Open ${last.model.name} again to restore ${plural(last.strokeCount, 'stroke')} (the file was too large to keep in the browser).`,
      );
    }
  }

  /** The drawing settings stored with a session (and a georeference the user entered). */
  settings(): SessionSettings {
    const brush = this.deps.drawing.brush;
    const frame = this.deps.models.model?.frame;
    const g = frame?.georeference;
    return {
      brushRadius: brush.radius,
      eraserRadius: this.deps.drawing.eraserBrush.radius,
      color: [brush.color[0], brush.color[1], brush.color[2]],
      projection: brush.projection,
      ...(frame &&
        g?.source === 'user' && {
          georeference: {
            origin: [...g.origin],
            epsg: g.epsg,
            up: frame.up,
            ...(frame.north && { north: frame.north }),
          },
        }),
    };
  }

  /** Sets (or with null removes) the user's georeference of the current model, and saves it with the drawing. */
  setUserGeoreference(g: UserGeoreference | null): void {
    const model = this.deps.models.model;
    if (!model) return;
    applyGeoreference(model, g);
    void this.deps.autosave.saveAll();
    this.deps.shell.showMessage(
      'info',
      g
        ? `Georeference set: origin ${g.origin.join(', ')}${g.epsg ? ` in EPSG:${g.epsg}` : ''}, ${g.up.toUpperCase()} up${g.north ? `, ${g.north.toUpperCase()} north` : ''}.`
        : 'Georeference removed.',
    );
  }

  /** The whole drawing of the current model as a session file, or null with no model. */
  sessionFile(): { name: string; text: string } | null {
    const model = this.deps.models.model;
    const doc = this.deps.drawing.session?.doc;
    if (!model || !doc) return null;
    const session: SessionFile = {
      savedAt: new Date().toISOString(),
      app: this.deps.appVersion,
      model: this.modelRef(model),
      bvh: bvhSignatureOf(model),
      settings: this.settings(),
      document: doc.getSnapshot(),
    };
    return { name: `${sanitizeFileStem(model.name)}${SESSION_EXTENSION}`, text: writeSessionFile(session) };
  }

  /**
   * Save drawing: keeps the session file in the browser (IndexedDB `sessions`; a headset has no Downloads folder
   * to look in) and downloads it (unless `download` is false).
   */
  /** Whether saved drawings are kept in this browser (IndexedDB is available). */
  get keepsSessions(): boolean {
    return this.deps.store !== null;
  }

  async saveDrawing(download = true): Promise<boolean> {
    const file = this.sessionFile();
    if (!file) return false;
    const { store, shell, autosave } = this.deps;
    if (download) downloadBlob(new Blob([file.text], { type: 'application/json' }), file.name);
    await autosave.flush();
    if (store) {
      try {
        await store.addSession({
          drawing: autosave.state.key ?? '',
          savedAt: Date.now(),
          name: file.name,
          text: file.text,
        });
      } catch (error) {
        shell.showMessage('warning', `${file.name} could not be kept in the browser (${(error as Error).message}).`);
        return false;
      }
    }
    shell.showMessage('info', `Saved ${file.name}${download ? '' : ' in the browser'}.`);
    return true;
  }

  /**
   * Every sample and key moved to its closest point of `model`'s surface (new mesh, face, normal, UV); curves
   * re-laid from their keys. `acrossModels`: points farther than 1 % of D are dropped; else (the same model,
   * another BVH) only points that are on the surface are kept.
   */
  private reprojected(snapshot: DocumentSnapshot, model: LoadedModel, acrossModels: boolean) {
    const s = this.deps.drawing.session;
    if (!s) throw new Error('no model is open');
    const diagonal = boundsDiagonal(model.bounds);
    return reprojectSnapshot(snapshot, s.surface, {
      maxDistance: (acrossModels ? REPROJECT_TOLERANCE : 1e-6) * diagonal,
      uvAt: surfaceUvReader(model),
      relayCurve: (keys, curve) => {
        try {
          // A followed curve is followed again on this surface, with its own cost settings.
          const follow =
            curve.smoothing === 'follow' && curve.follow
              ? this.deps.drawing.follow.context(curve.follow, model, s.surface, diagonal, s.projector.worldPerModel)
              : null;
          const built = buildCurve(keys, curve.closed, curve.smoothing, s.surface, diagonal, {
            ...splineOptions(curve.spline),
            follow,
          });
          return { points: built.points, keyIndex: built.keyIndex };
        } catch {
          return null;
        }
      },
    });
  }

  /** Start over: after a confirmation, empties this model's drawing and forgets its autosaved copy. */
  startOver(confirmed: boolean, confirmedDoc?: DrawingDocument): void {
    const { drawing, shell, autosave } = this.deps;
    const doc = drawing.session?.doc;
    if (!doc || drawing.readOnly) return;
    // The confirmation applies to the drawing it was asked for, not to another model opened meanwhile.
    if (confirmedDoc && confirmedDoc !== doc) return;
    const key = autosave.state.key;
    if (!confirmed) {
      const strokes = doc.getStrokes().length;
      const curves = doc.getCurves().length;
      shell.showMessage(
        'warning',
        `Start over clears ${plural(strokes, 'stroke')} and ${plural(curves, 'curve')} of this model, and its autosaved copy. This cannot be undone.`,
        { label: 'Clear the drawing', testId: 'confirm-start-over', run: () => this.startOver(true, doc) },
      );
      return;
    }
    if (!key) return;
    void autosave.forget(key).then(() => {
      if (drawing.session?.doc !== doc) return;
      // The autosave writes the emptied document whole (a load).
      doc.load(new DrawingDocument().getSnapshot());
      shell.showMessage('info', 'Started over: the drawing and its autosaved copy are cleared.');
    });
  }

  /** Open drawing… and drops: session files, bundles and strokes CSVs. Each file is refused on its own. */
  async openDrawings(files: readonly File[]): Promise<void> {
    // Never into a drawing still being restored.
    await this.attached;
    for (const file of files) {
      try {
        const role = await roleOf(file);
        if (role === 'session') {
          // Before reading: a text that large would not even fit in a string.
          checkSessionSize(file.size, file.name);
          await this.openSession(file, file.name);
        } else if (role === 'bundle') {
          const inner = await this.deps.sessionFromBundle(file);
          await this.openSession(inner.text, `${file.name}: ${inner.name}`);
        } else if (role === 'strokes-csv') await this.deps.importCsv(file);
        else
          this.deps.shell.showMessage(
            'error',
            `${file.name}: not a drawing (a .d2v.json session, a .zip bundle or a strokes .csv).`,
          );
      } catch (error) {
        // Superseded by a newer file opened meanwhile: that one reports.
        if (isAbortError(error)) continue;
        this.deps.shell.showMessage(
          'error',
          `${(error as Error).message.startsWith(file.name) ? '' : `${file.name}: `}${(error as Error).message} The current drawing is unchanged.`,
        );
      }
    }
  }

  /** A session file (the File, or a bundle's text): parsed in the worker, then applied to the current model. */
  private async openSession(source: Blob | string, fileName: string): Promise<void> {
    const { shell } = this.deps;
    const label = `Reading ${fileName}`;
    shell.setProgress(0, label);
    let session: SessionFile;
    try {
      session = await this.sessionReader.read(source, fileName, (fraction) => shell.setProgress(fraction, label));
    } catch (error) {
      // A superseded read leaves the bar to the newer one.
      if (!isAbortError(error)) shell.setProgress(null);
      throw error;
    }
    shell.setProgress(null);
    const model = this.deps.models.model;
    if (!model) throw new Error(`${fileName}: no model is open`);
    const match = sessionMatchesModel(session, model.contentHash, bvhSignatureOf(model));
    if (match !== 'other-model') {
      await this.applySession(session, fileName, model);
      return;
    }
    // Another model: offer to open it where we can, else ask before re-projecting.
    const { store } = this.deps;
    const ref = session.model;
    const entry = ref.libraryId ? this.deps.library().find((e) => e.id === ref.libraryId) : undefined;
    const stored = !entry && store ? await store.getFiles(ref.contentHash).catch(() => undefined) : undefined;
    if (entry || stored) {
      shell.showMessage('warning', `${fileName} was drawn on ${ref.name}, not on ${model.name}.`, {
        label: `Open ${ref.name} with this drawing`,
        testId: 'open-session-model',
        run: () => {
          this.pendingSession = { session, fileName };
          if (entry) void this.deps.openModel(entry.source, entry.id);
          else if (stored)
            void this.deps.openModel(
              { kind: 'files', files: stored.files.map((f) => new File([f.blob], f.name)) },
              null,
            );
        },
      });
      return;
    }
    shell.showMessage(
      'warning',
      `${fileName} was drawn on ${ref.name}, not on ${model.name} (another file). It can be re-projected onto this model: every point moves to its closest surface point, and points farther than ${REPROJECT_TOLERANCE * 100}% of the model's size are dropped.`,
      {
        label: `Re-project onto ${model.name}`,
        testId: 'confirm-reproject',
        run: () => void this.applySession(session, fileName, model, true),
      },
    );
  }

  /**
   * Replaces the open drawing with a session's, re-deriving faces when the BVH differs and re-projecting every
   * point when it was made on another model (`reproject`). The replaced drawing is gone from the autosave too,
   * so a drawing with strokes is replaced only after a confirmation.
   */
  private async applySession(
    session: SessionFile,
    fileName: string,
    model: LoadedModel,
    reproject = false,
    confirmed = false,
  ): Promise<void> {
    const { drawing, shell } = this.deps;
    const s = drawing.session;
    if (!s || s.model !== model) return;
    if (drawing.readOnly) {
      shell.showMessage('warning', `${fileName} was not opened: this tab shows the drawing read-only.`);
      return;
    }
    const current = s.doc.getStrokes().length + s.doc.getCurves().length;
    if (current > 0 && !confirmed) {
      shell.showMessage(
        'warning',
        `Opening ${fileName} replaces the current drawing (${plural(current, 'stroke or curve', 'strokes and curves')}).`,
        {
          label: `Replace with ${fileName}`,
          testId: 'confirm-replace-drawing',
          run: () => void this.applySession(session, fileName, model, reproject, true),
        },
      );
      return;
    }
    let snapshot: DocumentSnapshot = session.document;
    let note = '';
    const match = sessionMatchesModel(session, model.contentHash, bvhSignatureOf(model));
    if (reproject || match === 'rebuild-faces') {
      const result = this.reprojected(snapshot, model, reproject);
      snapshot = result.snapshot;
      note = reproject
        ? ` Re-projected ${plural(result.movedPoints, 'point')} onto ${model.name}; dropped ${plural(result.droppedPoints, 'point')} farther than ${REPROJECT_TOLERANCE * 100}% of its size${result.droppedRecords ? ` and ${plural(result.droppedRecords, 'stroke or curve', 'strokes and curves')} left without points` : ''}.`
        : ' Faces were re-derived: the model’s BVH was built differently.';
    }
    if (session.settings.georeference) applyGeoreference(model, session.settings.georeference);
    // The autosave writes the loaded document whole.
    phaseTimes.time('documentLoad', () => s.doc.load(snapshot));
    if (session.settings.brushRadius) drawing.brush.radius = session.settings.brushRadius;
    drawing.refresh();
    const strokes = snapshot.records.filter((r) => r.typeName === 'stroke').length;
    const curves = snapshot.records.filter((r) => r.typeName === 'curve').length;
    shell.showMessage('info', `Opened ${fileName}: ${plural(strokes, 'stroke')}, ${plural(curves, 'curve')}.${note}`);
  }
}

/** Puts a user georeference into the model's frame (a file's own offset stays). */
function applyGeoreference(
  model: LoadedModel,
  g: { origin: readonly number[]; epsg: number | null; up: UpAxis; north?: SignedAxis } | null,
): void {
  model.frame = {
    offset: model.frame.offset,
    up: g?.up ?? model.frame.up,
    georeference: g ? { origin: [g.origin[0], g.origin[1], g.origin[2]], epsg: g.epsg, source: 'user' } : null,
    north: g?.north ?? null,
  };
}

/** The autosave key of a model: library id, URL, else the content hash (a file, a generated model). */
export function drawingKey(ref: SessionModelRef): string {
  if (ref.kind === 'library' && ref.libraryId) return `library:${ref.libraryId}`;
  if (ref.kind === 'url' && ref.url) return `url:${ref.url}`;
  return `file:${ref.contentHash}`;
}

async function roleOf(file: File): Promise<FileRole> {
  const head = new Uint8Array(await file.slice(0, SNIFF_BYTES).arrayBuffer());
  return classifyFile(file.name, head);
}

function plural(n: number, one: string, many = `${one}s`): string {
  return `${n.toLocaleString('en-US')} ${n === 1 ? one : many}`;
}
