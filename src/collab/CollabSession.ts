/**
 * One participant's connection to a room (live collaboration, issue 16): a Y.Doc kept in step with the room by a
 * Hocuspocus provider, and, once joined, the {@link DocumentMirror} between it and a drawing's document.
 *
 * The session only connects and mirrors; what to open, what to keep and what to say is the CollabController's.
 * - `connecting` until the room's state has arrived (`synced`); `offline` when the connection drops after that:
 *   drawing goes on into the Y.Doc, and the provider sends what the room lacks when it reconnects (Yjs merges);
 * - `refused` when the server turns the credentials down (the provider is stopped: retrying cannot help);
 * - `closed` once {@link CollabSession.destroy} ran.
 * The provider's `awareness` (y-protocols) is exposed for presence, which lives elsewhere.
 */
import { HocuspocusProvider, HocuspocusProviderWebsocket, WebSocketStatus } from '@hocuspocus/provider';
import type { Awareness } from 'y-protocols/awareness';
import * as Y from 'yjs';
import { DocumentMirror } from '../core/collab/DocumentMirror';
import { parseRoomModel, ROOM_MAP, type RoomModel, type RoomRole } from '../core/collab/roomLink';
import { recordsMap } from '../core/collab/yRecords';
import type { DrawingDocument } from '../core/document/DrawingDocument';
import { encodeCredentials } from '../server/credentials';

export type CollabStatus = 'connecting' | 'synced' | 'offline' | 'refused' | 'closed';

export interface CollabSessionOptions {
  /** The sync server, ws: or wss:. */
  readonly server: string;
  readonly roomId: string;
  readonly role: RoomRole;
  readonly token: string;
  readonly password?: string;
  /** The WebSocket class where there is no global one (Node, in tests). */
  readonly WebSocketPolyfill?: unknown;
  /** Reconnection waits (ms): the first, and the longest one as it backs off. @default 500, 4000 */
  readonly reconnectDelayMs?: number;
  readonly maxReconnectDelayMs?: number;
}

export class CollabSession {
  readonly ydoc = new Y.Doc();
  readonly roomId: string;
  readonly role: RoomRole;
  readonly server: string;
  status: CollabStatus = 'connecting';
  /** Why the server refused, or the last problem a remote change caused; null when none. */
  lastError: string | null = null;
  /** Shared values the mirror refused (malformed or hostile records from the room). */
  rejectedRecords = 0;
  /** Called after every change of `status` (and of `lastError`). */
  onStatus: (session: CollabSession) => void = () => {};
  private readonly socket: HocuspocusProviderWebsocket;
  private readonly provider: HocuspocusProvider;
  private mirror: DocumentMirror | null = null;
  private joinedDoc: DrawingDocument | null = null;
  private readonly firstSync: Promise<void>;
  /** Rejects {@link whenSynced} (a no-op once it resolved). */
  private readonly failFirstSync: (error: Error) => void;
  private readonly stopWatchingNetwork: () => void;

  constructor(options: CollabSessionOptions) {
    this.roomId = options.roomId;
    this.role = options.role;
    this.server = options.server;
    this.socket = new HocuspocusProviderWebsocket({
      url: options.server,
      ...(options.WebSocketPolyfill !== undefined && { WebSocketPolyfill: options.WebSocketPolyfill }),
      delay: options.reconnectDelayMs ?? 500,
      minDelay: options.reconnectDelayMs ?? 500,
      maxDelay: options.maxReconnectDelayMs ?? 4000,
    });
    let synced: () => void = () => {};
    let refused: (error: Error) => void = () => {};
    this.firstSync = new Promise<void>((resolve, reject) => {
      synced = resolve;
      refused = reject;
    });
    this.failFirstSync = refused;
    // Awaited by join flows only: a refusal is reported through the status too.
    this.firstSync.catch(() => {});
    this.provider = new HocuspocusProvider({
      websocketProvider: this.socket,
      name: options.roomId,
      document: this.ydoc,
      token: encodeCredentials({
        token: options.token,
        ...(options.password !== undefined && { password: options.password }),
      }),
      onSynced: ({ state }) => {
        if (!state || this.status === 'refused' || this.status === 'closed') return;
        synced();
        this.setStatus('synced');
      },
      onAuthenticationFailed: ({ reason }) => {
        // A server shutting down refuses newcomers: the provider retries once it is back.
        if (reason === 'server stopping') {
          if (this.status === 'synced') this.setStatus('offline');
          return;
        }
        const message = describeRefusal(reason);
        this.lastError = message;
        this.setStatus('refused');
        refused(new Error(message));
        // The provider would retry forever with the same credentials.
        this.stopProvider();
      },
      onStatus: ({ status }) => {
        if (this.status === 'refused' || this.status === 'closed') return;
        // Before the first sync the session is connecting whatever the socket does; after it, a lost socket is offline.
        if (status === WebSocketStatus.Disconnected && this.status === 'synced') this.setStatus('offline');
      },
    });
    this.provider.attach();
    // The socket keeps every message sent while it was closed and sends them all on connecting, before the
    // authentication: stale presence (among it the provider's "everyone else left") and the offline updates, which
    // the sync after the authentication sends again anyway. They are dropped: the server bounds what may come before
    // the authentication, and would close a connection that queued a lot offline.
    this.socket.on('connect', () => {
      (this.socket as unknown as { messageQueue: unknown[] }).messageQueue = [];
    });
    // Closes the server means for good: retrying would be refused the same way, in a loop.
    this.socket.on('close', ({ event }: { event: { code: number } }) => {
      const problem = closeProblem(event.code);
      if (!problem || this.status === 'closed') return;
      this.lastError = problem;
      this.setStatus('refused');
      refused(new Error(problem));
      this.stopProvider();
    });
    this.stopWatchingNetwork = this.watchNetwork();
  }

