/**
 * Live collaboration in the app (issue 16): Share (create a room for the open model and drawing), joining by link or
 * room code, the status chip, and leaving. The room's connection and mirror are a {@link CollabSession}'s; this
 * controller decides which model and document it mirrors and that nothing the user drew is lost on the way:
 * - a joiner opens the room's model first: a library model directly, a URL when the link named it (any other
 *   address the room holds is only offered, as a button), a file by asking for it and checking its SHA-256;
 * - a joiner's own strokes and curves that the room lacks are kept as a session file in the browser (and offered
 *   as a download) before the document becomes the room's;
 * - a view-only participant's drawing is read-only here too (the server refuses its updates anyway);
 * - opening another model, or Leave, ends the session: the drawing stays as it is, autosaved as usual.
 */
import type { Awareness } from 'y-protocols/awareness';
import { CollabSession, type CollabStatus } from '../collab/CollabSession';
import { createRoom, resolveRoomCode } from '../collab/roomApi';
import {
  defaultServerUrl,
  formatRoomLink,
  normalizeRoomCode,
  parseRoomLink,
  parseServerUrl,
  type RoomLink,
  type RoomModel,
  type RoomRole,
  sameRoomModel,
} from '../core/collab/roomLink';
import { decodeRecordValue, recordsMap } from '../core/collab/yRecords';
import { recordsEqual } from '../core/document/records';
import { SESSION_EXTENSION } from '../core/session/sessionFile';
import type { LoadedModel, ModelSource } from '../scene/loading/loadModel';
import type { AppShell } from './AppShell';
import type { DrawingController } from './DrawingController';
import { downloadBlob } from './download';
import type { LibraryEntry } from './library';
import type { ModelController } from './ModelController';
import type { PersistenceController } from './PersistenceController';
import { formatCode, ShareDialog } from './ShareDialog';

export interface CollabDeps {
  drawing: DrawingController;
  models: ModelController;
  persistence: PersistenceController;
  shell: AppShell;
  library: () => readonly LibraryEntry[];
  /** The page's address (links are made from it, and the default server from its host). */
  pageUrl: () => string;
}

/** What the QA handle reports of live collaboration. */
export interface CollabQaState {
  /** `none` outside a room; `joining` while the room's model opens (or its file is awaited). */
  status: 'none' | 'joining' | CollabStatus;
  roomId: string | null;
  role: RoomRole | null;
  /** Connected and holding the room's state. */
  synced: boolean;
  /** The document is mirrored into the room. */
  joined: boolean;
  lastError: string | null;
  /** Local changes the server has not confirmed. */
  unsyncedChanges: number;
  /** Shared values refused as malformed. */
  rejectedRecords: number;
}

/** Where to join: a link's room, or a code's. */
interface JoinTarget {
  readonly server: string;
  readonly roomId: string;
  readonly role: RoomRole;
  readonly token: string;
  readonly password?: string;
  /** The model the link opened the page with: the only address a room may open without asking. */
  readonly linkModel?: RoomLink['model'];
}

export class CollabController {
  private session: CollabSession | null = null;
  /** Set while the session opens the room's model itself (that model change does not end the session). */
  private opening = false;
  /** The room draws on a file the user is asked to open. */
  private awaitedFile: Extract<RoomModel, { kind: 'file' }> | null = null;
  /** A join that waits for the room's password. */
  private passwordFor: JoinTarget | null = null;
  /** The last server the user chose, for Share and Join by code. */
  private server: string;
  private readonly dialog: ShareDialog;
  /** The session whose join is being finished (a newer session's join is not held up by an older one's). */
  private joining: CollabSession | null = null;
  /** The session Share is creating, until it joins the open drawing: a model switch meanwhile abandons the share. */
  private sharing: CollabSession | null = null;
  /** A Share under way (from the room's creation on): a second one (the XR panel's, the dialog's) waits for it. */
  private shareInFlight = false;
  /** Whether the user has seen the page's Share dialog (and so its server address) in this page. */
  private dialogSeen = false;
  /** The code of the room created here (a joiner has none: the host reads theirs aloud). */
  private roomCode: string | null = null;
  private note = '';
  /** Called when a session starts or ends (null), for presence: it reads the session's `awareness`. */
  onSession: (session: CollabSession | null) => void = () => {};
  /** The XR panel's Room note changed: the room code, or how Share goes (a headset shows no dialog). */
  onRoomNote: (note: string) => void = () => {};

