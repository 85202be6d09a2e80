/**
 * Names of downloaded files: after the model and the date, and valid on Windows, macOS and Linux, whatever
 * the model was called ("outcrop.glb" → "outcrop_2026-12-18_strokes.csv").
 */

/** The stem used when the model's name leaves nothing usable. */
export const FALLBACK_STEM = 'drawing';

/** Longest file name produced, in characters (UTF-16 code units; well under every file system's limit). */
export const MAX_FILE_NAME_LENGTH = 100;

/** Longest file name produced in UTF-8 bytes (ext4 and APFS allow 255; CJK names take 3 bytes a character). */
const MAX_FILE_NAME_BYTES = 200;

const MAX_SUFFIX_LENGTH = 40;
const MAX_EXT_LENGTH = 12;

/** Names Windows reserves for devices, with or without an extension ("con.txt" too), any case. */
const WINDOWS_RESERVED = /^(con|prn|aux|nul|com[0-9¹²³]|lpt[0-9¹²³]|conin\$|conout\$)(\.|$)/i;

export interface ExportFileNameOptions {
  /**
   * Append the local time as HHMM after the date ("outcrop_2026-12-18_1405_strokes.csv"), so that two exports
   * of one day get two names instead of the browser's "(1)". @default false
   */
  withTime?: boolean;
}

/**
 * `<model>_<YYYY-MM-DD>[_<HHMM>][_<suffix>].<ext>`: the model's name without its folder and extension,
 * the local date (and time) of `date`, then `suffix` and `ext` (with or without its dot), every part
 * sanitized by {@link sanitizeFileStem}, the stem shortened so that the whole fits
 * {@link MAX_FILE_NAME_LENGTH}. An empty `suffix` is left out. Throws for an invalid date.
 * @param modelName a file name, a path or a URL ("scans/outcrop.glb", "https://x.org/a/outcrop.glb?v=2")
 */
export function exportFileName(
  modelName: string,
  date: Date,
  suffix: string,
  ext: string,
  options: ExportFileNameOptions = {},
): string {
  if (!(date instanceof Date) || Number.isNaN(date.getTime())) {
    throw new Error(`exportFileName: the date is invalid (got ${String(date)})`);
  }
  const pad = (n: number, width = 2) => String(n).padStart(width, '0');
  let stamp = `${pad(date.getFullYear(), 4)}-${pad(date.getMonth() + 1)}-${pad(date.getDate())}`;
  if (options.withTime) stamp += `_${pad(date.getHours())}${pad(date.getMinutes())}`;
  // Bounded, so that the model's name always keeps some room.
  const cleanSuffix = truncate(clean(suffix), MAX_SUFFIX_LENGTH, 4 * MAX_SUFFIX_LENGTH);
  const cleanExt = truncate(clean(ext.replace(/^\.+/, '')), MAX_EXT_LENGTH, 4 * MAX_EXT_LENGTH);
  const tail = `_${stamp}${cleanSuffix ? `_${cleanSuffix}` : ''}${cleanExt ? `.${cleanExt}` : ''}`;
  const stem = truncate(
    sanitizeFileStem(modelStem(modelName)),
    MAX_FILE_NAME_LENGTH - tail.length,
    MAX_FILE_NAME_BYTES - utf8Length(tail),
  );
  return `${stem || FALLBACK_STEM}${tail}`;
}

/**
 * `name` as a file name stem safe on Windows, macOS and Linux: Unicode NFC; each run of characters Windows
 * forbids (`< > : " / \ | ? *`), control characters and whitespace becomes one "_"; no leading or trailing
 * dots, spaces or "_"; a Windows device name (CON, NUL, COM1, …) gets a "_" after it ("aux.d2v" →
 * "aux_.d2v"); at most
 * {@link MAX_FILE_NAME_LENGTH} characters; {@link FALLBACK_STEM} when nothing is left.
 */
export function sanitizeFileStem(name: string): string {
  const stem = truncate(clean(name), MAX_FILE_NAME_LENGTH - 1, MAX_FILE_NAME_BYTES - 1);
  // "aux.d2v" is as reserved as "aux": the "_" goes right after the device name.
  return stem === '' ? FALLBACK_STEM : stem.replace(WINDOWS_RESERVED, '$1_$2');
}

/**
 * A whole file name as it goes to the browser's download: the same rules as {@link sanitizeFileStem} for the
 * stem, its extension (one or two, ".d2v.json") kept, at most {@link MAX_FILE_NAME_LENGTH} characters. Every
 * download passes through it (`downloadBlob`), whatever built the name; names built by {@link exportFileName}
 * come out unchanged.
 */
export function sanitizeDownloadName(name: string): string {
  const trimmed = name.normalize('NFC').trim();
  const ext = /(?:\.[A-Za-z0-9]{1,12}){1,2}$/.exec(trimmed)?.[0] ?? '';
  const stem = truncate(
    clean(trimmed.slice(0, trimmed.length - ext.length)),
    MAX_FILE_NAME_LENGTH - ext.length,
    MAX_FILE_NAME_BYTES - utf8Length(ext),
  );
  return `${stem || FALLBACK_STEM}${ext}`.replace(WINDOWS_RESERVED, '$1_$2');
}

/** The model's own name: the last segment of a path or URL, percent-decoded for URLs, without its extension. */
function modelStem(modelName: string): string {
  let name = modelName.trim();
  if (/^[a-z][a-z0-9+.-]*:\/\//i.test(name)) {
    name = name.replace(/[?#].*$/, '');
    try {
      name = decodeURIComponent(name);
    } catch {
      // A malformed escape: keep the text as it is.
    }
  }
  name = name.replace(/[\\/]+$/, '');
  name = name.slice(Math.max(name.lastIndexOf('/'), name.lastIndexOf('\\')) + 1);
  const dot = name.lastIndexOf('.');
  return dot > 0 ? name.slice(0, dot) : name;
}

/** Forbidden characters and whitespace runs to one "_", edges trimmed of dots, spaces and "_". */
function clean(text: string): string {
  return (
    text
      .normalize('NFC')
      // biome-ignore lint/suspicious/noControlCharactersInRegex: control characters are what this removes.
      .replace(/[<>:"/\\|?*\u0000-\u001f\u007f-\u009f\s]+/g, '_')
      .replace(/_+/g, '_')
      .replace(/^[._ ]+|[._ ]+$/g, '')
  );
}

/** `text` cut to at most `maxLength` UTF-16 units and `maxBytes` UTF-8 bytes, never inside a character. */
function truncate(text: string, maxLength: number, maxBytes: number): string {
  let out = '';
  let bytes = 0;
  for (const char of text) {
    const size = utf8Length(char);
    if (out.length + char.length > maxLength || bytes + size > maxBytes) break;
    out += char;
    bytes += size;
  }
  // Cutting may leave a trailing dot or space, which Windows drops.
  return out.replace(/[._ ]+$/, '');
}

function utf8Length(text: string): number {
  return new TextEncoder().encode(text).length;
}
