/** Longest sanitized name part, characters. */
const MAX_PART = 64;

/**
 * A name usable as (part of) a file name on every system: letters, digits, '.', '-' and '_' only (anything
 * else becomes '_', runs collapse), no leading or trailing '.'/'_', at most 64 characters; `fallback` when
 * nothing is left.
 */
export function sanitizeName(name: string, fallback: string): string {
  const clean = name
    .normalize('NFKD')
    .replace(/[\u0300-\u036f]/g, '')
    .replace(/[^A-Za-z0-9._-]+/g, '_')
    .replace(/_+/g, '_')
    .replace(/^[._]+|[._]+$/g, '')
    .slice(0, MAX_PART)
    .replace(/[._]+$/g, '');
  return clean || fallback;
}

/**
 * Hands out names that are unique ignoring case (file systems that fold case would merge them): a taken
 * name gets "-2", "-3"… before its extension.
 */
export class UniqueNames {
  private readonly taken = new Set<string>();

  claim(name: string): string {
    const dot = name.lastIndexOf('.');
    const stem = dot > 0 ? name.slice(0, dot) : name;
    const extension = dot > 0 ? name.slice(dot) : '';
    let candidate = name;
    for (let n = 2; this.taken.has(candidate.toLowerCase()); n++) candidate = `${stem}-${n}${extension}`;
    this.taken.add(candidate.toLowerCase());
    return candidate;
  }
}
