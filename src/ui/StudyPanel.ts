/**
 * The study mode's side panel (issue 14): participant, task, method, time limit, δ, the reference, Start/Stop,
 * Finish task, the status line, the results table and Export results; plus the toolbar's Study button. Plain DOM
 * with stable `data-testid`s and a tooltip on every control; redrawn from state by {@link StudyPanel.render},
 * reporting intents through callbacks (StudyController holds the state).
 */
import './study.css';
import type { StudyAttempt } from '../core/study/attempt';
import { QUESTIONS, type QuestionnaireAnswers } from '../core/study/questionnaire';
import {
  STUDY_METHOD_LABELS,
  STUDY_METHODS,
  STUDY_TASK_LABELS,
  STUDY_TASKS,
  type StudyMethod,
  type StudyTaskId,
} from '../core/study/tasks';

export interface StudyPanelState {
  open: boolean;
  running: boolean;
  participant: string;
  task: StudyTaskId;
  method: StudyMethod;
  timeLimitS: number;
  deltaPctD: number;
  faintOverlay: boolean;
  /** "Fault line (built in, 840 points)", "Curve curve:… (closed)", or why there is none. */
  referenceText: string;
  canUseSelected: boolean;
  status: string;
  attempts: readonly StudyAttempt[];
}

export interface StudyPanelIntents {
  toggle(): void;
  setParticipant(id: string): void;
  setTask(task: StudyTaskId): void;
  setMethod(method: StudyMethod): void;
  setTimeLimit(seconds: number): void;
  setDelta(pctD: number): void;
  setFaintOverlay(on: boolean): void;
  useSelectedCurve(): void;
  useBuiltInReference(): void;
  startStop(): void;
  finishTask(): void;
  exportResults(): void;
}

const TASK_SHORT: Record<StudyTaskId, string> = { training: 'Train', task1: 'T1', task2: 'T2' };
const METHOD_SHORT: Record<StudyMethod, string> = {
  freehand: 'FH',
  'freehand-vectorize': 'FH→V',
  'freehand-follow': 'Fol',
  tapline: 'Tap',
};

export class StudyPanel {
  readonly element: HTMLElement;
  readonly toggleButton: HTMLButtonElement;
  private readonly q: <T extends HTMLElement>(id: string) => T;

