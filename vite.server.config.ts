import { defineConfig } from 'vite';

/**
 * Builds the collaboration server (src/server/collab.ts → main.ts) for plain Node 20: `npm run build:server`, which
 * `npm run collab` runs first. An SSR build like the CLI's (vite.cli.config.ts): packages stay external and
 * Node loads Hocuspocus, ws and yjs from node_modules at run time.
 * Output: dist-server/collab.mjs.
 */
export default defineConfig({
  // A program, not a page: nothing from public/ belongs in dist-server.
  publicDir: false,
  logLevel: 'warn',
  build: {
    ssr: 'src/server/collab.ts',
    outDir: 'dist-server',
    emptyOutDir: true,
    target: 'node20',
    sourcemap: true,
    minify: false,
    rolldownOptions: { output: { format: 'es', entryFileNames: 'collab.mjs' } },
  },
});
