/**
 * The Share dialog of live collaboration: the server's address, an optional password and Create; then the edit and
 * view links (Copy), a QR code of either, and the short room code with its expiry; "Join by code" for a headset's
 * keyboard; the password prompt of a room that has one; Leave. Plain DOM with `data-testid`s; every text that comes
 * from a server or a link is set through `textContent` or an input's value, never parsed as HTML.
 */
import { create as createQr } from 'qrcode';

export interface SharedRoom {
  readonly editLink: string;
  readonly viewLink: string;
  readonly code: string;
  readonly codeRole: 'edit' | 'view';
  /** Milliseconds since the epoch. */
  readonly codeExpiresAt: number;
}

export interface ShareIntents {
  create(server: string, password: string | undefined, codeRole: 'edit' | 'view'): void;
  joinByCode(server: string, code: string): void;
  submitPassword(password: string): void;
  leave(): void;
}

/** Pixels per QR module, and the quiet zone around the code (in modules, as the standard asks). */
const QR_MODULE_PX = 4;
const QR_QUIET_MODULES = 4;

export class ShareDialog {
  readonly element: HTMLElement;
  private readonly server: HTMLInputElement;
  private readonly password: HTMLInputElement;
  private readonly codeEdits: HTMLInputElement;
  private readonly create: HTMLButtonElement;
  private readonly result: HTMLElement;
  private readonly editLink: HTMLInputElement;
  private readonly viewLink: HTMLInputElement;
  private readonly qrEdit: HTMLInputElement;
  private readonly qr: HTMLCanvasElement;
  private readonly code: HTMLElement;
  private readonly codeExpiry: HTMLElement;
  private readonly joinCode: HTMLInputElement;
  private readonly passwordPrompt: HTMLElement;
  private readonly joinPassword: HTMLInputElement;
  private readonly leaveButton: HTMLButtonElement;
  private readonly error: HTMLElement;
  private readonly busyNote: HTMLElement;

