/**
 * Study mode (issue 14, the paper's user study): runs the training task and the two replication tasks, turns
 * each finished stroke (or Tapline curve) into a scored attempt, asks the questionnaire after each task, and
 * autosaves attempts and answers after every one of them. The scene part is ReferenceView; the scores and the
 * formats are core/study; this class connects them to the drawing, the panel, the XR panel and the QA handle.
 */
import { Vector3 } from 'three';
import type { DiffSource } from '../core/document/DrawingDocument';
import type { DocumentDiff } from '../core/document/diff';
import type { CurveId, StrokeId } from '../core/document/ids';
import type { CurveRecord, StrokeRecord } from '../core/document/records';
import { S, SAMPLE_STRIDE } from '../core/document/samples';
import { boundsDiagonal } from '../core/model/inspectMesh';
import {
  attemptShortStatus,
  attemptStatus,
  dotsReference,
  type StudyAttempt,
  scoreStudyAttempt,
} from '../core/study/attempt';
import { writeStudyResultsCsv } from '../core/study/resultsCsv';
import {
  type CustomReference,
  emptyStudyState,
  parseStudyState,
  type StudySettings,
  type StudyState,
  StudyStateError,
  serializeStudyState,
} from '../core/study/studyState';
import {
  dotsAlong,
  projectOntoSurface,
  STUDY_METHOD_LABELS,
  STUDY_METHODS,
  STUDY_TASK_LABELS,
  STUDY_TASKS,
  type StudyLayout,
  type StudyMethod,
  type StudyReference,
  type StudyTaskId,
} from '../core/study/tasks';
import type { LoadedModel } from '../scene/loading/loadModel';
import { ReferenceView } from '../scene/study/ReferenceView';
import type { Viewer } from '../scene/Viewer';
import { STUDY_KEY, type StudyStorage } from '../storage/StudyStore';
import type { StudyTruthRequest, StudyTruthResult } from '../workers/studyTruth.worker';
import { WorkerClient } from '../workers/WorkerClient';
import type { AppShell } from './AppShell';
import type { DrawingController, DrawingState, ModelSession } from './DrawingController';
import { downloadBlob } from './download';
import type { ModelController } from './ModelController';
import { QuestionnaireDialog, StudyPanel, type StudyPanelIntents } from './StudyPanel';

/** What the QA handle reports (`state().study`). */
export interface QAStudyState {
  /** Study mode is shown (the copy beside the model). */
  open: boolean;
  /** A task is running: the next strokes are attempts. */
  active: boolean;
  task: StudyTaskId;
  participant: string;
  method: StudyMethod;
  timeLimitMs: number;
  deltaPctD: number;
  faintOverlay: boolean;
  /**
   * `sample`: at most 64 of its points, evenly picked in order (model space), to aim at; `points`: all of them
   * (what attempts are scored against); `curveId`: the curve a `curve` reference was copied from.
   */
  reference: {
    kind: string;
    pointCount: number;
    closed: boolean;
    curveId: string | null;
    sample: [number, number, number][];
    points: number[];
  } | null;
  /** Curves hidden in the drawable view while study mode is open (the custom references' curves). */
  hiddenCurveIds: string[];
  /** The saved study was read (Start is refused before). */
  restored: boolean;
  /** The XR panel's short status. */
  shortStatus: string;
  /** The training dots, model space, in their order; null when the model has none. */
  dots: [number, number, number][] | null;
  /** Model-space offset of the reference copy from the drawable model. */
  copyOffset: [number, number, number] | null;
  attempts: StudyAttempt[];
  answers: StudyState['answers'];
  status: string;
  /** The built-in references are being computed (worker). */
  computing: boolean;
  /** The questionnaire dialog is open. */
  questionnaireOpen: boolean;
}

/** What the XR panel's Study row shows and does. */
export interface XrStudyHook {
  /** `status` is the short one (the panel's label is narrow); state().study.status has the full line. */
  xrState(): { task: StudyTaskId; method: StudyMethod; running: boolean; status: string };
  xrPress(id: string): void;
}