  constructor(private readonly deps: CollabDeps) {
    const linked = parseRoomLink(new URL(deps.pageUrl()).search);
    this.server =
      linked.kind === 'link' ? linked.link.server : linked.kind === 'none' && linked.server ? linked.server : '';
    this.dialog = new ShareDialog(document.body, {
      create: (server, password, codeRole) => void this.share(server, password, codeRole),
      joinByCode: (server, code) => void this.joinByCode(server, code),
      submitPassword: (password) => {
        const target = this.passwordFor;
        if (!target) return;
        this.passwordFor = null;
        this.dialog.hidePasswordPrompt();
        void this.join({ ...target, password });
      },
      leave: () => this.leave('You left the room: the drawing stays here as it is.'),
    });
    deps.shell.onShare = () => this.openDialog();
    this.showStatus();
  }

  /** The provider's presence (y-protocols Awareness) of the current room, for the presence code. */
  get awareness(): Awareness | null {
    return this.session?.awareness ?? null;
  }

  get currentSession(): CollabSession | null {
    return this.session;
  }

  /** The XR panel's Room note: "Code K7M-4QX" once a room was created here, Share's progress or failure, or empty. */
  get roomNote(): string {
    return this.note;
  }

  /** The XR panel's Share: out of a room, creates one with the dialog's settings; in a room, shows its code. */
  shareFromXr(): void {
    if (this.shareInFlight) return;
    if (this.session) {
      this.setNote(this.roomCode ? `Code ${formatCode(this.roomCode)}` : 'Code: the host has it');
      return;
    }
    const [server, password, codeRole] = this.dialog.createSettings();
    const chosen = server || this.server || defaultServerUrl(this.deps.pageUrl());
    // The headset shows no server field: a server other than the page's own must have been seen in the page's
    // dialog first, or a crafted link (?collab=) would have the host's drawing uploaded wherever it names.
    if (!this.dialogSeen && chosen !== defaultServerUrl(this.deps.pageUrl())) {
      this.setNote('Share from the page first (its server is not this one)');
      return;
    }
    void this.share(chosen, password, codeRole);
  }

  /** The XR panel's Join by code, once the session has ended: the dialog's code field, focused. */
  openJoinByCode(): void {
    this.dialog.openJoinByCode(this.server || defaultServerUrl(this.deps.pageUrl()));
  }

  /** At start, once the first model is open: joins the room the page's link names, or says what is wrong with it. */
  async joinFromPage(): Promise<void> {
    const library = this.deps.library();
    const parsed = parseRoomLink(new URL(this.deps.pageUrl()).search, (id) => library.some((e) => e.id === id));
    if (parsed.kind === 'invalid') {
      this.deps.shell.showMessage('error', parsed.error);
      return;
    }
    if (parsed.kind === 'none') return;
    const { link } = parsed;
    await this.join({ ...link, linkModel: link.model });
  }

  /** Called after every model change (after the drawing and the autosave took the new model). */
  modelChanged(model: LoadedModel): void {
    if (this.opening || !this.session) return;
    if (this.sharing === this.session) {
      this.abandonShare(this.sharing);
      return;
    }
    const awaited = this.awaitedFile;
    if (awaited) {
      if (model.contentHash === awaited.sha256) {
        this.awaitedFile = null;
        void this.finishJoin(this.session);
        return;
      }
      this.deps.shell.showMessage(
        'warning',
        `${model.name} is not the room's file (its content differs from ${awaited.name}): open ${awaited.name} to join the room.`,
      );
      return;
    }
    this.leave(`You left the room: ${model.name} was opened, and the room draws on another model.`);
  }

  qaState(): CollabQaState {
    const s = this.session;
    return {
      status: !s ? 'none' : s.status === 'synced' && !s.isJoined ? 'joining' : s.status,
      roomId: s?.roomId ?? null,
      role: s?.role ?? null,
      synced: s?.status === 'synced',
      joined: s?.isJoined ?? false,
      lastError: s?.lastError ?? null,
      unsyncedChanges: s?.unsyncedChanges ?? 0,
      rejectedRecords: s?.rejectedRecords ?? 0,
    };
  }

  private openDialog(): void {
    this.dialogSeen = true;
    this.dialog.open(this.server || defaultServerUrl(this.deps.pageUrl()));
  }

