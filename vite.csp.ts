import type { Plugin } from 'vite';
import { APP_SECURITY_HEADERS, cspMetaTag } from './src/core/security/contentSecurityPolicy.ts';

/**
 * The Content-Security-Policy in the production build, from the one definition in
 * src/core/security/contentSecurityPolicy.ts:
 * - index.html gets the `<meta>` fallback right after its charset, before any script or stylesheet (a meta
 *   policy only covers what follows it), for hosts that send no header;
 * - `_headers` (Netlify, Cloudflare Pages) is written next to index.html with the full header set.
 * Build only: the dev server injects its CSS as `<style>` tags for hot reload, which `style-src 'self'` forbids.
 */
export function contentSecurityPolicy(): Plugin {
  return {
    name: 'd2v-content-security-policy',
    apply: 'build',
    transformIndexHtml: {
      order: 'post',
      handler(html) {
        const charset = /<meta charset="utf-8"\s*\/?>/i.exec(html);
        if (!charset) throw new Error('index.html: no <meta charset="utf-8"> to put the CSP <meta> after');
        const at = charset.index + charset[0].length;
        return `${html.slice(0, at)}\n    ${cspMetaTag()}${html.slice(at)}`;
      },
    },
    generateBundle() {
      const headers = Object.entries(APP_SECURITY_HEADERS)
        .map(([name, value]) => `  ${name}: ${value}`)
        .join('\n');
      this.emitFile({ type: 'asset', fileName: '_headers', source: `/*\n${headers}\n` });
    },
  };
}
