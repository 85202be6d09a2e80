import { existsSync } from 'node:fs';
import { delimiter, join } from 'node:path';
import basicSsl from '@vitejs/plugin-basic-ssl';
import { defineConfig } from 'vitest/config';
import { APP_SECURITY_HEADERS } from './src/core/security/contentSecurityPolicy.ts';
import { contentSecurityPolicy } from './vite.csp.ts';

/**
 * `npm start` (mode "start") opens the app in a browser where there is a desktop to open one on. Without one
 * (a server, SSH, CI) Vite's xdg-open would fail with a stack trace: the address it prints is enough there.
 */
function canOpenBrowser(): boolean {
  if (process.env.CI || process.env.BROWSER === 'none') return false;
  if (process.platform === 'darwin' || process.platform === 'win32') return true;
  if (!process.env.DISPLAY && !process.env.WAYLAND_DISPLAY) return false;
  return (process.env.PATH ?? '').split(delimiter).some((dir) => existsSync(join(dir, 'xdg-open')));
}

// `npm run start:https` (dev server) and `npm run preview:https` (production build; basicSsl also sets
// preview.https) use mode "https": TLS with a self-signed certificate on the LAN, because HoloLens 2 Edge
// offers WebXR only to secure origins.
export default defineConfig(({ mode }) => ({
  plugins: [contentSecurityPolicy(), ...(mode === 'https' ? [basicSsl()] : [])],
  // No SPA fallback: a wrong model URL must answer 404, not index.html.
  appType: 'mpa',
  server: {
    port: 5173,
    strictPort: true,
    host: mode === 'https' ? '0.0.0.0' : '127.0.0.1',
    open: mode === 'start' && canOpenBrowser(),
  },
  // The CSP travels as response headers on every file, workers' scripts included (a worker takes its policy
  // from its own response); the build's index.html carries a <meta> copy for hosts that send none.
  preview: {
    port: 4173,
    strictPort: true,
    host: mode === 'https' ? '0.0.0.0' : '127.0.0.1',
    headers: APP_SECURITY_HEADERS,
  },
  // three-mesh-bvh's worker entry uses `new URL(..., import.meta.url)`, which the dev pre-bundler once broke.
  optimizeDeps: { exclude: ['three-mesh-bvh'], include: ['xatlas-web'] },
  worker: { format: 'es' },
  build: { target: 'es2022', sourcemap: true, chunkSizeWarningLimit: 1500 },
  test: {
    environment: 'node',
    include: ['tests/**/*.test.ts'],
    setupFiles: ['tests/setup/nodeGlobals.ts'],
    testTimeout: 60_000,
    // Vitest leaves a core free by default (one worker on CI's two): CI has nothing else to run meanwhile.
    ...(process.env.CI ? { maxWorkers: '100%' } : {}),
  },
}));
