// three's Basis transcoder as text: KTX2Loader fetches it and runs it in a blob worker, under the page's CSP.
import basisTranscoderText from 'three/examples/jsm/libs/basis/basis_transcoder.js?raw';
import { EVAL_FREE_FUNCTION_PRELUDE } from './embindWithoutEval';

let url: string | null = null;

/**
 * A blob: URL of three's basis_transcoder.js behind the eval-free `Function` stand-in, for KTX2Loader's
 * "basis_transcoder.js": its embind glue would otherwise build its invokers with `new Function`, which the
 * app's Content-Security-Policy refuses (the blob worker runs under the page's policy). Made once, kept for
 * the page's life (57 KB).
 */
export function basisTranscoderUrl(): string {
  url ??= URL.createObjectURL(new Blob([EVAL_FREE_FUNCTION_PRELUDE, basisTranscoderText], { type: 'text/javascript' }));
  return url;
}