/** What an attempt is scored with, taken when its stroke (or Tapline curve) ended. */
interface AttemptContext {
  model: LoadedModel;
  session: ModelSession;
  settings: Omit<StudySettings, 'customReferences'>;
  reference: StudyReference;
  dots: Float64Array | null;
  /** Tapline: when the task started or the previous attempt ended, ms since the epoch. */
  since: number;
}

/** Reference points are laid onto the mesh from this far at most, as a fraction of D. */
const PROJECT_FRACTION = 0.02;

export class StudyController implements XrStudyHook {
  private state: StudyState = emptyStudyState();
  private open = false;
  private running = false;
  private status = 'Choose a task and press Start.';
  /** The XR panel's version of {@link status}. */
  private shortStatus = 'Ready';
  /** The saved study was read (or there was none): attempts before that would be overwritten by it. */
  private isRestored = false;
  /** Attempts are scored one after the other, in the order their strokes ended. */
  private attemptQueue: Promise<void> = Promise.resolve();
  /** Whether Vectorize runs (from the drawing's state); attempts wait for it rather than be refused. */
  private vectorizerBusy = false;
  private readonly vectorizerIdle: (() => void)[] = [];
  private selectedCurveId: string | null = null;
  /** Each built-in reference request's id: an answer to an older one is ignored. */
  private layoutRequest = 0;
  /** Copies of the custom references' points, by reference (the saved state keeps them as plain arrays). */
  private readonly customPoints = new WeakMap<CustomReference, Float64Array>();
  private readonly onDrawingState = (state: DrawingState) => {
    this.vectorizerBusy = state.vector.vectorizing;
    if (!this.vectorizerBusy) for (const resolve of this.vectorizerIdle.splice(0)) resolve();
    // Only a new selection changes the panel ("Selected curve as reference"); every refresh would be wasteful.
    const selected = state.vector.selected?.id ?? null;
    if (selected === this.selectedCurveId) return;
    this.selectedCurveId = selected;
    this.render();
  };
  private view: ReferenceView | null = null;
  private model: LoadedModel | null = null;
  /** The built-in references of the current model (the generated rock), laid onto its mesh; null otherwise. */
  private layout: StudyLayout | null = null;
  private layoutFor: LoadedModel | null = null;
  private computing = false;
  /** Start was pressed while computing: the task starts when the references arrive. */
  private startWhenReady = false;
  /** Job ids, crash recovery (a new worker on the next try) and disposal: the app's one worker client. */
  private readonly truthWorker = new WorkerClient<StudyTruthRequest, StudyTruthResult>(
    'The study reference worker',
    () => new Worker(new URL('../workers/studyTruth.worker.ts', import.meta.url), { type: 'module' }),
    true, // asked once per model: it ends when idle
  );
  private unsubscribeDoc: () => void = () => {};
  /** When the running task started or the last attempt ended (Tapline durations), ms since the epoch. */
  private since = 0;
  private readonly panel: StudyPanel;
  private readonly questionnaire: QuestionnaireDialog;
  private storage: StudyStorage | null = null;
  /** Resolves once the saved study was read (attempts before that would race the restore). */
  readonly restored: Promise<void>;