  constructor(host: HTMLElement, toolbar: HTMLElement | null, intents: StudyPanelIntents) {
    this.toggleButton = document.createElement('button');
    this.toggleButton.type = 'button';
    this.toggleButton.dataset.testid = 'study-toggle';
    this.toggleButton.textContent = 'Study';
    this.toggleButton.title = "Study mode: the paper's training task and replication tasks, timed and scored";
    this.toggleButton.setAttribute('aria-pressed', 'false');
    this.toggleButton.addEventListener('click', () => intents.toggle());
    const frame = toolbar?.querySelector('[data-testid="frame-model"]');
    if (frame) frame.after(this.toggleButton);
    else toolbar?.append(this.toggleButton);

    const el = document.createElement('aside');
    el.className = 'study-panel';
    el.dataset.testid = 'study-panel';
    el.hidden = true;
    const options = <T extends string>(values: readonly T[], labels: Record<T, string>) =>
      values.map((v) => `<option value="${v}">${labels[v]}</option>`).join('');
    el.innerHTML = `
      <header>Study</header>
      <label class="row" title="The participant's id: every attempt and answer is recorded under it">Participant
        <input type="text" data-testid="study-participant" spellcheck="false" title="The participant's id: every attempt and answer is recorded under it" /></label>
      <label class="row" title="Training: join the ten numbered dots in one stroke; Task 1: replicate the fault line; Task 2: replicate the outline">Task
        <select data-testid="study-task" title="Training: join the ten numbered dots in one stroke; Task 1: replicate the fault line; Task 2: replicate the outline">${options(STUDY_TASKS, STUDY_TASK_LABELS)}</select></label>
      <label class="row" title="How the attempt is drawn: a freehand stroke, the stroke vectorized, vectorized with Follow, or a Tapline curve">Method
        <select data-testid="study-method" title="How the attempt is drawn: a freehand stroke, the stroke vectorized, vectorized with Follow, or a Tapline curve">${options(STUDY_METHODS, STUDY_METHOD_LABELS)}</select></label>
      <label class="row" title="Training: a stroke counts as done only within this time (its own sample timestamps); 20 s in the paper">Limit (s)
        <input type="number" min="0" step="any" data-testid="study-time-limit" title="Training: a stroke counts as done only within this time (its own sample timestamps); 20 s in the paper" /></label>
      <label class="row" title="δ, % of the model diagonal D: a dot is reached, and the reference covered, within this distance of the attempt">δ (% D)
        <input type="number" min="0.01" step="any" data-testid="study-delta" title="δ, % of the model diagonal D: a dot is reached, and the reference covered, within this distance of the attempt" /></label>
      <p class="reference" data-testid="study-reference" title="What the attempts are scored against"></p>
      <div class="actions">
        <button type="button" data-testid="study-use-selected" title="Make the selected curve this task's reference (shown on the copy beside the model)">Selected curve as reference</button>
        <button type="button" data-testid="study-use-built-in" title="Go back to the built-in reference of the rock">Built-in</button>
      </div>
      <label class="check" title="Also draw the reference faintly on the drawable copy"><input type="checkbox" data-testid="study-faint" title="Also draw the reference faintly on the drawable copy" /> Faint overlay</label>
      <div class="actions">
        <button type="button" data-testid="study-start" title="Start the task: the next strokes (or Tapline curves) are the attempts">Start</button>
        <button type="button" data-testid="study-finish" title="End the task and answer the questionnaire">Finish task</button>
      </div>
      <p class="status" data-testid="study-status" aria-live="polite" title="The last attempt's result"></p>
      <div class="results-wrap">
        <table class="results" data-testid="study-results" title="One row per attempt: task, method, seconds, deviation (% D, curve if any, else stroke), coverage, training done">
          <thead><tr><th>#</th><th>Task</th><th>M</th><th>s</th><th>Dev</th><th>Cov</th><th>✓</th></tr></thead>
          <tbody></tbody>
        </table>
      </div>
      <button type="button" data-testid="study-export" title="Download every attempt and questionnaire as CSV">Export results</button>`;
    host.prepend(el);
    this.element = el;
    this.q = <T extends HTMLElement>(id: string) => el.querySelector(`[data-testid="${id}"]`) as T;
    const input = this.q<HTMLInputElement>('study-participant');
    input.addEventListener('change', () => intents.setParticipant(input.value.trim()));
    const task = this.q<HTMLSelectElement>('study-task');
    task.addEventListener('change', () => intents.setTask(task.value as StudyTaskId));
    const method = this.q<HTMLSelectElement>('study-method');
    method.addEventListener('change', () => intents.setMethod(method.value as StudyMethod));
    const limit = this.q<HTMLInputElement>('study-time-limit');
    limit.addEventListener('change', () => intents.setTimeLimit(Number(limit.value)));
    const delta = this.q<HTMLInputElement>('study-delta');
    delta.addEventListener('change', () => intents.setDelta(Number(delta.value)));
    const faint = this.q<HTMLInputElement>('study-faint');
    faint.addEventListener('change', () => intents.setFaintOverlay(faint.checked));
    this.q('study-use-selected').addEventListener('click', () => intents.useSelectedCurve());
    this.q('study-use-built-in').addEventListener('click', () => intents.useBuiltInReference());
    this.q('study-start').addEventListener('click', () => intents.startStop());
    this.q('study-finish').addEventListener('click', () => intents.finishTask());
    this.q('study-export').addEventListener('click', () => intents.exportResults());
  }

  render(s: StudyPanelState): void {
    this.element.hidden = !s.open;
    this.toggleButton.setAttribute('aria-pressed', String(s.open));
    this.toggleButton.classList.toggle('active', s.open);
    const set = (id: string, value: string) => {
      const el = this.q<HTMLInputElement>(id);
      // Not while the user types in it.
      if (document.activeElement !== el && el.value !== value) el.value = value;
    };
    set('study-participant', s.participant);
    set('study-task', s.task);
    set('study-method', s.method);
    set('study-time-limit', String(s.timeLimitS));
    set('study-delta', String(s.deltaPctD));
    this.q<HTMLInputElement>('study-faint').checked = s.faintOverlay;
    for (const id of ['study-participant', 'study-task', 'study-method', 'study-time-limit', 'study-delta'])
      this.q<HTMLInputElement>(id).disabled = s.running;
    this.q('study-reference').textContent = s.referenceText;
    this.q<HTMLButtonElement>('study-use-selected').disabled = !s.canUseSelected || s.running;
    const start = this.q<HTMLButtonElement>('study-start');
    start.textContent = s.running ? 'Stop' : 'Start';
    start.classList.toggle('active', s.running);
    this.q('study-status').textContent = s.status;
    const body = this.element.querySelector('tbody') as HTMLElement;
    body.replaceChildren(
      ...s.attempts.map((a) => {
        const tr = document.createElement('tr');
        const best = a.curve ?? a.freehand;
        const cells = [
          String(a.attempt),
          TASK_SHORT[a.task],
          METHOD_SHORT[a.method],
          (a.durationMs / 1000).toFixed(1),
          best ? best.meanPctD.toFixed(2) : '–',
          best ? `${(100 * best.coverage).toFixed(0)}%` : '–',
          a.done === null ? '' : a.done ? '✓' : '✗',
        ];
        for (const c of cells) {
          const td = document.createElement('td');
          td.textContent = c;
          tr.append(td);
        }
        tr.title = `${a.participant} · ${STUDY_TASK_LABELS[a.task]} · ${STUDY_METHOD_LABELS[a.method]}${a.note ? ` · ${a.note}` : ''}`;
        tr.dataset.testid = 'study-result-row';
        return tr;
      }),
    );
  }
}

