import { describe, expect, it } from 'vitest';
import {
  exportFileName,
  FALLBACK_STEM,
  MAX_FILE_NAME_LENGTH,
  sanitizeFileStem,
} from '../../../src/core/files/fileNames';

// Local time: the name shows the user's own date.
const DEC_18 = new Date(2026, 11, 18, 14, 5, 9);

/** What Windows refuses in a file name, or null. */
function windowsProblem(name: string): string | null {
  // biome-ignore lint/suspicious/noControlCharactersInRegex: testing for them.
  if (/[<>:"/\\|?*\u0000-\u001f]/.test(name)) return 'forbidden character';
  if (/[. ]$/.test(name)) return 'trailing dot or space';
  if (/^(con|prn|aux|nul|com\d|lpt\d)(\.|$)/i.test(name)) return 'reserved name';
  if (name === '') return 'empty';
  return null;
}

describe('exportFileName', () => {
  it('names the file after the model, the local date, the suffix and the extension', () => {
    expect(exportFileName('outcrop.glb', DEC_18, 'strokes', 'csv')).toBe('outcrop_2026-12-18_strokes.csv');
    expect(exportFileName('outcrop.glb', DEC_18, 'strokes', '.csv')).toBe('outcrop_2026-12-18_strokes.csv');
    expect(exportFileName('outcrop.glb', DEC_18, '', 'zip')).toBe('outcrop_2026-12-18.zip');
    expect(exportFileName('outcrop.glb', new Date(2026, 0, 5, 23, 59), 'x', 'png')).toBe('outcrop_2026-01-05_x.png');
  });

  it('adds the local time on request', () => {
    expect(exportFileName('outcrop.glb', DEC_18, 'all', 'zip', { withTime: true })).toBe(
      'outcrop_2026-12-18_1405_all.zip',
    );
    expect(exportFileName('a.glb', new Date(2026, 11, 18, 9, 7), '', 'zip', { withTime: true })).toBe(
      'a_2026-12-18_0907.zip',
    );
  });

  it('takes the last segment of paths and URLs, without the extension', () => {
    expect(exportFileName('scans/site 3/outcrop.tar.glb', DEC_18, 'a', 'csv')).toBe('outcrop.tar_2026-12-18_a.csv');
    expect(exportFileName('C:\\Users\\me\\rock.obj', DEC_18, 'a', 'csv')).toBe('rock_2026-12-18_a.csv');
    expect(exportFileName('https://example.org/m/R%C3%B6ck%20A.glb?v=2#x', DEC_18, 'a', 'csv')).toBe(
      'Röck_A_2026-12-18_a.csv',
    );
    expect(exportFileName('https://example.org/m/%E0%A4%A.glb', DEC_18, 'a', 'csv')).toBe('%E0%A4%A_2026-12-18_a.csv');
    expect(exportFileName('.hidden', DEC_18, 'a', 'csv')).toBe('hidden_2026-12-18_a.csv');
  });

  it('replaces characters no file system accepts and falls back to "drawing"', () => {
    expect(exportFileName('a<b>c:d"e|f?g*h.glb', DEC_18, 's', 'csv')).toBe('a_b_c_d_e_f_g_h_2026-12-18_s.csv');
    expect(exportFileName('tab\there\u0000nul\u007f.glb', DEC_18, 's', 'csv')).toBe('tab_here_nul_2026-12-18_s.csv');
    expect(exportFileName('', DEC_18, 's', 'csv')).toBe(`${FALLBACK_STEM}_2026-12-18_s.csv`);
    expect(exportFileName('???.glb', DEC_18, 's', 'csv')).toBe(`${FALLBACK_STEM}_2026-12-18_s.csv`);
    expect(exportFileName('  ...  ', DEC_18, 's', 'csv')).toBe(`${FALLBACK_STEM}_2026-12-18_s.csv`);
    expect(exportFileName('outcrop.glb', DEC_18, 'per mesh/1', 'p?ng')).toBe('outcrop_2026-12-18_per_mesh_1.p_ng');
  });

  it('keeps the result valid on Windows for hostile names', () => {
    const hostile = [
      'CON',
      'nul.glb',
      'com1.obj',
      'trailing. .glb',
      'x'.repeat(300),
      '😀'.repeat(80),
      '日本'.repeat(90),
    ];
    for (const name of hostile) {
      const out = exportFileName(name, DEC_18, 'strokes', 'csv');
      expect(windowsProblem(out), `${name} → ${out}`).toBeNull();
      expect(out.length).toBeLessThanOrEqual(MAX_FILE_NAME_LENGTH);
      expect(new TextEncoder().encode(out).length).toBeLessThanOrEqual(255);
      expect(out.endsWith('_2026-12-18_strokes.csv')).toBe(true);
      // Never half a surrogate pair.
      expect(out).not.toMatch(/[\uD800-\uDBFF](?![\uDC00-\uDFFF])|(?<![\uD800-\uDBFF])[\uDC00-\uDFFF]/);
    }
    const long = exportFileName('x'.repeat(300), DEC_18, 'strokes', 'csv');
    expect(long).toBe(`${'x'.repeat(MAX_FILE_NAME_LENGTH - '_2026-12-18_strokes.csv'.length)}_2026-12-18_strokes.csv`);
    // A huge suffix still leaves room for the model's name.
    expect(exportFileName('outcrop', DEC_18, 's'.repeat(200), 'csv')).toMatch(/^outcrop_2026-12-18_s{40}\.csv$/);
  });

  it('refuses an invalid date', () => {
    expect(() => exportFileName('a', new Date(Number.NaN), 's', 'csv')).toThrow(/date is invalid/);
  });
});

describe('sanitizeFileStem', () => {
  it('gives Windows device names a trailing "_" and keeps other names', () => {
    expect(sanitizeFileStem('CON')).toBe('CON_');
    expect(sanitizeFileStem('lpt9')).toBe('lpt9_');
    expect(sanitizeFileStem('aux.d2v')).toBe('aux_.d2v');
    expect(sanitizeFileStem('Com1.backup.glb')).toBe('Com1_.backup.glb');
    expect(sanitizeFileStem('console')).toBe('console');
    expect(sanitizeFileStem('outcrop')).toBe('outcrop');
  });

  it('normalizes to NFC, so a macOS (NFD) name and a typed one match', () => {
    expect(sanitizeFileStem('Ro\u0308ck')).toBe('R\u00f6ck');
  });

  it('never returns an empty stem', () => {
    expect(sanitizeFileStem('/\\:*')).toBe(FALLBACK_STEM);
  });
});