  constructor(
    private readonly viewer: Viewer,
    private readonly drawing: DrawingController,
    private readonly models: ModelController,
    private readonly shell: AppShell,
    toolbar: HTMLElement | null,
    storage: Promise<StudyStorage | null>,
  ) {
    const intents: StudyPanelIntents = {
      toggle: () => this.setOpen(!this.open),
      setParticipant: (id) =>
        this.unlessRunning() && this.changeSettings({ participant: id || this.state.settings.participant }),
      setTask: (task) => this.setTask(task),
      setMethod: (method) => this.setMethod(method),
      setTimeLimit: (seconds) => {
        if (!this.unlessRunning()) return;
        if (Number.isFinite(seconds) && seconds >= 0) this.changeSettings({ timeLimitMs: seconds * 1000 });
        else this.refuse('The time limit must be a number of seconds ≥ 0.');
      },
      setDelta: (pct) => {
        if (!this.unlessRunning()) return;
        if (Number.isFinite(pct) && pct > 0 && pct <= 10) this.changeSettings({ deltaPctD: pct });
        else this.refuse('δ must be between 0 and 10 % of the model diagonal.');
      },
      setFaintOverlay: (on) => this.changeSettings({ faintOverlay: on }),
      useSelectedCurve: () => this.unlessRunning() && this.useSelectedCurve(),
      useBuiltInReference: () => {
        if (!this.unlessRunning()) return;
        const refs = { ...this.state.settings.customReferences };
        delete refs[this.state.settings.task];
        this.changeSettings({ customReferences: refs });
      },
      startStop: () => (this.running ? this.stop('Stopped.') : this.start()),
      finishTask: () => void this.finishTask(),
      exportResults: () => this.exportResults(),
    };
    this.panel = new StudyPanel(shell.panelHost, toolbar, intents);
    this.questionnaire = new QuestionnaireDialog(document.body);
    drawing.stateListeners.add(this.onDrawingState);
    this.restored = storage.then(async (s) => {
      this.storage = s;
      if (!s) {
        this.shell.showMessage(
          'warning',
          'Study results cannot be autosaved in this browser: export them after each participant.',
        );
        return;
      }
      const text = await s.load(STUDY_KEY).catch(() => null);
      if (text === null) return;
      try {
        const notes: string[] = [];
        this.state = parseStudyState(text, notes);
        if (notes.length) this.shell.showMessage('warning', `Study restored, but ${notes.join('; ')}.`);
      } catch (error) {
        // Not loaded, and kept aside (never overwritten): nothing of the earlier participants is lost.
        const backup = `study:broken:${Date.now()}`;
        await s.save(backup, text).catch(() => {});
        const why = error instanceof StudyStateError ? error.message : String(error);
        this.shell.showMessage(
          'warning',
          `The saved study could not be restored (${why}); it is kept as "${backup}" and a new study starts.`,
        );
      }
    });
    void this.restored
      .catch(() => {})
      .then(() => {
        this.isRestored = true;
        this.updateScene();
        this.render();
      });
    this.render();
  }

  dispose(): void {
    this.drawing.stateListeners.delete(this.onDrawingState);
    this.unsubscribeDoc();
    this.disposeView();
    this.truthWorker.dispose();
  }

  /** A new model: the study scene is rebuilt on it (or goes), and its built-in references are computed. */
  setModel(model: LoadedModel): void {
    if (this.running) this.stop('Stopped: another model was opened.');
    this.disposeView();
    this.model = model;
    // An answer still on its way is for the old model.
    this.layoutRequest++;
    this.computing = false;
    this.layout = null;
    this.layoutFor = null;
    this.unsubscribeDoc();
    const doc = this.drawing.session?.doc;
    this.unsubscribeDoc = doc ? doc.subscribe((diff, source) => this.onDiff(diff, source)) : () => {};
    if (this.open) this.showScene();
    this.render();
  }

  setOpen(open: boolean): void {
    if (open === this.open) return;
    this.open = open;
    if (!open) {
      if (this.running) this.stop('Stopped: study mode closed.');
      this.disposeView();
      this.hideReferenceCurves();
    } else this.showScene();
    this.render();
  }

  // ---- XR panel ----

  xrState(): { task: StudyTaskId; method: StudyMethod; running: boolean; status: string } {
    const s = this.state.settings;
    return { task: s.task, method: s.method, running: this.running, status: this.shortStatus };
  }

  xrPress(id: string): void {
    if (id === 'study-task') {
      if (this.running) return;
      const i = STUDY_TASKS.indexOf(this.state.settings.task);
      this.setOpen(true);
      this.setTask(STUDY_TASKS[(i + 1) % STUDY_TASKS.length]);
    } else if (id === 'study-method') {
      if (this.running) return;
      const i = STUDY_METHODS.indexOf(this.state.settings.method);
      this.setMethod(STUDY_METHODS[(i + 1) % STUDY_METHODS.length]);
    } else if (id === 'study-start') {
      this.setOpen(true);
      if (this.running) this.stop('Stopped.');
      else this.start();
    } else if (id === 'study-finish') void this.finishTask();
  }