/**
 * The questionnaire after a task: the paper's three 1–5 ratings and a note, in a small dialog. Resolves the
 * answers, or null when skipped.
 */
export class QuestionnaireDialog {
  private readonly dialog: HTMLDialogElement;
  private resolve:
    | ((answers: Omit<QuestionnaireAnswers, 'participant' | 'task' | 'answeredAt'> | null) => void)
    | null = null;

  constructor(host: HTMLElement) {
    this.dialog = document.createElement('dialog');
    this.dialog.className = 'study-questionnaire';
    this.dialog.dataset.testid = 'study-questionnaire';
    const groups = QUESTIONS.map(
      (q) => `
        <fieldset title="${q.text}">
          <legend>${q.label}</legend>
          <p class="hint">${q.text}</p>
          <div class="scale">
            <span class="hint">1 ${q.low}</span>
            ${[1, 2, 3, 4, 5]
              .map(
                (v) =>
                  `<label title="${v}${v === 1 ? ` (${q.low})` : v === 5 ? ` (${q.high})` : ''}"><input type="radio" name="q-${q.id}" value="${v}" data-testid="study-q-${q.id}-${v}" title="${v}" />${v}</label>`,
              )
              .join('')}
            <span class="hint">5 ${q.high}</span>
          </div>
        </fieldset>`,
    ).join('');
    this.dialog.innerHTML = `
      <form method="dialog">
        <h2 data-testid="study-q-title">Questionnaire</h2>
        ${groups}
        <label class="note" title="Anything else: most useful or lacking tools, what felt intuitive or hard, suggestions">Note
          <textarea rows="3" data-testid="study-q-note" title="Anything else: most useful or lacking tools, what felt intuitive or hard, suggestions"></textarea></label>
        <div class="buttons">
          <button type="button" data-testid="study-q-save" title="Save the answers with the results">Save answers</button>
          <button type="button" data-testid="study-q-skip" title="Close without answering (nothing is recorded)">Skip</button>
        </div>
      </form>`;
    host.append(this.dialog);
    const q = (id: string) => this.dialog.querySelector(`[data-testid="${id}"]`) as HTMLElement;
    q('study-q-save').addEventListener('click', () => {
      const rating = (id: string) => {
        const checked = this.dialog.querySelector<HTMLInputElement>(`input[name="q-${id}"]:checked`);
        return checked ? Number(checked.value) : null;
      };
      this.close({
        responsiveness: rating('responsiveness'),
        editing: rating('editing'),
        detail: rating('detail'),
        note: (q('study-q-note') as HTMLTextAreaElement).value.trim(),
      });
    });
    q('study-q-skip').addEventListener('click', () => this.close(null));
    this.dialog.addEventListener('cancel', () => this.close(null));
  }

  /** Opens it blank for `title` ("Task 1 — P03"). */
  ask(title: string): Promise<Omit<QuestionnaireAnswers, 'participant' | 'task' | 'answeredAt'> | null> {
    this.close(null);
    (this.dialog.querySelector('form') as HTMLFormElement).reset();
    (this.dialog.querySelector('[data-testid="study-q-title"]') as HTMLElement).textContent = `Questionnaire: ${title}`;
    // Non-modal: the view stays usable behind it (an XR user answers after the session).
    this.dialog.show();
    return new Promise((resolve) => {
      this.resolve = resolve;
    });
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  private close(answers: Omit<QuestionnaireAnswers, 'participant' | 'task' | 'answeredAt'> | null): void {
    const resolve = this.resolve;
    this.resolve = null;
    if (this.dialog.open) this.dialog.close();
    resolve?.(answers);
  }
}