  /**
   * A socket whose network went away is not closed by the browser: the provider would notice only after its
   * message timeout (30 s). The browser's offline event drops it at once (the provider retries, backing off), and
   * its online event reconnects without waiting for the next retry.
   */
  private watchNetwork(): () => void {
    if (typeof window === 'undefined') return () => {};
    const offline = () => {
      if (this.status !== 'synced' && this.status !== 'connecting') return;
      this.socket.onClose({ event: { code: 4000, reason: 'the browser went offline' } } as Parameters<
        HocuspocusProviderWebsocket['onClose']
      >[0]);
    };
    const online = () => {
      if (this.status === 'offline' || this.status === 'connecting') void this.socket.connect();
    };
    window.addEventListener('offline', offline);
    window.addEventListener('online', online);
    return () => {
      window.removeEventListener('offline', offline);
      window.removeEventListener('online', online);
    };
  }

  /** The provider's presence state (cursor, head, live strokes are put there by presence code). */
  get awareness(): Awareness | null {
    return this.provider.awareness;
  }

  /** Local changes the server has not confirmed yet (the provider's count). */
  get unsyncedChanges(): number {
    return this.provider.unsyncedChanges;
  }

  get isJoined(): boolean {
    return this.mirror?.isJoined === true;
  }

  /** The document mirrored into the room, once joined. */
  get document(): DrawingDocument | null {
    return this.joinedDoc;
  }

  /** Resolves once the room's state has arrived; rejects (with the message shown) if the server refuses. */
  whenSynced(): Promise<void> {
    return this.firstSync;
  }

  /** Whether the room holds records already (else the first to join fills it). */
  get roomHasDrawing(): boolean {
    return recordsMap(this.ydoc).size > 0;
  }

  /** The model the room draws on, as its host recorded it; undefined if none (or not a valid one). */
  get roomModel(): RoomModel | undefined {
    return parseRoomModel(this.ydoc.getMap(ROOM_MAP).get('model'));
  }

  /** Records the room's model (the host, or the first editor of a room without one). */
  setRoomModel(model: RoomModel): void {
    this.ydoc.getMap(ROOM_MAP).set('model', { ...model });
  }

  /**
   * Mirrors `doc` into the room (after {@link whenSynced}): an empty room receives it, otherwise it becomes the
   * room's document. Once only.
   */
  join(doc: DrawingDocument): void {
    if (this.mirror || this.status === 'closed' || this.status === 'refused') return;
    this.joinedDoc = doc;
    this.mirror = new DocumentMirror(doc, this.ydoc, {
      readOnly: this.role === 'view',
      onRejected: (id, reason) => {
        this.rejectedRecords++;
        this.lastError = `A change from the room was refused (${id.slice(0, 60)}): ${reason.slice(0, 200)}`;
        this.onStatus(this);
      },
      onError: (error) => {
        this.lastError = `A change from the room could not be shown: ${(error as Error)?.message ?? error}`;
        this.onStatus(this);
      },
    });
    this.mirror.join();
  }

  /** Leaves the room: the mirror stops (the document keeps what it shows), the provider disconnects. */
  destroy(): void {
    if (this.status === 'closed') return;
    // A join or a share still waiting for the first sync must not wait for ever: it sees the session closed.
    this.failFirstSync(new Error('The session was closed before the room synced.'));
    this.mirror?.dispose();
    this.mirror = null;
    this.stopProvider();
    this.ydoc.destroy();
    this.setStatus('closed');
  }

  private stopProvider(): void {
    this.stopWatchingNetwork();
    this.provider.destroy();
    this.socket.destroy();
  }

  private setStatus(status: CollabStatus): void {
    this.status = status;
    this.onStatus(this);
  }
}

/** Why the server closed the socket, when retrying cannot help (its close codes: src/server/collabServer.ts). */
export function closeProblem(code: number): string | null {
  if (code === 1009)
    return 'the drawing is larger than this server accepts in one message: its host can raise --max-message-mib';
  if (code === 4400) return 'the server refused a message from this app as malformed (are both the same version?)';
  return null;
}

/** The server's refusal reasons (src/server/roomStore.ts), in the user's words. */
export function describeRefusal(reason: string): string {
  switch (reason) {
    case 'invalid token':
      return 'The room refused this link: its token is not valid (a mistyped, cut or altered link, or a link of another server).';
    case 'no such room':
      return 'This room does not exist on the server (a link of another server, or its data was removed).';
    case 'password required':
      return 'This room has a password: enter it to join.';
    case 'wrong password':
      return 'Wrong password for this room.';
    case 'malformed credentials':
      return 'The room refused the credentials (malformed).';
    default:
      return `The room refused to let this participant in: ${reason.slice(0, 200)}`;
  }
}