  // ---- QA ----

  qaState(): QAStudyState {
    const s = this.state.settings;
    const ref = this.open ? this.reference() : null;
    const dots = this.open ? this.dots() : null;
    const dotList: [number, number, number][] | null = dots
      ? Array.from({ length: dots.length / 3 }, (_, i) => [dots[3 * i], dots[3 * i + 1], dots[3 * i + 2]])
      : null;
    const o = this.view?.offset;
    return {
      open: this.open,
      active: this.running,
      task: s.task,
      participant: s.participant,
      method: s.method,
      timeLimitMs: s.timeLimitMs,
      deltaPctD: s.deltaPctD,
      faintOverlay: s.faintOverlay,
      reference: ref
        ? {
            kind: ref.kind,
            pointCount: ref.points.length / 3,
            closed: ref.closed,
            curveId: ref.curveId,
            sample: sampleOf(ref.points, 64),
            points: Array.from(ref.points),
          }
        : null,
      hiddenCurveIds: this.hiddenCurveIds(),
      restored: this.isRestored,
      shortStatus: this.shortStatus,
      dots: s.task === 'training' ? dotList : null,
      copyOffset: o ? [o.x, o.y, o.z] : null,
      attempts: structuredClone(this.state.attempts),
      answers: structuredClone(this.state.answers),
      status: this.status,
      computing: this.computing,
      questionnaireOpen: this.questionnaire.isOpen,
    };
  }

  // ---- tasks ----

  private start(): boolean {
    const s = this.state.settings;
    if (!this.drawing.session || !this.model) return this.refuse('Open a model first.');
    if (this.drawing.readOnly) return this.refuse('This drawing is read-only here: the study cannot record attempts.');
    // The saved study replaces the state when it arrives: attempts made before would be lost.
    if (!this.isRestored) return this.refuse('The saved study is still being restored: press Start again in a moment.');
    if (s.task === 'training' ? !this.dots() : !this.reference()) {
      // Not computed yet, or the worker failed: ask (again); the task starts when the references arrive.
      if (!this.computing && this.layoutFor === null && this.open) this.requestLayout(this.model);
      if (this.computing) {
        // Pressed while the rock's traces are computed (study mode just opened, as from the XR panel): it starts then.
        this.startWhenReady = true;
        this.setStatus('Starting once the references are computed…', 'Computing…');
        this.render();
        return false;
      }
      return this.refuse(
        `${STUDY_TASK_LABELS[s.task]} has no reference on this model: select a curve and press "Selected curve as reference".`,
        'No reference',
      );
    }
    this.running = true;
    this.since = Date.now();
    // The method's tool: Tapline draws in vector mode; everything else (and the training) with the brush.
    this.drawing.setToolMode(s.method === 'tapline' && s.task !== 'training' ? 'vector' : 'freehand');
    this.setStatus(
      s.task === 'training'
        ? `Training: join dots 1–10 in one stroke within ${(s.timeLimitMs / 1000).toFixed(1)} s.`
        : `${STUDY_TASK_LABELS[s.task]}: replicate the reference on the model (${s.method === 'tapline' ? 'a Tapline curve' : 'one stroke'}).`,
      'Go: draw',
    );
    this.render();
    return true;
  }

  private stop(status: string): void {
    this.running = false;
    this.startWhenReady = false;
    this.setStatus(status, 'Stopped');
    this.render();
  }

