import { expect, type Page, test } from '@playwright/test';
import { openApp } from './helpers';

/** What overflows: the banner's text, the toolbar's rows, and anything outside the side panel. */
async function layoutProblems(page: Page): Promise<{ banner: string; toolbarRows: number; outside: string[] }> {
  return page.evaluate(() => {
    const banner = document.querySelector('[data-testid="mode-banner"]') as HTMLElement;
    const toolbar = document.querySelector('.toolbar') as HTMLElement;
    const panel = document.querySelector('.panel-host') as HTMLElement;
    const tops = new Set<number>();
    for (const child of Array.from(toolbar.children) as HTMLElement[]) {
      const box = child.getBoundingClientRect();
      // Items are centred in their row: one row, one centre line.
      if (box.width > 0 && getComputedStyle(child).display !== 'none')
        tops.add(Math.round((box.top + box.bottom) / 16));
    }
    const p = panel.getBoundingClientRect();
    const outside: string[] = [];
    if (panel.scrollWidth > panel.clientWidth)
      outside.push(`panel scrollWidth ${panel.scrollWidth} > ${panel.clientWidth}`);
    for (const el of Array.from(panel.querySelectorAll('*')) as HTMLElement[]) {
      const box = el.getBoundingClientRect();
      if (box.width === 0 || box.height === 0) continue;
      if (box.left < p.left - 0.5 || box.right > p.right + 0.5)
        outside.push(
          `${el.tagName.toLowerCase()}${el.dataset.testid ? `[${el.dataset.testid}]` : ''} ${box.left}–${box.right}`,
        );
    }
    const clipped = banner.scrollWidth > banner.clientWidth + 1 || banner.scrollHeight > banner.clientHeight + 1;
    return { banner: clipped ? `clipped: ${banner.textContent}` : '', toolbarRows: tops.size, outside };
  });
}

for (const width of [900, 1280, 1400]) {
  test(`at ${width} px the banner shows whole, the toolbar keeps its row and the panel holds its controls`, async ({
    page,
  }) => {
    await page.setViewportSize({ width, height: 800 });
    await openApp(page);
    for (const tool of ['freehand', 'vector', 'eraser'] as const) {
      await page.evaluate((t) => window.draw2vector!.setTool(t), tool);
      const problems = await layoutProblems(page);
      expect(problems.banner, tool).toBe('');
      expect(problems.outside, tool).toEqual([]);
      if (width >= 1280) expect(problems.toolbarRows, `${tool}: toolbar rows`).toBe(1);
    }
    // With the Study section and the Analysis panel open too.
    await page.getByTestId('study-toggle').click();
    await page.getByTestId('analysis-toggle').click();
    await expect(page.getByTestId('study-panel')).toBeVisible();
    await expect(page.getByTestId('analysis-panel')).toBeVisible();
    const problems = await layoutProblems(page);
    expect(problems.banner, 'panels open').toBe('');
    expect(problems.outside, 'panels open').toEqual([]);
    if (width >= 1280) expect(problems.toolbarRows, 'panels open: toolbar rows').toBe(1);
    const analysisInView = await page.evaluate(() => {
      const a = document.querySelector('[data-testid="analysis-panel"]')!.getBoundingClientRect();
      const v = document.querySelector('.viewport')!.getBoundingClientRect();
      return a.left >= v.left - 0.5 && a.right <= v.right + 0.5 && a.top >= v.top - 0.5 && a.bottom <= v.bottom + 0.5;
    });
    expect(analysisInView, 'the Analysis panel lies over the 3D view').toBe(true);
  });
}