  constructor(host: HTMLElement, intents: ShareIntents) {
    this.element = el('section', { className: 'share-dialog', testId: 'share-dialog' });
    this.element.hidden = true;
    this.element.setAttribute('role', 'dialog');
    this.element.setAttribute('aria-label', 'Share this drawing');

    const title = el('h2', { text: 'Share this drawing' });
    this.server = input('share-server', 'text', 'ws://host:1234 or wss://host');
    this.server.spellcheck = false;
    this.password = input('share-password', 'password', 'optional');
    this.password.autocomplete = 'new-password';
    this.codeEdits = input('share-code-edit', 'checkbox');
    this.create = button('share-create', 'Create room', 'Create a room for this model and drawing');
    this.busyNote = el('p', { className: 'share-note', testId: 'share-busy' });
    this.busyNote.hidden = true;
    this.error = el('p', { className: 'share-error', testId: 'share-error' });
    this.error.setAttribute('role', 'alert');
    this.error.hidden = true;

    this.editLink = input('share-edit-link', 'text');
    this.viewLink = input('share-view-link', 'text');
    for (const link of [this.editLink, this.viewLink]) link.readOnly = true;
    this.qrEdit = input('share-qr-edit', 'radio');
    const qrView = input('share-qr-view', 'radio');
    this.qrEdit.name = qrView.name = 'share-qr-role';
    qrView.checked = true;
    this.qr = el('canvas', { className: 'share-qr', testId: 'share-qr' });
    this.qr.setAttribute('role', 'img');
    this.code = el('strong', { className: 'share-code', testId: 'share-code' });
    this.codeExpiry = el('span', { testId: 'share-code-expiry' });
    this.result = el('div', { className: 'share-result', testId: 'share-result' });
    this.result.hidden = true;
    this.result.append(
      linkRow('Edit link', this.editLink, 'share-copy-edit', () => this.copy(this.editLink)),
      linkRow('View-only link', this.viewLink, 'share-copy-view', () => this.copy(this.viewLink)),
      row(el('span', { text: 'QR code of the' }), label(this.qrEdit, 'edit link'), label(qrView, 'view-only link')),
      this.qr,
      row(el('span', { text: 'Room code' }), this.code, this.codeExpiry),
    );

    this.joinCode = input('join-code', 'text', 'e.g. K7M-4QX');
    this.joinCode.autocapitalize = 'characters';
    this.joinCode.spellcheck = false;
    const joinButton = button('join-code-submit', 'Join', 'Join the room this code stands for');
    this.joinPassword = input('join-password', 'password');
    const passwordButton = button('join-password-submit', 'Join', 'Join with this password');
    this.passwordPrompt = row(label(this.joinPassword, 'Room password', true), passwordButton);
    this.passwordPrompt.hidden = true;
    this.leaveButton = button('collab-leave', 'Leave the room', 'Stop sharing: the drawing stays here as it is');
    this.leaveButton.hidden = true;
    const close = button('share-close', 'Close', 'Close this dialog (the room stays open)');

    this.element.append(
      title,
      label(this.server, 'Collaboration server', true),
      label(this.password, 'Password', true),
      label(this.codeEdits, 'The room code lets people draw (else view only)'),
      row(this.create, this.leaveButton),
      this.busyNote,
      this.error,
      this.result,
      el('h3', { text: 'Join by code' }),
      row(this.joinCode, joinButton),
      this.passwordPrompt,
      row(close),
    );
    host.append(this.element);

    this.create.addEventListener('click', () => intents.create(...this.createSettings()));
    joinButton.addEventListener('click', () => intents.joinByCode(this.server.value, this.joinCode.value));
    this.joinCode.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') intents.joinByCode(this.server.value, this.joinCode.value);
    });
    passwordButton.addEventListener('click', () => intents.submitPassword(this.joinPassword.value));
    this.joinPassword.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') intents.submitPassword(this.joinPassword.value);
    });
    this.leaveButton.addEventListener('click', () => intents.leave());
    close.addEventListener('click', () => this.close());
    this.qrEdit.addEventListener('change', () => this.drawQr());
    qrView.addEventListener('change', () => this.drawQr());
  }

  get isOpen(): boolean {
    return !this.element.hidden;
  }

  open(defaultServer: string): void {
    if (!this.server.value) this.server.value = defaultServer;
    this.element.hidden = false;
  }

  close(): void {
    this.element.hidden = true;
  }

  /** What Create sends: the server typed (empty before the dialog was opened), the password, whom the code lets in. */
  createSettings(): [server: string, password: string | undefined, codeRole: 'edit' | 'view'] {
    return [this.server.value, this.password.value || undefined, this.codeEdits.checked ? 'edit' : 'view'];
  }

  /** Opens the dialog at its code field (a headset's browser shows its system keyboard for it). */
  openJoinByCode(defaultServer: string): void {
    this.open(defaultServer);
    this.joinCode.focus();
  }

  /** Work under way (creating, resolving a code): the buttons wait. */
  setBusy(text: string | null): void {
    this.busyNote.textContent = text ?? '';
    this.busyNote.hidden = text === null;
    this.create.disabled = text !== null;
  }

  showError(text: string | null): void {
    this.error.textContent = text ?? '';
    this.error.hidden = text === null;
  }

  /** In a room or not: Leave shows, Create waits until the room is left. */
  setInRoom(inRoom: boolean): void {
    this.leaveButton.hidden = !inRoom;
    this.create.disabled = inRoom;
    if (!inRoom) {
      this.result.hidden = true;
      this.passwordPrompt.hidden = true;
    }
  }

  showRoom(room: SharedRoom): void {
    this.editLink.value = room.editLink;
    this.viewLink.value = room.viewLink;
    this.code.textContent = formatCode(room.code);
    const until = new Date(room.codeExpiresAt).toLocaleTimeString([], { hour: '2-digit', minute: '2-digit' });
    this.codeExpiry.textContent = `${room.codeRole === 'edit' ? 'draws' : 'views'}, valid until ${until}`;
    this.result.hidden = false;
    this.drawQr();
  }

  /** The password prompt of a room that has one (a link or code does not carry it). */
  askPassword(): void {
    this.element.hidden = false;
    this.passwordPrompt.hidden = false;
    this.joinPassword.value = '';
    this.joinPassword.focus();
  }

  hidePasswordPrompt(): void {
    this.passwordPrompt.hidden = true;
  }

  private drawQr(): void {
    const text = this.qrEdit.checked ? this.editLink.value : this.viewLink.value;
    if (!text) return;
    const { modules } = createQr(text, { errorCorrectionLevel: 'M' });
    const side = (modules.size + 2 * QR_QUIET_MODULES) * QR_MODULE_PX;
    this.qr.width = this.qr.height = side;
    this.qr.setAttribute('aria-label', `QR code of the ${this.qrEdit.checked ? 'edit' : 'view-only'} link`);
    const context = this.qr.getContext('2d');
    if (!context) return;
    context.fillStyle = '#fff';
    context.fillRect(0, 0, side, side);
    context.fillStyle = '#000';
    for (let y = 0; y < modules.size; y++)
      for (let x = 0; x < modules.size; x++)
        if (modules.get(y, x))
          context.fillRect(
            (x + QR_QUIET_MODULES) * QR_MODULE_PX,
            (y + QR_QUIET_MODULES) * QR_MODULE_PX,
            QR_MODULE_PX,
            QR_MODULE_PX,
          );
  }

  private copy(field: HTMLInputElement): void {
    field.select();
    // Without clipboard access (an insecure origin, a refused permission) the link stays selected for Ctrl+C.
    void navigator.clipboard?.writeText(field.value).catch(() => {});
  }
}

/** "K7M4QX" as "K7M-4QX": easier to read aloud and to type. */
export function formatCode(code: string): string {
  return code.length === 6 ? `${code.slice(0, 3)}-${code.slice(3)}` : code;
}

function el<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  options: { className?: string; testId?: string; text?: string } = {},
): HTMLElementTagNameMap[K] {
  const element = document.createElement(tag);
  if (options.className) element.className = options.className;
  if (options.testId) element.dataset.testid = options.testId;
  if (options.text) element.textContent = options.text;
  return element;
}

function input(testId: string, type: string, placeholder?: string): HTMLInputElement {
  const element = el('input', { testId });
  element.type = type;
  if (placeholder) element.placeholder = placeholder;
  return element;
}

function button(testId: string, text: string, title: string): HTMLButtonElement {
  const element = el('button', { testId, text });
  element.type = 'button';
  element.title = title;
  return element;
}

function label(control: HTMLElement, text: string, above = false): HTMLLabelElement {
  const element = el('label', { className: above ? 'share-field' : 'check' });
  const caption = el('span', { className: above ? 'share-caption' : undefined, text });
  if (above) element.append(caption, control);
  else element.append(control, caption);
  return element;
}

function row(...children: HTMLElement[]): HTMLElement {
  const element = el('div', { className: 'share-row' });
  element.append(...children);
  return element;
}

function linkRow(text: string, field: HTMLInputElement, copyTestId: string, copy: () => void): HTMLElement {
  const copyButton = button(copyTestId, 'Copy', `Copy the ${text.toLowerCase()}`);
  copyButton.addEventListener('click', copy);
  return row(label(field, text, true), copyButton);
}