  /** Ends the task and asks the questionnaire; the answers join the results. */
  private async finishTask(): Promise<void> {
    const s = this.state.settings;
    this.running = false;
    this.setStatus(`${STUDY_TASK_LABELS[s.task]} finished: questionnaire.`, 'Questionnaire');
    this.render();
    const participant = s.participant;
    const task = s.task;
    const answers = await this.questionnaire.ask(`${STUDY_TASK_LABELS[task]} — ${participant}`);
    if (!answers) {
      this.setStatus(`${STUDY_TASK_LABELS[task]} finished (questionnaire skipped).`, 'Finished');
      this.render();
      return;
    }
    this.state.answers.push({ participant, task, ...answers, answeredAt: Date.now() });
    this.setStatus(`${STUDY_TASK_LABELS[task]} finished: answers saved.`, 'Answers saved');
    void this.save();
    this.render();
  }

  private onDiff(diff: DocumentDiff, source: DiffSource): void {
    if (!this.running || source !== 'user') return;
    const s = this.state.settings;
    const added = Object.values(diff.added);
    // An eraser stroke's curve pieces arrive with it: neither is an attempt.
    if (added.some((r) => r.typeName === 'stroke' && r.erase)) return;
    const tapline = s.method === 'tapline' && s.task !== 'training';
    const curve = tapline
      ? added.find((r): r is CurveRecord => r.typeName === 'curve' && r.sourceStrokeId === null)
      : undefined;
    const stroke = tapline ? undefined : added.find((r): r is StrokeRecord => r.typeName === 'stroke');
    if (!curve && !stroke) return;
    // Everything the attempt is scored with is taken now, at the stroke's end: later changes are not its own.
    const context = this.attemptContext();
    if (!context) return;
    this.since = Date.now();
    const run = () => (stroke ? this.strokeAttempt(stroke, context) : this.recordAttempt(context, null, curve ?? null));
    // One after the other: a second attempt's vectorize waits for the first's, and attempts keep their order.
    this.attemptQueue = this.attemptQueue.then(run).catch((error: unknown) => {
      this.refuse(`The attempt could not be recorded: ${(error as Error)?.message ?? error}`);
    });
  }

  private attemptContext(): AttemptContext | null {
    const model = this.model;
    const session = this.drawing.session;
    if (!model || !session) return null;
    const { customReferences: _, ...settings } = this.state.settings;
    const training = settings.task === 'training';
    const dots = training ? this.dots() : null;
    const reference = training ? (dots ? dotsReference(dots) : null) : this.reference();
    if (!reference) return null;
    return { model, session, settings, reference, dots, since: this.since };
  }

  /** Resolves once no Vectorize runs (CurveActions refuses a second one while one does). */
  private vectorizerFree(): Promise<void> {
    if (!this.vectorizerBusy) return Promise.resolve();
    return new Promise((resolve) => this.vectorizerIdle.push(resolve));
  }

  private async strokeAttempt(stroke: StrokeRecord, context: AttemptContext): Promise<void> {
    const method = context.settings.method;
    if (method === 'freehand' || method === 'tapline' || context.settings.task === 'training')
      return this.recordAttempt(context, stroke, null);
    this.setStatus('Vectorizing the attempt…', 'Vectorizing…');
    this.render();
    await this.vectorizerFree();
    if (!this.stillCurrent(context)) return;
    // Vectorize with Follow on or off as the method says; the setting is read when the job starts.
    const follow = this.drawing.follow.settings;
    const before = follow.enabled;
    follow.enabled = method === 'freehand-follow';
    const job = this.drawing.curveActions.vectorize([stroke.id as StrokeId]);
    follow.enabled = before;
    const ids = await job.catch(() => [] as CurveId[]);
    if (!this.stillCurrent(context)) return;
    const curve = ids.length ? (context.session.doc.getCurve(ids[0]) ?? null) : null;
    this.recordAttempt(context, stroke, curve);
  }

  /** False, and says so, when another model (or drawing) came since the attempt's stroke ended. */
  private stillCurrent(context: AttemptContext): boolean {
    if (this.model === context.model && this.drawing.session === context.session) return true;
    this.setStatus('An attempt was dropped: another model was opened before it was scored.', 'Attempt dropped');
    this.render();
    return false;
  }

