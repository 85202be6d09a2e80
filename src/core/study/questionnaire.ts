/**
 * The paper's questionnaire, asked after each task: three ratings from 1 to 5 (perceived responsiveness,
 * editable satisfaction, scalability and detail retention) and a free-text note for the interview's themes.
 * Pure.
 */
import type { StudyTaskId } from './tasks';

export type QuestionId = 'responsiveness' | 'editing' | 'detail';

export interface Question {
  id: QuestionId;
  /** Short name (the results' column heading). */
  label: string;
  /** The question as the paper asks it. */
  text: string;
  /** What 1 and 5 mean. */
  low: string;
  high: string;
}

export const QUESTIONS: readonly Question[] = [
  {
    id: 'responsiveness',
    label: 'Responsiveness',
    text: 'How would you rate the responsiveness of the system during the drawing task? Did it react quickly to your inputs?',
    low: 'very unsatisfactory',
    high: 'extremely satisfactory',
  },
  {
    id: 'editing',
    label: 'Editing',
    text: 'After vectorizing the lines, how satisfied were you with the ability to edit the vectorized curves?',
    low: 'very unsatisfied',
    high: 'very satisfied',
  },
  {
    id: 'detail',
    label: 'Detail after scaling',
    text: 'After scaling the drawings, how well were clarity and detail retained?',
    low: 'very poor',
    high: 'excellent',
  },
];

/** One participant's answers after one task; a rating left out is null. */
export interface QuestionnaireAnswers {
  participant: string;
  task: StudyTaskId;
  responsiveness: number | null;
  editing: number | null;
  detail: number | null;
  note: string;
  /** ms since the Unix epoch. */
  answeredAt: number;
}

/** Whether `value` is a rating: an integer 1..5, or null (not answered). */
export function isRating(value: unknown): value is number | null {
  return value === null || (typeof value === 'number' && Number.isInteger(value) && value >= 1 && value <= 5);
}
