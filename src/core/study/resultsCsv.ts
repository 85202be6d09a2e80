/**
 * The study's results as CSV: one `attempt` row per attempt and one `questionnaire` row per answered
 * questionnaire, in one table (a spreadsheet filters on the `row` column). The project's CSV conventions, as in
 * metrics.csv: numbers in full (shortest round-trip form), null as an empty cell, booleans true/false, "\n"
 * line endings, a field quoted only when it holds a comma, a quote or a line break; parsed with papaparse.
 * Typed text (participant ids, notes) that a spreadsheet would take for a formula (= + - @, tab, CR first) is
 * written after a single quote ', as is text that starts with one; the parser takes that quote off again.
 * Pure.
 */
import Papa from 'papaparse';
import { CsvFormatError } from '../csv/CsvFormatError';
import { escapeFormula, unescapeFormula } from '../csv/formulaCells';
import { quoteField } from '../csv/writeStrokesCsv';
import type { StageScore, StudyAttempt } from './attempt';
import { isRating, type QuestionnaireAnswers } from './questionnaire';
import { type ReferenceKind, STUDY_METHODS, STUDY_TASKS, type StudyMethod, type StudyTaskId } from './tasks';

const STAGE_FIELDS = [
  'meanPctD',
  'maxPctD',
  'coverage',
  'smoothMeanDeg',
  'smoothStdDeg',
  'pointCount',
  'bytes',
] as const satisfies readonly (keyof StageScore)[];
const STAGE_COLUMNS = ['mean_pct_d', 'max_pct_d', 'coverage', 'smooth_mean_deg', 'smooth_std_deg', 'points', 'bytes'];

export const RESULTS_COLUMNS = [
  'row',
  'participant',
  'task',
  'method',
  'attempt',
  'stroke_id',
  'curve_id',
  'started_at',
  'duration_ms',
  'time_limit_ms',
  'delta_pct_d',
  'done',
  'dots_reached',
  'note',
  'reference_kind',
  'reference_points',
  'reference_closed',
  ...STAGE_COLUMNS.map((c) => `freehand_${c}`),
  ...STAGE_COLUMNS.map((c) => `curve_${c}`),
  'responsiveness',
  'editing',
  'detail',
  'answered_at',
] as const;

type Cell = string | number | boolean | null;

function cell(value: Cell): string {
  if (value === null) return '';
  if (typeof value === 'number') {
    if (!Number.isFinite(value)) throw new Error(`writeStudyResultsCsv: ${value} cannot be written`);
    return String(value);
  }
  if (typeof value === 'boolean') return value ? 'true' : 'false';
  return quoteField(value);
}

const typed = (text: string | null): string | null => (text === null ? null : escapeFormula(text));

function stageCells(s: StageScore | null): Cell[] {
  return STAGE_FIELDS.map((f) => (s ? s[f] : null));
}

/** The results table: attempts in their order, then the questionnaires. */
export function writeStudyResultsCsv(
  attempts: readonly StudyAttempt[],
  answers: readonly QuestionnaireAnswers[],
): string {
  const lines = [RESULTS_COLUMNS.join(',')];
  for (const a of attempts) {
    const cells: Cell[] = [
      'attempt',
      typed(a.participant),
      a.task,
      a.method,
      a.attempt,
      a.strokeId,
      a.curveId,
      a.startedAt,
      a.durationMs,
      a.timeLimitMs,
      a.deltaPctD,
      a.done,
      a.dotsReached,
      typed(a.note),
      a.referenceKind,
      a.referencePoints,
      a.referenceClosed,
      ...stageCells(a.freehand),
      ...stageCells(a.curve),
      null,
      null,
      null,
      null,
    ];
    lines.push(cells.map(cell).join(','));
  }
  for (const q of answers) {
    const cells: Cell[] = new Array(RESULTS_COLUMNS.length).fill(null);
    const at = (name: (typeof RESULTS_COLUMNS)[number], value: Cell) => {
      cells[RESULTS_COLUMNS.indexOf(name)] = value;
    };
    at('row', 'questionnaire');
    at('participant', typed(q.participant));
    at('task', q.task);
    at('note', q.note === '' ? null : typed(q.note));
    at('responsiveness', q.responsiveness);
    at('editing', q.editing);
    at('detail', q.detail);
    at('answered_at', q.answeredAt);
    lines.push(cells.map(cell).join(','));
  }
  return `${lines.join('\n')}\n`;
}

export interface ParsedStudyResults {
  attempts: StudyAttempt[];
  answers: QuestionnaireAnswers[];
}

