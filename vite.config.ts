import basicSsl from '@vitejs/plugin-basic-ssl';
import { defineConfig } from 'vitest/config';

// `npm run start:https` (dev server) and `npm run preview:https` (production build; basicSsl also sets
// preview.https) use mode "https": TLS with a self-signed certificate on the LAN, because HoloLens 2 Edge
// offers WebXR only to secure origins.
export default defineConfig(({ mode }) => ({
  plugins: mode === 'https' ? [basicSsl()] : [],
  // No SPA fallback: a wrong model URL must answer 404, not index.html.
  appType: 'mpa',
  server: { port: 5173, strictPort: true, host: mode === 'https' ? '0.0.0.0' : '127.0.0.1' },
  preview: { port: 4173, strictPort: true, host: mode === 'https' ? '0.0.0.0' : '127.0.0.1' },
  // three-mesh-bvh's worker entry uses `new URL(..., import.meta.url)`, which the dev pre-bundler once broke.
  optimizeDeps: { exclude: ['three-mesh-bvh'], include: ['xatlas-web'] },
  worker: { format: 'es' },
  build: { target: 'es2022', sourcemap: true, chunkSizeWarningLimit: 1500 },
  test: {
    environment: 'node',
    include: ['tests/**/*.test.ts'],
    setupFiles: ['tests/setup/nodeGlobals.ts'],
    testTimeout: 60_000,
  },
}));
