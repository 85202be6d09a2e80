import { defineConfig } from 'vite';

/**
 * Builds the `draw2vector` CLI (src/cli/draw2vector.ts) for plain Node 20: `npm run build:cli`, run by the
 * "prepare" script on `npm install` / `npm ci`. An SSR build, so packages stay external and Node loads
 * them from node_modules at run time (draco3dgltf finds its .wasm beside its own file, three its addons).
 * Output: dist-cli/draw2vector.mjs, started by bin/draw2vector.mjs.
 */
export default defineConfig({
  // A program, not a page: nothing from public/ belongs in dist-cli.
  publicDir: false,
  logLevel: 'warn',
  build: {
    ssr: 'src/cli/draw2vector.ts',
    outDir: 'dist-cli',
    emptyOutDir: true,
    target: 'node20',
    sourcemap: true,
    minify: false,
    rolldownOptions: { output: { format: 'es', entryFileNames: 'draw2vector.mjs' } },
  },
});