  /** Share ▸ Create: a room on `serverText` for the open model; this participant hosts it. */
  private async share(serverText: string, password: string | undefined, codeRole: RoomRole): Promise<void> {
    const { models, shell, drawing } = this.deps;
    const server = parseServerUrl(serverText);
    if (!server.ok) return this.dialog.showError(`The server's address: ${server.error}.`);
    const model = models.model;
    const doc = drawing.session?.doc;
    if (!model || !doc) return this.dialog.showError('Open a model first: a room shares a model and its drawing.');
    if (this.shareInFlight) return;
    const roomModel = this.roomModelOf(model);
    this.dialog.showError(null);
    this.dialog.setBusy('Creating the room…');
    this.setNote('Creating the room…');
    this.shareInFlight = true;
    let started: CollabSession | null = null;
    try {
      const room = await createRoom(server.url, { password, codeRole });
      this.server = server.url;
      // Another model opened while the room was created: the room would hold the old model's drawing.
      if (models.model !== model || drawing.session?.doc !== doc) return this.abandonShare(null);
      // A room joined meanwhile (a link, a code) stays: this share is dropped, not that session.
      if (this.session) return this.dialog.showError('Another room was joined meanwhile: nothing was shared.');
      const session = this.startSession({
        server: server.url,
        roomId: room.roomId,
        role: 'edit',
        token: room.editToken,
        password,
      });
      started = session;
      this.sharing = session;
      // Rejects when the session ends first (Leave; a model switch, where modelChanged abandons the share and says so).
      await session.whenSynced();
      if (!this.isCurrent(session)) return;
      this.sharing = null;
      session.setRoomModel(roomModel);
      session.join(doc);
      this.showStatus();
      this.roomCode = room.code;
      this.setNote(`Code ${formatCode(room.code)}`);
      const linkModel = roomModel.kind === 'file' ? undefined : roomModel;
      const link = (role: RoomRole, token: string) =>
        formatRoomLink(this.deps.pageUrl(), {
          roomId: room.roomId,
          role,
          token,
          server: server.url,
          ...(linkModel && { model: linkModel }),
        });
      this.dialog.showRoom({
        editLink: link('edit', room.editToken),
        viewLink: link('view', room.viewToken),
        code: room.code,
        codeRole: room.codeRole,
        codeExpiresAt: room.codeExpiresAt,
      });
      shell.showMessage(
        'info',
        `Room created${room.hasPassword ? ' with a password' : ''}: send the edit or view-only link, or show the QR code or the room code.${roomModel.kind === 'file' ? ` The others open ${roomModel.name} themselves: the room checks it by its hash.` : ''}`,
      );
    } catch (error) {
      // Ended meanwhile (Leave, a model switch, another join): that path has said what happened.
      if (started && this.session !== started) return;
      this.dialog.showError(`The room could not be created: ${(error as Error).message}`);
      if (started && started.status !== 'synced') this.endSession();
      this.setNote('No room: see the page');
    } finally {
      if (this.sharing === started) this.sharing = null;
      this.shareInFlight = false;
      this.dialog.setBusy(null);
    }
  }

  /** Whether `session` is still the current one (after an await: Leave, a model switch or a join may have ended it). */
  private isCurrent(session: CollabSession): boolean {
    return this.session === session;
  }

  /**
   * Ends a share whose model was replaced before the room held its drawing (its session, when it had started), with
   * one message wherever it happened.
   */
  private abandonShare(session: CollabSession | null): void {
    this.sharing = null;
    if (session && this.session === session) this.endSession();
    this.setNote('No room: the model changed');
    this.dialog.showError(
      `Another model was opened while the room was being created: nothing was shared. Share again to share ${this.deps.models.model?.name ?? 'the open model'}.`,
    );
  }

  /** Join by code: the server resolves the code to the room and its link's token. */
  private async joinByCode(serverText: string, typed: string): Promise<void> {
    const server = parseServerUrl(serverText || this.server || defaultServerUrl(this.deps.pageUrl()));
    if (!server.ok) return this.dialog.showError(`The server's address: ${server.error}.`);
    const code = normalizeRoomCode(typed);
    if (!code) return this.dialog.showError('A room code has 6 letters and digits (for example K7M-4QX).');
    this.dialog.showError(null);
    this.dialog.setBusy('Looking the code up…');
    try {
      const resolved = await resolveRoomCode(server.url, code);
      this.server = server.url;
      this.dialog.close();
      await this.join({ server: server.url, roomId: resolved.roomId, role: resolved.role, token: resolved.token });
    } catch (error) {
      this.dialog.showError(`The code ${typed.trim()} did not open a room: ${(error as Error).message}.`);
    } finally {
      this.dialog.setBusy(null);
    }
  }

  /** Connects, then opens the room's model and joins its document (see the class comment). */
  private async join(target: JoinTarget): Promise<void> {
    const { shell } = this.deps;
    const session = this.startSession(target);
    try {
      await session.whenSynced();
    } catch (error) {
      // A refused session stays (stopped) until the next join or Leave: the chip and the QA state say why.
      if (this.session !== session) return;
      const message = (error as Error).message;
      shell.showMessage('error', message);
      if (/password/i.test(message)) {
        this.passwordFor = target;
        this.openDialog();
        this.dialog.askPassword();
      }
      return;
    }
    if (this.session !== session) return;
    const roomModel = session.roomModel;
    if (roomModel && !(await this.openRoomModel(session, roomModel, target))) return;
    await this.finishJoin(session);
  }

