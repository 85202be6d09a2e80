/**
 * CSV cells that a spreadsheet would run (CSV injection): text starting with = + - @, a tab or a carriage
 * return is a formula to Excel, LibreOffice and Google Sheets (`=HYPERLINK(…)` in a layer name would become a
 * live link). Such text is written after a single quote ', as is text that starts with one, so the quote is
 * unambiguous; our parsers take it off again, so a round trip gives the text back. Pure.
 */

/** Text a spreadsheet would run as a formula, or that starts with the escaping quote itself. */
const FORMULA_START = /^[=+\-@\t\r']/;

/** Text made safe to open in a spreadsheet. */
export function escapeFormula(text: string): string {
  return FORMULA_START.test(text) ? `'${text}` : text;
}

/**
 * The text {@link escapeFormula} was given. Only a quote before what the escape protects is taken off: `'A` from
 * another tool stays `'A` (it was never escaped), `'=1` and `''x` lose their first quote.
 */
export function unescapeFormula(text: string): string {
  return text.startsWith("'") && FORMULA_START.test(text.slice(1)) ? text.slice(1) : text;
}
