/**
 * Every keyboard shortcut and mouse gesture of the desktop app, in one table that the help overlay lists.
 * The handlers live in main.ts and DrawingController.handleKey: a new key goes into both (e2e/help.spec.ts
 * presses the single keys listed here and checks that each does what its row says).
 */
export interface Shortcut {
  /** The keys as shown, e.g. "Ctrl+Z"; gestures start with a mouse word ("Left drag"). */
  keys: string;
  /** What it does. */
  action: string;
  /** Where it applies. */
  group: 'Anywhere' | 'Freehand and eraser' | 'Vector mode' | 'Mouse';
}

export const SHORTCUTS: readonly Shortcut[] = [
  { keys: '?', action: 'Show or hide this help', group: 'Anywhere' },
  { keys: 'Ctrl+Z', action: 'Undo (⌘Z on a Mac)', group: 'Anywhere' },
  { keys: 'Ctrl+Shift+Z', action: 'Redo (also Ctrl+Y)', group: 'Anywhere' },
  { keys: 'F', action: 'Frame the whole model', group: 'Anywhere' },
  { keys: 'B', action: 'Freehand brush', group: 'Anywhere' },
  { keys: 'V', action: 'Vector mode (Tapline and key editing)', group: 'Anywhere' },
  { keys: 'E', action: 'Eraser', group: 'Anywhere' },
  { keys: 'Shift+V', action: 'Vectorize the strokes that have no curve yet', group: 'Anywhere' },
  { keys: 'Shift+F', action: 'Follow the feature on or off', group: 'Anywhere' },
  { keys: 'A', action: 'Analysis panel: metrics and charts', group: 'Anywhere' },
  { keys: 'S', action: 'Snap to other curves’ key points on or off', group: 'Vector mode' },
  { keys: 'Enter', action: 'Finish the Tapline being drawn', group: 'Vector mode' },
  { keys: 'Escape', action: 'Cancel the Tapline, or deselect; closes dialogs and this help', group: 'Vector mode' },
  {
    keys: 'Delete',
    action: 'Delete the selected key point, or the selected curve (also Backspace)',
    group: 'Vector mode',
  },
  { keys: 'Left drag on the model', action: 'Paint a stroke (freehand), erase (eraser)', group: 'Mouse' },
  { keys: 'Tap on the model', action: 'Vector mode: add a Tapline point; on a curve: select it', group: 'Mouse' },
  {
    keys: 'Shift+tap or Ctrl+tap',
    action: 'Vector mode: add a curve to the selection, or take it out',
    group: 'Mouse',
  },
  { keys: 'Drag a key point', action: 'Vector mode: move it on the surface', group: 'Mouse' },
  { keys: 'Left drag off the model', action: 'Orbit (also middle drag, or Alt+left drag anywhere)', group: 'Mouse' },
  { keys: 'Right drag', action: 'Pan', group: 'Mouse' },
  { keys: 'Wheel', action: 'Zoom', group: 'Mouse' },
];