  /**
   * Makes the room's model the open one. False when the session must wait (a file to open, an address to confirm)
   * or ended meanwhile.
   */
  private async openRoomModel(session: CollabSession, roomModel: RoomModel, target: JoinTarget): Promise<boolean> {
    const { models, shell } = this.deps;
    const current = models.model;
    if (current && sameRoomModel(this.roomModelOf(current), roomModel)) return true;
    if (roomModel.kind === 'file') {
      this.awaitedFile = roomModel;
      this.showStatus();
      shell.showMessage(
        'warning',
        `This room draws on ${roomModel.name} (${formatBytes(roomModel.bytes)}), a file from the host's computer: open the same file (Open file… or drop it) to join. It is checked by its SHA-256.`,
      );
      return false;
    }
    let source: ModelSource;
    let libraryId: string | null = null;
    if (roomModel.kind === 'library') {
      const entry = this.deps.library().find((e) => e.id === roomModel.id);
      if (!entry) {
        this.leave(`This room draws on the library model "${roomModel.id}", which this app's library does not have.`);
        return false;
      }
      source = entry.source;
      libraryId = entry.id;
    } else {
      source = { kind: 'url', url: roomModel.url };
      // An address that only the room names (not the link the user opened) is fetched only when the user says so.
      if (!(target.linkModel?.kind === 'url' && sameRoomModel(target.linkModel, roomModel))) {
        shell.showMessage('warning', `This room draws on the model at ${roomModel.url}.`, {
          label: 'Open it and join',
          testId: 'collab-open-room-model',
          run: () =>
            void this.loadForSession(session, source, null).then((ok) => {
              if (ok) void this.finishJoin(session);
            }),
        });
        return false;
      }
    }
    return this.loadForSession(session, source, libraryId);
  }

  private async loadForSession(session: CollabSession, source: ModelSource, libraryId: string | null) {
    this.opening = true;
    let loaded: boolean;
    try {
      loaded = await this.deps.models.load(source, libraryId);
    } finally {
      this.opening = false;
    }
    if (this.session !== session) return false;
    if (!loaded) this.leave('The room’s model could not be opened (see the message above): you are not in the room.');
    return loaded;
  }

  /** Once the room's model is open and its autosave restored: keeps what only this drawing has, then joins. */
  private async finishJoin(session: CollabSession): Promise<void> {
    const { drawing, persistence, shell } = this.deps;
    if (this.joining === session) return;
    this.joining = session;
    try {
      await persistence.attached;
      const doc = drawing.session?.doc;
      const model = this.deps.models.model;
      if (this.session !== session || !doc || !model) return;
      // A viewer takes the room's drawing even when the room is empty: their own is kept first as well.
      const mine = session.roomHasDrawing || session.role === 'view' ? this.drawnOnlyHere() : 0;
      if (mine > 0) {
        const file = persistence.sessionFile();
        if (file) {
          const name = file.name.replace(SESSION_EXTENSION, `-mine${SESSION_EXTENSION}`);
          const download = () => downloadBlob(new Blob([file.text], { type: 'application/json' }), name);
          const kept = persistence.keepsSessions && (await persistence.saveDrawing(false));
          if (this.session !== session) return;
          const what = `Your own drawing on ${model.name} (${mine === 1 ? '1 stroke or curve' : `${mine} strokes and curves`} the room does not have)`;
          // Not kept in the browser (no storage, or it failed): the file is the only copy, so it downloads now.
          if (!kept) download();
          shell.showMessage(
            kept ? 'info' : 'warning',
            kept
              ? `${what} is kept: saved in this browser before joining. Open it again after leaving the room (Drawing ▸ Open drawing…).`
              : `${what} could not be kept in this browser: it was downloaded as ${name} before joining.`,
            { label: `Download ${name}`, testId: 'collab-download-mine', run: download },
          );
        }
      }
      // Read-only before the room's drawing comes in: nothing drawn in between may reach the mirror.
      if (session.role === 'view') drawing.readOnly = true;
      session.join(doc);
      if (!session.roomModel && session.role === 'edit') session.setRoomModel(this.roomModelOf(model));
      if (session.role === 'view') drawing.refresh();
      this.showStatus();
      shell.showMessage(
        'info',
        session.role === 'view'
          ? 'You joined the room view-only: you see every change live, and cannot draw.'
          : 'You joined the room: everything drawn here is shared live.',
      );
    } finally {
      if (this.joining === session) this.joining = null;
    }
  }

