import type { Awareness } from 'y-protocols/awareness';
import { MAX_PARTICIPANTS, type PresenceState, sanitizePresence } from '../../core/collab/presence';

/** One remote participant as the QA handle reports it (e2e: B sees A's cursor and stroke in progress). */
export interface PresenceQaParticipant {
  clientId: number;
  name: string;
  colour: string;
  role: PresenceState['user']['role'];
  inXr: boolean;
  cursor: [number, number, number] | null;
  hasRay: boolean;
  hasHead: boolean;
  /** The live stroke's id and how many points of it arrived, or null when they draw nothing. */
  liveStroke: { id: number; points: number } | null;
}

export type PresenceListener = (participants: ReadonlyMap<number, PresenceState>, changed: readonly number[]) => void;

/**
 * The other participants' presence, as the room's awareness reports it: every remote state sanitized once when it
 * changes (it is hostile input), the local client left out. A state that is no participant (empty, garbage) counts
 * as absent, and beyond {@link MAX_PARTICIPANTS} newcomers wait until someone leaves. Listeners (the view, the list,
 * Follow) get the whole map and the client ids that changed.
 */
export class RemotePresence {
  private readonly states = new Map<number, PresenceState>();
  private readonly listeners = new Set<PresenceListener>();
  private readonly onChange = ({
    added,
    updated,
    removed,
  }: {
    added: number[];
    updated: number[];
    removed: number[];
  }) => this.update([...added, ...updated, ...removed]);

  constructor(private readonly awareness: Awareness) {
    awareness.on('change', this.onChange);
    this.update([...awareness.getStates().keys()]);
  }

  get participants(): ReadonlyMap<number, PresenceState> {
    return this.states;
  }

  get localClientId(): number {
    return this.awareness.clientID;
  }

  /** Calls `listener` on every change; returns the unsubscribe. */
  subscribe(listener: PresenceListener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  qaState(): PresenceQaParticipant[] {
    return [...this.states].map(([clientId, s]) => ({
      clientId,
      ...s.user,
      cursor: s.cursor ? [...s.cursor.point] : null,
      hasRay: !!s.ray,
      hasHead: !!s.head,
      liveStroke: s.liveStroke ? { id: s.liveStroke.id, points: s.liveStroke.points.length / 3 } : null,
    }));
  }

  dispose(): void {
    this.awareness.off('change', this.onChange);
    this.listeners.clear();
    this.states.clear();
  }

  private update(clientIds: readonly number[]): void {
    const changed: number[] = [];
    const all = this.awareness.getStates();
    for (const id of clientIds) {
      if (id === this.awareness.clientID) continue;
      const state = sanitizePresence(all.get(id));
      if (state && !this.states.has(id) && this.states.size >= MAX_PARTICIPANTS) continue;
      if (state) this.states.set(id, state);
      else if (!this.states.delete(id)) continue;
      changed.push(id);
    }
    if (changed.length === 0) return;
    for (const listener of this.listeners) listener(this.states, changed);
  }
}
