/**
 * The app's Content-Security-Policy: one source for the response header (`vite preview`, the static-host
 * snippets in the README and `public/_headers`) and the `<meta>` fallback in the built index.html.
 *
 * - No 'unsafe-eval' and no inline scripts: every script is a file from our own origin.
 * - 'wasm-unsafe-eval' lets the Draco, Basis (KTX2) and xatlas decoders compile their WebAssembly.
 * - Workers come from our origin or, for three's Draco and KTX2 decoders, from blob: URLs they assemble.
 * - Models may be opened from any https: address (`?model=`) and from blob:/data: URLs (files from disk,
 *   embedded buffers); textures decode from blob: and data: URLs.
 * - Live collaboration connects to a sync server the user chooses (a room link's `collab=`), like a model's
 *   address: any ws: or wss: one, and its room endpoints over https: or, for `npm run collab` on this machine,
 *   http://localhost:1234 and http://127.0.0.1:1234 (its default port; no wildcard ports).
 * - style-src 'self': the production build links its CSS as files and the app styles elements only through
 *   `element.style` (CSSOM), which CSP allows; it writes no `<style>` tags and no style attributes in HTML.
 *
 * Pure: no DOM, no Node.
 */

export type CspDirectives = Readonly<Record<string, readonly string[]>>;

/** Directives that a `<meta http-equiv>` policy ignores (CSP 3 §6.1): only a response header can set them. */
export const HEADER_ONLY_DIRECTIVES: readonly string[] = ['frame-ancestors', 'report-uri', 'report-to', 'sandbox'];

export const APP_CSP_DIRECTIVES: CspDirectives = {
  'default-src': ["'self'"],
  'script-src': ["'self'", "'wasm-unsafe-eval'"],
  'worker-src': ["'self'", 'blob:'],
  'connect-src': [
    "'self'",
    'https:',
    'blob:',
    'data:',
    'ws:',
    'wss:',
    'http://localhost:1234',
    'http://127.0.0.1:1234',
  ],
  'img-src': ["'self'", 'blob:', 'data:'],
  'style-src': ["'self'"],
  'font-src': ["'self'"],
  'object-src': ["'none'"],
  'base-uri': ["'self'"],
  'form-action': ["'self'"],
  'frame-ancestors': ["'none'"],
};

/**
 * A policy string, directives in the given order ("default-src 'self'; script-src …"). Throws for a name or
 * source that would break the header (empty, or holding ";", "," or a line break).
 * @param forMeta leave out what a `<meta>` policy cannot carry ({@link HEADER_ONLY_DIRECTIVES})
 */
export function buildCsp(directives: CspDirectives, forMeta = false): string {
  const parts: string[] = [];
  for (const [name, sources] of Object.entries(directives)) {
    if (!/^[a-z-]+$/.test(name)) throw new Error(`CSP: invalid directive name ${JSON.stringify(name)}`);
    if (forMeta && HEADER_ONLY_DIRECTIVES.includes(name)) continue;
    for (const source of sources) {
      if (source === '' || /[;,\s]/.test(source))
        throw new Error(`CSP: invalid source ${JSON.stringify(source)} in ${name}`);
    }
    parts.push(sources.length > 0 ? `${name} ${sources.join(' ')}` : name);
  }
  return parts.join('; ');
}

/** The policy sent as the `Content-Security-Policy` response header. */
export const APP_CSP_HEADER = buildCsp(APP_CSP_DIRECTIVES);

/** The same policy as the `<meta http-equiv="Content-Security-Policy">` of index.html can carry it. */
export const APP_CSP_META = buildCsp(APP_CSP_DIRECTIVES, true);

/** Response headers sent with the policy (the header-only protections a `<meta>` cannot give). */
export const APP_SECURITY_HEADERS: Readonly<Record<string, string>> = {
  'Content-Security-Policy': APP_CSP_HEADER,
  'X-Content-Type-Options': 'nosniff',
  'Referrer-Policy': 'strict-origin-when-cross-origin',
};

/** The `<meta>` tag for index.html (the policy holds no characters that need escaping in an attribute). */
export function cspMetaTag(policy = APP_CSP_META): string {
  if (/["<>&]/.test(policy)) throw new Error('CSP: the policy holds characters that need escaping in HTML');
  return `<meta http-equiv="Content-Security-Policy" content="${policy}" />`;
}
