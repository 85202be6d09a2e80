/**
 * What a model address (`?model=<url>`, a library entry, the last model reopened) may point at: only http: and
 * https:, resolved against the page (relative addresses stay on the app's own server). Everything else —
 * `javascript:`, `data:`, `blob:`, `file:`, `ftp:` — is refused before anything is fetched.
 *
 * Pure: no DOM (the page's address is passed in).
 */

const FETCHABLE = new Set(['http:', 'https:']);

/** Longest address quoted in a message: a hostile one can be megabytes long. */
const MAX_QUOTED = 200;

/** `url` as quoted in a message: shortened, control characters shown as "�". */
export function quoteUrl(url: string): string {
  // biome-ignore lint/suspicious/noControlCharactersInRegex: control characters are what this hides.
  const visible = url.replace(/[\u0000-\u001f\u007f-\u009f]/g, '\ufffd');
  return visible.length > MAX_QUOTED ? `${visible.slice(0, MAX_QUOTED)}…` : visible;
}

/**
 * Why the app will not fetch `url` (relative to `pageHref`), or null when it may: an http(s) address. The
 * reason reads after "<url>: " in a message.
 */
export function refusedModelUrl(url: string, pageHref: string): string | null {
  let resolved: URL;
  try {
    resolved = new URL(url.trim(), pageHref);
  } catch {
    return 'not a valid address';
  }
  if (FETCHABLE.has(resolved.protocol)) return null;
  return `the app only downloads models from http: and https: addresses (this one is ${resolved.protocol}); open a file from this computer with Open model… instead`;
}

/**
 * Why a fetch of `url` failed before any answer came (the browser says only "Failed to fetch"): the server is
 * down or does not allow cross-origin requests (CORS); for plain http: on another server, also the app's
 * Content-Security-Policy, which allows other servers over https: only.
 */
export function fetchFailureReason(url: string, pageHref: string, detail: string): string {
  const because = `could not be downloaded: the server is unreachable or does not allow cross-origin requests (CORS) (${detail})`;
  let target: URL;
  let page: URL;
  try {
    target = new URL(url, pageHref);
    page = new URL(pageHref);
  } catch {
    return because;
  }
  if (target.origin === page.origin || target.protocol !== 'http:') return because;
  return `${because}. From another server the app downloads over https: only (its Content-Security-Policy refuses plain http:): use the https: address`;
}
