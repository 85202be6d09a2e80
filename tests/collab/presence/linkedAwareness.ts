/**
 * Real y-protocols awarenesses of separate Y.Docs, linked as a provider links them: each local change is encoded
 * (encodeAwarenessUpdate) and applied to the others (applyAwarenessUpdate). Every message is kept, so tests count
 * what went over the "wire".
 */
import { Awareness, applyAwarenessUpdate, encodeAwarenessUpdate } from 'y-protocols/awareness';
import * as Y from 'yjs';

export interface LinkedPeer {
  readonly doc: Y.Doc;
  readonly awareness: Awareness;
  /** The awareness updates this peer sent. */
  readonly sent: Uint8Array[];
}

export function linkedPeers(...clientIds: number[]): LinkedPeer[] {
  const peers = clientIds.map((clientID) => {
    const doc = new Y.Doc();
    doc.clientID = clientID;
    return { doc, awareness: new Awareness(doc), sent: [] as Uint8Array[] };
  });
  for (const peer of peers) {
    peer.awareness.on(
      'update',
      ({ added, updated, removed }: { added: number[]; updated: number[]; removed: number[] }, origin: unknown) => {
        if (origin !== 'local') return;
        const update = encodeAwarenessUpdate(peer.awareness, [...added, ...updated, ...removed]);
        peer.sent.push(update);
        for (const other of peers) if (other !== peer) applyAwarenessUpdate(other.awareness, update, 'remote');
      },
    );
  }
  return peers;
}

/** Ends the peers' awareness timers. */
export function destroyPeers(peers: readonly LinkedPeer[]): void {
  for (const peer of peers) {
    peer.awareness.destroy();
    peer.doc.destroy();
  }
}
