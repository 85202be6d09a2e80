import type { CDPSession, Page } from '@playwright/test';

declare global {
  interface Window {
    __cspViolations?: string[];
    __ran?: number;
  }
}

interface CdpMessage {
  id?: number;
  method?: string;
  params?: {
    issue?: { code: string; details: { contentSecurityPolicyIssueDetails?: Record<string, unknown> } };
    entry?: { text: string; url?: string };
  };
}

const CSP_TEXT = /Content[- ]Security[- ]Policy/i;

/**
 * Records every Content-Security-Policy violation of a page and of its workers (dedicated and the decoders' blob
 * workers), from three places: the page's `securitypolicyviolation` events, console messages that name the policy,
 * and Chromium's CSP issues (CDP `Audits`), which are the only report a worker's violation leaves outside it (its
 * `securitypolicyviolation` fires in the worker's own scope). Call before the page opens.
 */
export async function watchCsp(page: Page): Promise<{ violations(): Promise<string[]> }> {
  const found: string[] = [];
  await page.addInitScript(() => {
    const seen: string[] = [];
    window.__cspViolations = seen;
    document.addEventListener('securitypolicyviolation', (e) => {
      seen.push(`${e.violatedDirective} blocked ${e.blockedURI || '(inline)'} in ${e.sourceFile}`);
    });
  });
  page.on('console', (m) => {
    if (CSP_TEXT.test(m.text())) found.push(`console: ${m.text()}`);
  });
  const cdp: CDPSession = await page.context().newCDPSession(page);
  const issue = (where: string, message: CdpMessage) => {
    const details = message.params?.issue?.details.contentSecurityPolicyIssueDetails;
    if (message.method === 'Audits.issueAdded' && details) found.push(`${where}: ${JSON.stringify(details)}`);
    const entry = message.params?.entry;
    if (message.method === 'Log.entryAdded' && entry && CSP_TEXT.test(entry.text))
      found.push(`${where}: ${entry.text}`);
  };
  cdp.on('Audits.issueAdded', (params) => issue('page', { method: 'Audits.issueAdded', params } as CdpMessage));
  // Workers: attached without flattening, so that this session talks to them through Target messages.
  const workerUrls = new Map<string, string>();
  let id = 1;
  cdp.on('Target.attachedToTarget', (e) => {
    workerUrls.set(e.sessionId, e.targetInfo.url.slice(0, 120));
    for (const method of ['Audits.enable', 'Log.enable'])
      void cdp
        .send('Target.sendMessageToTarget', { sessionId: e.sessionId, message: JSON.stringify({ id: id++, method }) })
        .catch(() => {});
  });
  cdp.on('Target.receivedMessageFromTarget', (e) =>
    issue(`worker ${workerUrls.get(e.sessionId) ?? e.sessionId}`, JSON.parse(e.message) as CdpMessage),
  );
  await cdp.send('Audits.enable');
  await cdp.send('Target.setAutoAttach', { autoAttach: true, waitForDebuggerOnStart: false, flatten: false });
  return {
    async violations() {
      const inPage = await page.evaluate(() => window.__cspViolations ?? []).catch(() => ['(page gone)']);
      return [...inPage.map((v) => `event: ${v}`), ...found];
    },
  };
}
