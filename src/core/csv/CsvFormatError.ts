/**
 * A strokes CSV that does not follow the format. The message names the file, the row and the column, so
 * it can be shown as it is: `strokes.csv: row 14, column "y": "abc" is not a number`.
 *
 * Rows are records counted from 1, the header being row 1: the line number as an editor or a spreadsheet
 * shows it (they differ only after a quoted field that spans lines).
 */
export class CsvFormatError extends Error {
  constructor(
    readonly fileName: string,
    /** 1-based row, or null for problems of the whole file (empty file). */
    readonly row: number | null,
    /** The column the problem is in, or null. */
    readonly column: string | null,
    readonly problem: string,
  ) {
    super(`${fileName}: ${whereText(row, column)}${problem}`);
    this.name = 'CsvFormatError';
  }
}

function whereText(row: number | null, column: string | null): string {
  if (row !== null && column !== null) return `row ${row}, column "${column}": `;
  if (row !== null) return `row ${row}: `;
  if (column !== null) return `column "${column}": `;
  return '';
}