/** Reads a results CSV back; a problem throws a {@link CsvFormatError} naming the row and the column. */
export function parseStudyResultsCsv(text: string, fileName = 'study-results.csv'): ParsedStudyResults {
  const fail = (row: number | null, column: string | null, problem: string): never => {
    throw new CsvFormatError(fileName, row, column, problem);
  };
  const body = text.charCodeAt(0) === 0xfeff ? text.slice(1) : text;
  if (body.trim() === '') fail(null, null, 'the file is empty');
  const parsed = Papa.parse<string[]>(body, { delimiter: ',', header: false, skipEmptyLines: false });
  const quoteError = parsed.errors.find((e) => e.type === 'Quotes');
  if (quoteError) fail((quoteError.row ?? 0) + 1, null, `a quoted field is not closed (${quoteError.message})`);
  const records = parsed.data;
  const header = records[0].map((h) => h.trim());
  const index = new Map(header.map((h, i) => [h, i]));
  for (const c of RESULTS_COLUMNS) if (!index.has(c)) fail(1, c, 'this column is missing');
  const attempts: StudyAttempt[] = [];
  const answers: QuestionnaireAnswers[] = [];
  for (let r = 1; r < records.length; r++) {
    const rec = records[r];
    if (rec.length === 1 && rec[0].trim() === '') continue;
    const row = r + 1;
    const raw = (c: string) => (rec[index.get(c) as number] ?? '').trim();
    const text = (c: string) => raw(c);
    const optionalText = (c: string) => (raw(c) === '' ? null : rec[index.get(c) as number]);
    const optionalNote = () => {
      const note = optionalText('note');
      return note === null ? null : unescapeFormula(note);
    };
    const number = (c: string): number => {
      const v = raw(c);
      const n = Number(v);
      if (v === '' || !Number.isFinite(n)) fail(row, c, `${JSON.stringify(v)} is not a number`);
      return n;
    };
    const optionalNumber = (c: string) => (raw(c) === '' ? null : number(c));
    const bool = (c: string): boolean => {
      const v = raw(c);
      if (v !== 'true' && v !== 'false') fail(row, c, `${JSON.stringify(v)} is not true or false`);
      return v === 'true';
    };
    const optionalBool = (c: string) => (raw(c) === '' ? null : bool(c));
    const task = text('task') as StudyTaskId;
    if (!STUDY_TASKS.includes(task))
      fail(row, 'task', `${JSON.stringify(task)} is not one of ${STUDY_TASKS.join(', ')}`);
    const kind = text('row');
    if (kind === 'questionnaire') {
      const rating = (c: 'responsiveness' | 'editing' | 'detail') => {
        const v = optionalNumber(c);
        if (!isRating(v)) fail(row, c, `${v} is not a rating from 1 to 5`);
        return v;
      };
      answers.push({
        participant: unescapeFormula(text('participant')),
        task,
        responsiveness: rating('responsiveness'),
        editing: rating('editing'),
        detail: rating('detail'),
        note: unescapeFormula(optionalText('note') ?? ''),
        answeredAt: number('answered_at'),
      });
      continue;
    }
    if (kind !== 'attempt') fail(row, 'row', `${JSON.stringify(kind)} is not attempt or questionnaire`);
    const method = text('method') as StudyMethod;
    if (!STUDY_METHODS.includes(method))
      fail(row, 'method', `${JSON.stringify(method)} is not one of ${STUDY_METHODS.join(', ')}`);
    const stage = (prefix: string): StageScore | null => {
      const columns = STAGE_COLUMNS.map((c) => `${prefix}_${c}`);
      if (columns.every((c) => raw(c) === '')) return null;
      const values = columns.map(number);
      return Object.fromEntries(STAGE_FIELDS.map((f, i) => [f, values[i]])) as unknown as StageScore;
    };
    attempts.push({
      participant: unescapeFormula(text('participant')),
      task,
      method,
      attempt: number('attempt'),
      strokeId: optionalText('stroke_id'),
      curveId: optionalText('curve_id'),
      startedAt: number('started_at'),
      durationMs: number('duration_ms'),
      timeLimitMs: optionalNumber('time_limit_ms'),
      deltaPctD: number('delta_pct_d'),
      done: optionalBool('done'),
      dotsReached: optionalNumber('dots_reached'),
      note: optionalNote(),
      referenceKind: text('reference_kind') as ReferenceKind,
      referencePoints: number('reference_points'),
      referenceClosed: bool('reference_closed'),
      freehand: stage('freehand'),
      curve: stage('curve'),
    });
  }
  return { attempts, answers };
}
