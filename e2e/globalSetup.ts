/**
 * Once before every e2e run: builds the collaboration server the collab specs start (`npm run build:server`, under a
 * second). Once, not per spec: parallel workers rebuilding dist-server/ would delete files a running server loads.
 */
import { buildServer } from './collabServer';

export default function globalSetup(): void {
  buildServer();
}
