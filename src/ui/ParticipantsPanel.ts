import type { ParticipantRow } from '../core/collab/presence';

/** `#rrggbb` only: a colour from a room reaches the style as a colour, nothing else. */
const COLOUR = /^#[0-9a-f]{6}$/;

/**
 * Who is in the room: each participant's colour, name, role (edit or view), whether they are in XR, and a Follow
 * button (Stop following on the one followed); the local participant first, with a field to rename themselves.
 * Plain DOM with `data-testid`s; names go in as text (textContent), never as markup. The presence controller calls
 * {@link render} only when a row changed, not on every cursor move.
 */
export class ParticipantsPanel {
  readonly element: HTMLElement;
  /** Follow a participant's view; null stops following. */
  onFollow: (clientId: number | null) => void = () => {};
  /** The local participant typed a new name. */
  onRename: (name: string) => void = () => {};
  private readonly list: HTMLUListElement;
  private readonly count: HTMLElement;
  /** Rows that came while the user typed their name: drawn when the field loses focus. */
  private pending: readonly ParticipantRow[] | null = null;

  constructor(parent: HTMLElement) {
    this.element = document.createElement('section');
    this.element.className = 'participants';
    this.element.dataset.testid = 'participants';
    const heading = document.createElement('h3');
    heading.textContent = 'In this room ';
    this.count = document.createElement('span');
    this.count.dataset.testid = 'participants-count';
    heading.append(this.count);
    this.list = document.createElement('ul');
    this.list.className = 'participants-list';
    this.element.append(heading, this.list);
    parent.append(this.element);
  }

  render(rows: readonly ParticipantRow[]): void {
    // Never rebuild the name field under the user's caret: the list waits until they are done.
    if (this.list.querySelector('input:focus')) {
      this.pending = rows;
      return;
    }
    this.pending = null;
    this.count.textContent = `(${rows.length})`;
    this.list.replaceChildren(...rows.map((row) => this.row(row)));
  }

  private row(row: ParticipantRow): HTMLLIElement {
    const li = document.createElement('li');
    li.className = 'participant';
    li.dataset.testid = 'participant';
    li.dataset.clientId = String(row.clientId);
    if (row.isLocal) li.dataset.local = 'true';

    const swatch = document.createElement('span');
    swatch.className = 'participant-colour';
    swatch.dataset.testid = 'participant-colour';
    if (COLOUR.test(row.colour)) swatch.style.backgroundColor = row.colour;
    li.append(swatch);

    if (row.isLocal) li.append(this.nameField(row.name));
    else {
      const name = document.createElement('span');
      name.className = 'participant-name';
      name.dataset.testid = 'participant-name';
      name.textContent = row.name;
      li.append(name);
    }

    const role = document.createElement('span');
    role.className = 'participant-role';
    role.dataset.testid = 'participant-role';
    role.textContent = row.role === 'edit' ? 'edit' : 'view';
    role.title = row.role === 'edit' ? 'Can draw and edit' : 'Views only';
    li.append(role);

    if (row.inXr) {
      const xr = document.createElement('span');
      xr.className = 'participant-xr';
      xr.dataset.testid = 'participant-xr';
      xr.textContent = 'in XR';
      li.append(xr);
    }

    if (!row.isLocal) {
      const follow = document.createElement('button');
      follow.type = 'button';
      follow.dataset.testid = 'participant-follow';
      follow.textContent = row.following ? 'Stop following' : 'Follow';
      follow.title = row.following
        ? 'Stop following (moving the view stops it too)'
        : `See what ${row.name} sees; moving the view stops it`;
      follow.setAttribute('aria-pressed', String(row.following));
      follow.addEventListener('click', () => this.onFollow(row.following ? null : row.clientId));
      li.append(follow);
    }
    return li;
  }

  private nameField(name: string): HTMLInputElement {
    const input = document.createElement('input');
    input.type = 'text';
    input.className = 'participant-name';
    input.dataset.testid = 'participant-name-input';
    input.value = name;
    input.maxLength = 64;
    input.title = 'Your name as the others see it (kept in this browser)';
    input.setAttribute('aria-label', 'Your name');
    input.addEventListener('change', () => this.onRename(input.value));
    input.addEventListener('blur', () => {
      if (this.pending) queueMicrotask(() => this.pending && this.render(this.pending));
    });
    return input;
  }
}
