import { expect, test } from '@playwright/test';
import { watchCsp } from './cspWatch';
import { enterXr, frames, openXrApp } from './xrHelpers';

// The XR project runs against the production build served by `vite preview`, which sends the CSP.
test('the app under ?xr=emulate enters AR with no CSP violation in the page or its workers', async ({ page }) => {
  const csp = await watchCsp(page);
  await openXrApp(page, 'hololens2');
  await expect(page.locator('meta[http-equiv="Content-Security-Policy"]')).toHaveCount(1);
  const xr = await enterXr(page, 'ar');
  expect(xr.presenting).toBe(true);
  await frames(page, 5);
  expect(await csp.violations()).toEqual([]);
});
