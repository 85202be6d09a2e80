import Papa from 'papaparse';
import { describe, expect, it } from 'vitest';
import { CsvFormatError } from '../../../src/core/csv/CsvFormatError';
import { escapeFormula, unescapeFormula } from '../../../src/core/csv/formulaCells';
import type { QuestionnaireAnswers } from '../../../src/core/study/questionnaire';
import { parseStudyResultsCsv, RESULTS_COLUMNS, writeStudyResultsCsv } from '../../../src/core/study/resultsCsv';
import { sampleAttempt } from './fixtures';

const answers: QuestionnaireAnswers = {
  participant: 'P, "one"',
  task: 'task1',
  responsiveness: 5,
  editing: null,
  detail: 4,
  note: 'Cursor felt laggy,\nbut fine',
  answeredAt: 1_700_000_100_000,
};

describe('study results CSV', () => {
  it('round-trips attempts and questionnaires exactly, quoting only where needed', () => {
    const training = sampleAttempt({
      task: 'training',
      method: 'freehand',
      attempt: 1,
      curveId: null,
      timeLimitMs: 20000,
      done: false,
      dotsReached: 6,
      note: 'dot 7 of 10 was not reached in order',
      referenceKind: 'dots',
      referencePoints: 10,
      curve: null,
    });
    const text = writeStudyResultsCsv([sampleAttempt(), training], [answers]);
    const lines = text.split('\n');
    expect(lines[0]).toBe(RESULTS_COLUMNS.join(','));
    expect(
      lines[1].startsWith(
        'attempt,"P, ""one""",task1,freehand-follow,2,stroke:x1,curve:y1,1700000000123,1234.5,,0.5,,,,fault,840,false,0.1234567890123,',
      ),
    ).toBe(true);
    expect(text.endsWith('\n')).toBe(true);
    const parsed = parseStudyResultsCsv(text);
    expect(parsed.attempts).toEqual([sampleAttempt(), training]);
    expect(parsed.answers).toEqual([answers]);
  });

  it('writes typed text that a spreadsheet would run as a formula after a quote, and reads it back as typed', () => {
    const risky = ['=HYPERLINK("http://x")', '+1', '-2+3', '@SUM(A1)', '\tP07', '\r=1', "'quoted", "''", 'P08'];
    const attempts = risky.map((participant, i) =>
      sampleAttempt({ participant, attempt: i + 1, note: risky[(i + 1) % risky.length] }),
    );
    const qs = risky.map((participant) => ({ ...answers, participant, note: participant }));
    const text = writeStudyResultsCsv(attempts, qs);
    const parsed = parseStudyResultsCsv(text);
    expect(parsed.attempts).toEqual(attempts);
    expect(parsed.answers).toEqual(qs);
    // No cell of the file starts with a formula character; the plain id is written as it is.
    const cells = Papa.parse<string[]>(text.trimEnd()).data.flat();
    expect(cells.filter((c) => /^[=+@\t\r]/.test(c) || (c.startsWith('-') && !/^-[\d.]/.test(c)))).toEqual([]);
    expect(cells).toContain('\'=HYPERLINK("http://x")');
    expect(cells).toContain("''quoted");
    expect(cells).toContain('P08');
    expect(escapeFormula('-2+3')).toBe("'-2+3");
    expect(unescapeFormula(escapeFormula("'x"))).toBe("'x");
  });

  it('refuses a bad cell naming the row and the column', () => {
    const text = writeStudyResultsCsv([sampleAttempt()], []).replace('freehand-follow', 'crayon');
    expect(() => parseStudyResultsCsv(text)).toThrow(CsvFormatError);
    expect(() => parseStudyResultsCsv(text)).toThrow('study-results.csv: row 2, column "method"');
    const noColumn = writeStudyResultsCsv([], []).replace(',curve_bytes', ',curve_byte');
    expect(() => parseStudyResultsCsv(noColumn, 'r.csv')).toThrow('r.csv: row 1, column');
    const badRating = writeStudyResultsCsv([], [{ ...answers, detail: 4 }]).replace(
      /,4,1700000100000/,
      ',7,1700000100000',
    );
    expect(() => parseStudyResultsCsv(badRating)).toThrow('column "detail": 7 is not a rating from 1 to 5');
    expect(() => parseStudyResultsCsv('')).toThrow('the file is empty');
  });
});
