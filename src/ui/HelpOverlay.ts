/**
 * The help overlay (the ? key and the toolbar's ? button): every shortcut and gesture from {@link SHORTCUTS},
 * grouped, in a modal dialog that Escape, the close button or a click outside closes.
 */
import { SHORTCUTS, type Shortcut } from './shortcuts';

export class HelpOverlay {
  private readonly dialog: HTMLDialogElement;

  constructor(host: HTMLElement, shortcuts: readonly Shortcut[] = SHORTCUTS) {
    this.dialog = document.createElement('dialog');
    this.dialog.className = 'help-overlay';
    this.dialog.dataset.testid = 'help-overlay';
    this.dialog.setAttribute('aria-labelledby', 'help-title');
    const head = document.createElement('div');
    head.className = 'help-head';
    const title = document.createElement('h2');
    title.id = 'help-title';
    title.textContent = 'Keyboard shortcuts and gestures';
    const close = document.createElement('button');
    close.type = 'button';
    close.textContent = '×';
    close.title = 'Close the help (Escape)';
    close.setAttribute('aria-label', 'Close help');
    close.dataset.testid = 'help-close';
    close.addEventListener('click', () => this.close());
    head.append(title, close);
    this.dialog.append(head);
    const groups = [...new Set(shortcuts.map((s) => s.group))];
    for (const group of groups) {
      const table = document.createElement('table');
      table.className = 'help-table';
      const caption = table.createCaption();
      caption.textContent = group;
      for (const s of shortcuts.filter((x) => x.group === group)) {
        const row = table.insertRow();
        row.dataset.testid = 'help-row';
        const keys = row.insertCell();
        keys.className = 'help-keys';
        // Text only (textContent): the table is data, never markup.
        for (const [i, part] of s.keys.split('+').entries()) {
          if (i > 0) keys.append('+');
          const kbd = document.createElement('kbd');
          kbd.textContent = part;
          keys.append(kbd);
        }
        row.insertCell().textContent = s.action;
      }
      this.dialog.append(table);
    }
    const more = document.createElement('p');
    more.className = 'hint';
    more.textContent =
      'Every button and field has a tooltip: hover it. In XR, the panel’s menu button opens the same commands.';
    this.dialog.append(more);
    // A click on the backdrop (outside the dialog's box) closes it.
    this.dialog.addEventListener('click', (e) => {
      const r = this.dialog.getBoundingClientRect();
      const inside = e.clientX >= r.left && e.clientX <= r.right && e.clientY >= r.top && e.clientY <= r.bottom;
      if (!inside) this.close();
    });
    host.append(this.dialog);
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  open(): void {
    if (!this.dialog.open) this.dialog.showModal();
  }

  close(): void {
    if (this.dialog.open) this.dialog.close();
  }

  toggle(): void {
    if (this.dialog.open) this.close();
    else this.open();
  }
}
