import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import {
  APP_CSP_DIRECTIVES,
  APP_CSP_HEADER,
  APP_CSP_META,
  APP_SECURITY_HEADERS,
  buildCsp,
  cspMetaTag,
  HEADER_ONLY_DIRECTIVES,
} from '../../../src/core/security/contentSecurityPolicy';
import { contentSecurityPolicy } from '../../../vite.csp';

/** A policy string back into directive → sources. */
function parse(policy: string): Map<string, string[]> {
  return new Map(
    policy.split(';').map((part) => {
      const [name, ...sources] = part.trim().split(/\s+/);
      return [name, sources];
    }),
  );
}

describe('buildCsp', () => {
  it('joins directives in order, sources by spaces', () => {
    expect(
      buildCsp({ 'default-src': ["'self'"], 'img-src': ["'self'", 'data:'], 'upgrade-insecure-requests': [] }),
    ).toBe("default-src 'self'; img-src 'self' data:; upgrade-insecure-requests");
  });

  it('leaves out what a <meta> policy cannot carry', () => {
    const policy = buildCsp({ 'default-src': ["'none'"], 'frame-ancestors': ["'none'"], sandbox: [] }, true);
    expect(policy).toBe("default-src 'none'");
  });

  it('refuses names and sources that would break the header', () => {
    expect(() => buildCsp({ 'script-src': ["'self'; script-src *"] })).toThrow(/invalid source/);
    expect(() => buildCsp({ 'script-src': ['a b'] })).toThrow(/invalid source/);
    expect(() => buildCsp({ 'script-src': [''] })).toThrow(/invalid source/);
    expect(() => buildCsp({ 'Script Src': ["'self'"] })).toThrow(/invalid directive name/);
  });
});

describe("the app's policy", () => {
  const header = parse(APP_CSP_HEADER);

  it('allows no eval and no inline script, and only our own scripts and workers', () => {
    expect(header.get('script-src')).toEqual(["'self'", "'wasm-unsafe-eval'"]);
    expect(header.get('worker-src')).toEqual(["'self'", 'blob:']);
    expect(header.get('object-src')).toEqual(["'none'"]);
    expect(APP_CSP_HEADER).not.toMatch(/'unsafe-eval'|'unsafe-inline'|'unsafe-hashes'|\*/);
  });

  it('lets models and textures come from https:, blob: and data:, and collaboration reach a ws:/wss: server', () => {
    expect(header.get('connect-src')).toEqual([
      "'self'",
      'https:',
      'blob:',
      'data:',
      'ws:',
      'wss:',
      'http://localhost:1234',
      'http://127.0.0.1:1234',
    ]);
    expect(header.get('img-src')).toEqual(["'self'", 'blob:', 'data:']);
  });

  it('the <meta> copy is the header without its header-only directives', () => {
    const meta = parse(APP_CSP_META);
    for (const name of HEADER_ONLY_DIRECTIVES) expect(meta.has(name)).toBe(false);
    expect(header.get('frame-ancestors')).toEqual(["'none'"]);
    const headerWithoutHeaderOnly = [...header].filter(([name]) => !HEADER_ONLY_DIRECTIVES.includes(name));
    expect([...meta]).toEqual(headerWithoutHeaderOnly);
    expect(APP_SECURITY_HEADERS['Content-Security-Policy']).toBe(APP_CSP_HEADER);
    expect(Object.keys(APP_CSP_DIRECTIVES)).toEqual([...header.keys()]);
  });

  it('the build puts the <meta> right after the charset of index.html, before every script and stylesheet', () => {
    const plugin = contentSecurityPolicy();
    const hook = plugin.transformIndexHtml as { handler: (html: string) => string };
    const html = hook.handler(readFileSync('index.html', 'utf8'));
    const meta = html.indexOf(cspMetaTag());
    expect(meta).toBeGreaterThan(html.indexOf('<meta charset="utf-8" />'));
    expect(meta).toBeLessThan(html.indexOf('<script'));
    expect(html).toContain(`content="${APP_CSP_META}"`);
    expect(() => hook.handler('<html><head></head></html>')).toThrow(/no <meta charset/);
  });

  it("the README's nginx and Apache snippets send the same policy", () => {
    const readme = readFileSync('README.md', 'utf8');
    expect(readme).toContain(`add_header Content-Security-Policy "${APP_CSP_HEADER}" always;`);
    expect(readme).toContain(`Header always set Content-Security-Policy "${APP_CSP_HEADER}"`);
  });
});