  private recordAttempt(context: AttemptContext, stroke: StrokeRecord | null, curve: CurveRecord | null): void {
    if (!this.stillCurrent(context)) return;
    const s = context.settings;
    const training = s.task === 'training';
    const number = this.state.attempts.filter((a) => a.participant === s.participant && a.task === s.task).length + 1;
    let attempt: StudyAttempt;
    try {
      attempt = scoreStudyAttempt({
        participant: s.participant,
        task: s.task,
        method: s.method,
        attempt: number,
        reference: context.reference,
        dots: context.dots,
        modelDiagonal: boundsDiagonal(context.model.bounds),
        deltaPctD: s.deltaPctD,
        timeLimitMs: s.timeLimitMs,
        startedAt: stroke?.createdAt ?? curve?.createdAt ?? Date.now(),
        stroke: stroke ? strokePointsAndTimes(stroke) : null,
        curve: curve ? { id: curve.id, points: curve.points, keys: curve.keys, closed: curve.closed } : null,
        durationMs: stroke ? undefined : Math.max(0, (curve?.createdAt ?? Date.now()) - context.since),
      });
    } catch (error) {
      this.refuse(`The attempt could not be scored: ${(error as Error).message}`, 'Not scored');
      return;
    }
    this.state.attempts.push(attempt);
    this.setStatus(attemptStatus(attempt), attemptShortStatus(attempt));
    if (training && attempt.done && this.state.settings.task === 'training') this.running = false;
    void this.save();
    this.render();
  }

  // ---- references ----

  /** True when no task runs; else refuses (the inputs are locked while one does). */
  private unlessRunning(): boolean {
    return this.running
      ? this.refuse('Stop the task first: its settings are locked while it runs.', 'Stop first')
      : true;
  }

  private setTask(task: StudyTaskId): void {
    if (this.running) return;
    this.changeSettings({ task });
    this.setStatus(`${STUDY_TASK_LABELS[task]}: press Start.`, 'Press Start');
    this.render();
  }

  private setMethod(method: StudyMethod): void {
    if (!this.unlessRunning()) return;
    this.changeSettings({ method });
    this.setStatus(`Method: ${STUDY_METHOD_LABELS[method]}. Press Start.`, 'Press Start');
    this.render();
  }

  /**
   * Copies the selected curve's points into the study as this task's reference, and hides the curve in the
   * drawable view while study mode is open: editing or erasing it later does not change the reference.
   */
  private useSelectedCurve(): boolean {
    const tool = this.drawing.vectorTool;
    const curve = tool?.selectedCurve();
    if (!curve || curve.points.length < 6) return this.refuse('Select a curve first (Vector tool: tap it).');
    if (!this.model) return this.refuse('Open a model first.');
    const copy: CustomReference = {
      curveId: curve.id,
      modelHash: this.model.contentHash,
      points: Array.from(openPoints(curve)),
      closed: curve.closed,
    };
    this.changeSettings({
      customReferences: { ...this.state.settings.customReferences, [this.state.settings.task]: copy },
    });
    // Its handles would still show (and invite editing) on the hidden curve.
    tool?.select(null);
    this.setStatus(`${STUDY_TASK_LABELS[this.state.settings.task]}: the curve is the reference now.`, 'Reference set');
    this.render();
    return true;
  }

  /** The running task's reference: a curve made the reference, else the built-in one. */
  private reference(task = this.state.settings.task): StudyReference | null {
    const custom = this.customReference(task);
    if (custom) return custom;
    if (task === 'training') return this.dots() ? dotsReference(this.dots() as Float64Array) : null;
    if (!this.layout) return null;
    return task === 'task1' ? this.layout.fault : this.layout.outline;
  }

  private dots(): Float64Array | null {
    const custom = this.customReference('training');
    if (custom) return dotsAlong(custom.points);
    return this.layout?.dots ?? null;
  }

  private customReference(task: StudyTaskId): StudyReference | null {
    const ref = this.state.settings.customReferences[task];
    if (!ref || ref.modelHash !== this.model?.contentHash) return null;
    let points = this.customPoints.get(ref);
    if (!points) {
      points = Float64Array.from(ref.points);
      this.customPoints.set(ref, points);
    }
    return { kind: 'curve', points, closed: ref.closed, curveId: ref.curveId };
  }

