import { type Browser, type BrowserContext, expect, type Page } from '@playwright/test';
import { collectErrors } from './helpers';
import { openDrawingMenu } from './persistence';

/**
 * Where the desktop collaboration specs open the app: the dev server (`E2E_PORT`), which sends no CSP. Their servers
 * listen on free ports, several at once, and the production build's policy lets a page reach room endpoints over
 * plain http only on the default port (1234) on loopback; xrCollab.spec.ts tests the build on that port.
 */
export const COLLAB_BASE_URL = process.env.E2E_BASE_URL ?? `http://127.0.0.1:${process.env.E2E_PORT ?? 5173}`;

/**
 * The pages of the collaboration specs: each participant a browser context of its own (its own storage, its own
 * awareness client), on the default rock.
 */
export class CollabPages {
  readonly contexts: BrowserContext[] = [];
  /** Each page's console and page errors, in opening order. */
  readonly errors: string[][] = [];

  constructor(private readonly browser: Browser) {}

  /** Opens `url` in a new context and waits until the app is ready. */
  async open(url: string): Promise<Page> {
    const context = await this.browser.newContext();
    this.contexts.push(context);
    const page = await context.newPage();
    this.errors.push(collectErrors(page));
    await page.goto(url);
    await page.waitForFunction(() => window.draw2vector?.state().ready === true, null, { timeout: 120_000 });
    return page;
  }

  async close(): Promise<void> {
    for (const context of this.contexts.splice(0)) await context.close();
  }

  /** The errors of every page but those of a connection coming and going. */
  unexpectedErrors(): string[] {
    return this.errors.flat().filter((e) => !/WebSocket|ERR_INTERNET_DISCONNECTED|net::/.test(e));
  }
}

/** Share ▸ Create room on `server` from the page's Drawing menu; returns the edit link, once the page is in the room. */
export async function shareRoom(page: Page, server: string): Promise<string> {
  await openDrawingMenu(page);
  await page.getByTestId('share-open').click();
  await page.getByTestId('share-server').fill(server);
  await page.getByTestId('share-create').click();
  await expect(page.getByTestId('share-result')).toBeVisible();
  const editLink = await page.getByTestId('share-edit-link').inputValue();
  await page.getByTestId('share-close').click();
  await waitJoined(page);
  return editLink;
}

/** Waits until the page is in the room with its document mirrored, and its paint shows the document. */
export async function waitJoined(page: Page): Promise<void> {
  await page.waitForFunction(() => {
    const c = window.draw2vector!.state().collab;
    return c.joined && c.synced;
  });
  await page.evaluate(() => window.draw2vector!.whenPainted());
}

/** The edit link of `link` with another server (`collab=`): the same room through another instance. */
export function onServer(link: string, server: string): string {
  const url = new URL(link);
  url.searchParams.set('collab', server);
  return url.toString();
}
