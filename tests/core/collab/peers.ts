/**
 * Participants of a shared drawing, connected in memory: each has a document, its History, a Y.Doc and the mirror
 * between them. Updates are queued per participant as a provider would send them; tests deliver them when and in
 * the order they choose (delays, reordering, offline periods), or exchange whole states.
 */
import * as Y from 'yjs';
import { DocumentMirror, sanitizeRecords } from '../../../src/core/collab/DocumentMirror';
import { recordsMap } from '../../../src/core/collab/yRecords';
import type { DiffSource } from '../../../src/core/document/DrawingDocument';
import { DrawingDocument } from '../../../src/core/document/DrawingDocument';
import { createIdFactory } from '../../../src/core/document/ids';
import { serializeDocument } from '../../../src/core/document/serialize';
import { History } from '../../../src/core/history/History';
import { T0 } from '../document/fixtures';

export interface Peer {
  readonly name: string;
  readonly doc: DrawingDocument;
  readonly history: History;
  readonly ydoc: Y.Doc;
  readonly mirror: DocumentMirror;
  /** Every update this participant's Y.Doc emitted, in order (its own and those it received). */
  readonly sent: Uint8Array[];
  /** Sources of the diffs the document reported, in order. */
  readonly sources: DiffSource[];
  readonly rejected: [id: string, reason: string][];
}

/** A participant with ids `<kind>:<name>-00000001…`, a clock ticking 1 ms per read from T0, and Y client id `clientID`. */
export function makePeer(name: string, clientID: number): Peer {
  let now = T0;
  const doc = new DrawingDocument({ ids: createIdFactory(`${name}-`), now: () => ++now });
  const history = new History(doc);
  const ydoc = new Y.Doc();
  ydoc.clientID = clientID;
  const rejected: [string, string][] = [];
  const mirror = new DocumentMirror(doc, ydoc, {
    onRejected: (id, reason) => rejected.push([id, reason]),
    onError: (error) => {
      throw error;
    },
  });
  const sent: Uint8Array[] = [];
  ydoc.on('update', (update: Uint8Array) => sent.push(update));
  const sources: DiffSource[] = [];
  doc.subscribe((_diff, source) => sources.push(source));
  return { name, doc, history, ydoc, mirror, sent, sources, rejected };
}

/** Sends `to` what `from` has and `to` lacks (one state-vector exchange, as a provider's sync step). */
export function pull(to: Peer, from: Peer): void {
  Y.applyUpdate(to.ydoc, Y.encodeStateAsUpdate(from.ydoc, Y.encodeStateVector(to.ydoc)), 'network');
}

/** Full sync among all peers (everyone ends with every update). */
export function syncAll(peers: readonly Peer[]): void {
  for (const to of peers) for (const from of peers) if (to !== from) pull(to, from);
  for (const to of peers) for (const from of peers) if (to !== from) pull(to, from);
}

/** A host and the others joined to its room (the others get the room's state, then join). */
export function room(names: readonly string[]): Peer[] {
  const peers = names.map((name, i) => makePeer(name, i + 1));
  peers[0].mirror.join();
  for (const peer of peers.slice(1)) {
    pull(peer, peers[0]);
    peer.mirror.join();
  }
  return peers;
}

/** The document without its (per-client) active layer, as text: what every client must agree on. */
export function shared(peer: Peer): string {
  return serializeDocument({ records: peer.doc.getSnapshot().records });
}

/** The document that the Y state of `peer` stands for (sanitized), as text. */
export function sanitizedState(peer: Peer): string {
  // Through a document: it checks the result is a valid one, and lists records in its order.
  const doc = new DrawingDocument({ snapshot: { records: sanitizeRecords(recordsMap(peer.ydoc)).records } });
  return serializeDocument({ records: doc.getSnapshot().records });
}

/** Lets queued microtasks run (the mirror brings revived records in after the current change). */
export function settle(): Promise<void> {
  return new Promise((resolve) => setTimeout(resolve, 0));
}
