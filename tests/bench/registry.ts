/**
 * Every bench module, in the order they run. A module exports `entries(options): BenchEntry[]`
 * (see bench.ts); add new ones here.
 */

import * as autosaveBrowser from './autosaveBrowser.bench';
import * as baselines from './baselines.bench';
import type { BenchEntry, BenchOptions } from './bench';
import * as browserLoad from './browserLoad.bench';
import * as collab from './collab.bench';
import * as curves from './curves.bench';
import * as follow from './follow.bench';
import * as longSession from './longSession.bench';
import * as paintFrame from './paintFrame.bench';
import * as projection from './projection.bench';
import * as surface from './surface.bench';
import * as vectorize from './vectorize.bench';
import * as xrFrame from './xrFrame.bench';
import * as xrFrameBrowser from './xrFrameBrowser.bench';

const modules: { entries(options: BenchOptions): BenchEntry[] }[] = [
  surface,
  projection,
  xrFrame,
  vectorize,
  baselines,
  curves,
  follow,
  browserLoad,
  paintFrame,
  xrFrameBrowser,
  autosaveBrowser,
  longSession,
  collab,
];

export function allEntries(options: BenchOptions): BenchEntry[] {
  return modules.flatMap((m) => m.entries(options));
}
