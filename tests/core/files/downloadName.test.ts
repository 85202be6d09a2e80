import { describe, expect, it } from 'vitest';
import {
  exportFileName,
  MAX_FILE_NAME_LENGTH,
  sanitizeDownloadName,
  sanitizeFileStem,
} from '../../../src/core/files/fileNames';
import { SESSION_EXTENSION } from '../../../src/core/session/sessionFile';

const HOSTILE = '<img src=x onerror=alert(1)>../../evil.glb';
const DATE = new Date(2026, 11, 18, 14, 5);

describe('sanitizeDownloadName', () => {
  it('makes a hostile model name a plain file name: no markup, no folders, the extension kept', () => {
    const name = sanitizeDownloadName(`${HOSTILE}.d2v.json`);
    expect(name).toBe('img_src=x_onerror=alert(1)_.._.._evil.glb.d2v.json');
    expect(name).not.toMatch(/[<>/\\:"|?*\s]/);
    expect(sanitizeDownloadName('../../evil.glb')).toBe('evil.glb');
    expect(sanitizeDownloadName('..\\..\\windows\\system32\\x.dll')).toBe('windows_system32_x.dll');
  });

  it('passes the names the app builds unchanged', () => {
    for (const name of [
      exportFileName(HOSTILE, DATE, 'strokes', 'csv'),
      exportFileName('outcrop.glb', DATE, 'curves', 'dxf', { withTime: true }),
      exportFileName('x'.repeat(300), DATE, 'bundle', 'zip'),
      `${sanitizeFileStem(HOSTILE)}${SESSION_EXTENSION}`,
      'metrics.csv',
      'study-results-2026-12-18T14-05-00-000Z.csv',
      'xr-diag-2026-12-18T14-05-00-000Z.json',
    ])
      expect(sanitizeDownloadName(name), name).toBe(name);
  });

  it('shortens the stem, not the extension, and guards Windows device names and empty stems', () => {
    const long = sanitizeDownloadName(`${'a'.repeat(500)}.d2v.json`);
    expect(long.length).toBe(MAX_FILE_NAME_LENGTH);
    expect(long.endsWith('a.d2v.json')).toBe(true);
    expect(sanitizeDownloadName('con.txt')).toBe('con_.txt');
    expect(sanitizeDownloadName('<>.csv')).toBe('drawing.csv');
    expect(sanitizeDownloadName('')).toBe('drawing');
  });

  it('is idempotent', () => {
    for (const name of [HOSTILE, 'a/b\\c.tar.gz', ` ${'é'.repeat(150)}.glb `, 'nul'])
      expect(sanitizeDownloadName(sanitizeDownloadName(name))).toBe(sanitizeDownloadName(name));
  });
});