  /** The custom references' curves, hidden in the drawable view while study mode is open. */
  private hiddenCurveIds(): string[] {
    if (!this.open) return [];
    const hash = this.model?.contentHash;
    const refs = Object.values(this.state.settings.customReferences).filter((r) => r.modelHash === hash);
    return [...new Set(refs.map((r) => r.curveId))];
  }

  private hideReferenceCurves(): void {
    this.drawing.session?.curves.setHidden(this.hiddenCurveIds() as CurveId[]);
  }

  private showScene(): void {
    const model = this.model;
    if (!model || this.view) return;
    const right = new Vector3(1, 0, 0).applyQuaternion(this.viewer.camera.quaternion);
    // Into model space (the model may be rotated by the XR placement).
    model.root.updateMatrixWorld(true);
    const toModel = model.root.matrixWorld.clone().invert();
    right.transformDirection(toModel);
    this.view = new ReferenceView(model, right);
    this.updateScene();
    if (!this.viewer.inXr) this.view.frameBoth(this.viewer.camera, this.viewer.controls);
    this.requestLayout(model);
    this.viewer.requestRender();
  }

  private updateScene(): void {
    this.hideReferenceCurves();
    const view = this.view;
    const model = this.model;
    if (!view || !model) return;
    const s = this.state.settings;
    const ref = s.task === 'training' ? null : this.reference();
    view.setReference(ref?.points ?? null, ref?.closed ?? false, s.faintOverlay);
    const dots = s.task === 'training' ? this.dots() : null;
    view.setDots(dots, (s.deltaPctD / 100) * boundsDiagonal(model.bounds));
    this.viewer.requestRender();
  }

  /** The generated rock's built-in references, computed in a worker once per model. */
  private requestLayout(model: LoadedModel): void {
    if (this.layoutFor === model) return;
    const source = this.models.currentSource;
    if (model.format !== 'generated' || source?.kind !== 'generated') return;
    this.layoutFor = model;
    this.computing = true;
    const id = ++this.layoutRequest;
    this.truthWorker.run({ options: source.options ?? {}, bounds: model.bounds }).then(
      (layout) => {
        // An answer to an older request (another model, or one asked before a retry) is not this model's.
        if (id !== this.layoutRequest || this.model !== model) return;
        this.computing = false;
        if (layout) this.layout = this.laidOnMesh(layout);
        this.updateScene();
        this.render();
        if (this.startWhenReady && this.open) {
          this.startWhenReady = false;
          this.start();
        }
      },
      (error: Error) => {
        // The job threw, or the worker itself failed (the client starts a new one on the next try).
        if (id !== this.layoutRequest || this.model !== model) return;
        this.computing = false;
        this.layoutFor = null;
        this.startWhenReady = false;
        this.refuse(
          `The rock's references could not be computed: ${error.message}. Press Start to try again.`,
          'No reference',
        );
        this.updateScene();
        this.render();
      },
    );
  }

  /** The truth lies on the analytic rock; the mesh is a little off it: every point moves onto the mesh. */
  private laidOnMesh(layout: StudyLayout): StudyLayout {
    const session = this.drawing.session;
    if (!session) return layout;
    const max = PROJECT_FRACTION * session.diagonal;
    const on = (points: Float64Array) => projectOntoSurface(points, session.surface, max);
    return {
      fault: { ...layout.fault, points: on(layout.fault.points) },
      outline: { ...layout.outline, points: on(layout.outline.points) },
      dots: on(layout.dots),
    };
  }

  private disposeView(): void {
    this.view?.dispose();
    this.view = null;
    this.viewer.requestRender();
  }

  // ---- settings, saving, results ----

  private changeSettings(changes: Partial<StudyState['settings']>): void {
    Object.assign(this.state.settings, changes);
    this.updateScene();
    void this.save();
    this.render();
  }