  /** Strokes and curves of the open document that the room lacks or holds otherwise. */
  private drawnOnlyHere(): number {
    const session = this.session;
    const doc = this.deps.drawing.session?.doc;
    if (!session || !doc) return 0;
    const shared = recordsMap(session.ydoc);
    let count = 0;
    for (const record of [...doc.getStrokes(), ...doc.getCurves()]) {
      const value = shared.get(record.id);
      const decoded = value === undefined ? null : decodeRecordValue(record.id, value);
      if (!decoded?.ok || !recordsEqual(decoded.record, record)) count++;
    }
    return count;
  }

  /** The room model of the open model: its library id, its URL, or (a file) its name, hash and size. */
  private roomModelOf(model: LoadedModel): RoomModel {
    const { models } = this.deps;
    const source = models.currentSource;
    if (models.currentLibraryId) return { kind: 'library', id: models.currentLibraryId };
    if (source?.kind === 'url') return { kind: 'url', url: new URL(source.url, this.deps.pageUrl()).toString() };
    const bytes = source?.kind === 'files' ? source.files.reduce((sum, f) => sum + f.size, 0) : 0;
    return { kind: 'file', name: model.name, sha256: model.contentHash, bytes };
  }

  private startSession(target: JoinTarget): CollabSession {
    this.endSession();
    const session = new CollabSession(target);
    session.onStatus = () => {
      if (this.session !== session) return;
      this.showStatus();
      // A refused session is over: presence stops with it (the session stays, to show why).
      if (session.status === 'refused') this.onSession(null);
    };
    this.session = session;
    this.dialog.setInRoom(true);
    this.showStatus();
    this.onSession(session);
    return session;
  }

  private leave(message: string): void {
    const session = this.session;
    if (!session) return;
    // Changes the server has not confirmed stay only here: said, so that nobody believes they are shared.
    const unshared =
      session.isJoined && session.role === 'edit' && (session.status !== 'synced' || session.unsyncedChanges > 0);
    this.endSession();
    if (unshared)
      message += ' Changes made since the connection was lost did not reach the room: they are in this drawing only.';
    this.forgetLinkInAddress();
    this.deps.shell.showMessage('info', message);
  }

  /** After leaving, a reload must not join again: the room's part of the address goes (the rest stays). */
  private forgetLinkInAddress(): void {
    const url = new URL(location.href);
    if (!url.searchParams.has('room')) return;
    for (const name of ['room', 'role', 'token']) url.searchParams.delete(name);
    history.replaceState(history.state, '', url);
  }

  /** Ends the session: provider destroyed, mirror disposed; a view-only drawing becomes editable again. */
  private endSession(): void {
    const session = this.session;
    if (!session) return;
    this.session = null;
    this.awaitedFile = null;
    const wasJoinedViewOnly = session.role === 'view' && session.isJoined;
    session.destroy();
    if (wasJoinedViewOnly) {
      this.deps.drawing.readOnly = !this.deps.persistence.state.writable;
      this.deps.drawing.refresh();
    }
    this.dialog.setInRoom(false);
    this.roomCode = null;
    this.setNote('');
    this.showStatus();
    this.onSession(null);
  }

  private setNote(note: string): void {
    if (note === this.note) return;
    this.note = note;
    this.onRoomNote(note);
  }

  private showStatus(): void {
    const s = this.session;
    if (!s) {
      this.deps.shell.setCollabStatus(null);
      return;
    }
    const state = this.qaState();
    const words: Record<CollabQaState['status'], string> = {
      none: '',
      joining: this.awaitedFile ? `waiting for ${this.awaitedFile.name}` : 'joining',
      connecting: 'connecting…',
      synced: 'live',
      offline: 'offline: drawing goes on, merged on reconnect',
      refused: 'refused',
      closed: 'closed',
    };
    const role = s.role === 'view' ? 'view only' : 'editing';
    const text = `Room ${s.roomId.slice(0, 4)}… · ${words[state.status]} · ${role}`;
    const detail = `Room ${s.roomId} on ${s.server}: ${words[state.status]}, ${role}.${s.lastError ? ` ${s.lastError}` : ''}`;
    this.deps.shell.setCollabStatus(text, state.status, detail);
  }
}

function formatBytes(bytes: number): string {
  if (bytes >= 1024 * 1024) return `${(bytes / (1024 * 1024)).toFixed(1)} MB`;
  return `${Math.max(1, Math.round(bytes / 1024))} kB`;
}
