import { existsSync } from 'node:fs';
import { defineConfig } from '@playwright/test';

// Debian's Chromium where it exists (CI, our machines); Playwright's own browser elsewhere.
const executablePath = process.env.CHROMIUM_PATH ?? (existsSync('/usr/bin/chromium') ? '/usr/bin/chromium' : undefined);
// By default every spec runs against the production build, built once and served by `vite preview` (QA tests deployed URLs;
// and a third less time per test than the dev server, which sends hundreds of modules to every fresh profile).
// The desktop collaboration specs use the dev server (e2e/collabPages.ts says why); E2E_DEV=1 runs every desktop
// spec there (source maps, quicker edits). E2E_BASE_URL=https://… tests a deployed build (no local server).
const dev = Boolean(process.env.E2E_DEV);
const buildPort = Number(process.env.E2E_XR_PORT ?? process.env.E2E_BUILD_PORT ?? 4174);
const devPort = Number(process.env.E2E_PORT ?? 5173);
const deployed = process.env.E2E_BASE_URL;
const xrSpecs = /xr[A-Za-z]*\.spec\.ts$/;

export default defineConfig({
  testDir: 'e2e',
  // Builds the collaboration server once for the collab specs (e2e/collabServer.ts).
  globalSetup: './e2e/globalSetup.ts',
  // Two cores and software WebGL: generous timeouts; locally one test at a time, in CI three spec files at once
  // (the suite outgrew 25 minutes run one by one; most of a test's time is waiting on frames, workers and loads,
  // so three fit on two cores).
  workers: process.env.CI ? 3 : 1,
  fullyParallel: false,
  timeout: 180_000,
  expect: { timeout: 60_000 },
  retries: 0,
  reporter: process.env.CI ? [['list'], ['json', { outputFile: 'test-results/e2e.json' }]] : 'list',
  use: {
    baseURL: deployed ?? `http://127.0.0.1:${dev ? devPort : buildPort}`,
    viewport: { width: 900, height: 640 },
    trace: 'retain-on-failure',
    screenshot: 'only-on-failure',
    launchOptions: {
      executablePath,
      args: [
        '--use-angle=swiftshader',
        '--enable-unsafe-swiftshader',
        '--ignore-gpu-blocklist',
        '--disable-background-networking',
        '--disable-component-update',
        '--no-first-run',
      ],
    },
  },
  projects: [
    { name: 'desktop', testIgnore: xrSpecs },
    {
      name: 'xr',
      testMatch: xrSpecs,
      // The emulated headset renders both eyes into the page's canvas, every frame, in software GL: with 4× MSAA an
      // XR frame of the light rock took 73 ms at 640 × 400 instead of 123 ms at 900 × 640 (the default rock 170 vs
      // 225 ms). Without MSAA (the app's choice under software GL) it takes 49 ms at 640 × 400.
      use: { baseURL: deployed ?? `http://127.0.0.1:${buildPort}`, viewport: { width: 640, height: 400 } },
    },
  ],
  webServer: deployed
    ? undefined
    : [
        {
          command: `vite build --outDir dist-e2e --emptyOutDir && vite preview --outDir dist-e2e --port ${buildPort} --strictPort --host 127.0.0.1`,
          url: `http://127.0.0.1:${buildPort}`,
          reuseExistingServer: false,
          timeout: 180_000,
          // Vite 8.4 keeps a command lock; SIGINT lets it release before the next run.
          gracefulShutdown: { signal: 'SIGINT', timeout: 5_000 },
        },
        {
          command: `vite --port ${devPort} --strictPort --host 127.0.0.1`,
          url: `http://127.0.0.1:${devPort}`,
          reuseExistingServer: !process.env.CI,
          timeout: 120_000,
          gracefulShutdown: { signal: 'SIGINT', timeout: 5_000 },
        },
      ],
});