  private async save(): Promise<void> {
    await this.restored;
    const storage = this.storage;
    if (!storage) return;
    try {
      await storage.save(STUDY_KEY, serializeStudyState(this.state));
    } catch (error) {
      this.shell.showMessage(
        'warning',
        `Study results not autosaved (${(error as Error)?.message ?? error}): export them (Export results) to keep them.`,
      );
    }
  }

  private exportResults(): boolean {
    if (this.state.attempts.length === 0 && this.state.answers.length === 0)
      return this.refuse('No results yet: nothing to export.');
    const csv = writeStudyResultsCsv(this.state.attempts, this.state.answers);
    const stamp = new Date().toISOString().slice(0, 19).replace(/[:T]/g, '-');
    downloadBlob(new Blob([csv], { type: 'text/csv' }), `study-results-${stamp}.csv`);
    return true;
  }

  /** Says why something was refused, in the status line and a message; false, for `return this.refuse(…)`. */
  private refuse(message: string, short = 'See the page'): false {
    this.setStatus(message, short);
    this.shell.showMessage('warning', `Study: ${message}`);
    this.render();
    return false;
  }

  /** The status line, and its short form for the XR panel's narrow label. */
  private setStatus(full: string, short: string): void {
    this.status = full;
    this.shortStatus = short;
  }

  private render(): void {
    const s = this.state.settings;
    const ref = this.reference();
    const selected = this.drawing.vectorTool?.selectedCurve();
    this.panel.render({
      open: this.open,
      running: this.running,
      participant: s.participant,
      task: s.task,
      method: s.method,
      timeLimitS: s.timeLimitMs / 1000,
      deltaPctD: s.deltaPctD,
      faintOverlay: s.faintOverlay,
      referenceText: this.referenceText(ref),
      canUseSelected: !!selected,
      status: this.status,
      attempts: this.state.attempts,
    });
    // The XR panel mirrors the drawing's state listeners: a refresh carries the study's status there too.
    if (this.viewer.inXr) this.drawing.refresh();
  }

  private referenceText(ref: StudyReference | null): string {
    if (this.computing) return 'Reference: computing the rock’s traces…';
    if (!ref) return 'No reference on this model: select a curve, then "Selected curve as reference".';
    const what =
      ref.kind === 'curve'
        ? `curve ${ref.curveId}`
        : ref.kind === 'dots'
          ? 'ten dots (built in)'
          : ref.kind === 'fault'
            ? 'the fault line (built in)'
            : 'a stratum outline (built in)';
    return `Reference: ${what}, ${ref.points.length / 3} points${ref.closed ? ', closed' : ''}.`;
  }
}

/** At most `count` points of a polyline, evenly picked in order, the first and last included. */
function sampleOf(points: Float64Array, count: number): [number, number, number][] {
  const n = points.length / 3;
  const m = Math.min(n, count);
  return Array.from({ length: m }, (_, k) => {
    const i = m > 1 ? Math.round((k * (n - 1)) / (m - 1)) : 0;
    return [points[3 * i], points[3 * i + 1], points[3 * i + 2]];
  });
}

/** A stroke's surface points (xyz stride 3) and each sample's time since the stroke started, ms. */
function strokePointsAndTimes(stroke: StrokeRecord): { id: string; points: Float64Array; timesMs: Float64Array } {
  const n = stroke.samples.length / SAMPLE_STRIDE;
  const points = new Float64Array(3 * n);
  const timesMs = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    const b = i * SAMPLE_STRIDE;
    points[3 * i] = stroke.samples[b + S.px];
    points[3 * i + 1] = stroke.samples[b + S.py];
    points[3 * i + 2] = stroke.samples[b + S.pz];
    timesMs[i] = stroke.samples[b + S.t];
  }
  return { id: stroke.id, points, timesMs };
}

/** A curve's points without the repeated first point of a closed curve (references never repeat it). */
function openPoints(curve: CurveRecord): Float64Array {
  return curve.closed && curve.points.length >= 6 ? curve.points.slice(0, curve.points.length - 3) : curve.points;
}
