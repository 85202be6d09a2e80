/**
 * The XR panel's layout: pure arithmetic from rows of items to rectangles in the panel's own frame
 * (metres; x right, y up, the face looking along +z). The body hangs below y = 0, the banner strip sits
 * above it and the round menu button left of the banner:
 *
 *   (≡) [ banner ················· ]      y > 0
 *       [ row label | item | item  ]      y = 0 … −height
 *       [ row label | item | item  ]
 */

export type PanelItemKind = 'button' | 'toggle' | 'swatch' | 'label';

export interface PanelItem {
  id: string;
  label: string;
  /** 'button' by default; 'label' is a read-only value (brush size between − and +): drawn, never pressed. */
  kind?: PanelItemKind;
  /** Swatch fill, a CSS colour. */
  color?: string;
  /** Relative width within the row, 1 by default. */
  width?: number;
}

export interface PanelRow {
  label?: string;
  items: PanelItem[];
}

export interface PanelLayoutOptions {
  /** Panel width, metres. */
  width: number;
  rowHeight: number;
  /** Between rows and between items. */
  gap: number;
  /** Around the rows, inside the body. */
  padding: number;
  /** The row-label column (0 when no row has a label). */
  labelWidth: number;
  bannerHeight: number;
  /** Between the body's top edge and the banner. */
  bannerGap: number;
  menuButtonRadius: number;
}

export const DEFAULT_LAYOUT: PanelLayoutOptions = {
  width: 0.34,
  rowHeight: 0.026,
  gap: 0.004,
  padding: 0.01,
  labelWidth: 0.07,
  bannerHeight: 0.03,
  bannerGap: 0.006,
  menuButtonRadius: 0.02,
};

/** One laid-out item: its rectangle in panel metres and its state. */
export interface ItemSlot {
  id: string;
  label: string;
  kind: PanelItemKind;
  color: string | null;
  row: number;
  x0: number;
  x1: number;
  y0: number;
  y1: number;
  active: boolean;
  disabled: boolean;
}

export interface RowSlot {
  label: string | null;
  /** Index of the row's first item in `slots`, and how many. */
  first: number;
  count: number;
  y0: number;
  y1: number;
}

export interface Rect {
  x0: number;
  x1: number;
  y0: number;
  y1: number;
}

export interface PanelLayout {
  options: PanelLayoutOptions;
  slots: ItemSlot[];
  rows: RowSlot[];
  /** Body rectangle (top edge at y = 0). */
  body: Rect;
  banner: Rect;
  menu: { x: number; y: number; r: number };
  /** x where the item column starts (after the row labels). */
  itemsX0: number;
}

export function layoutPanel(
  rows: readonly PanelRow[],
  options: PanelLayoutOptions,
  previous?: ReadonlyMap<string, ItemSlot>,
): PanelLayout {
  const o = options;
  const half = o.width / 2;
  const hasLabels = rows.some((r) => r.label);
  const itemsX0 = -half + o.padding + (hasLabels ? o.labelWidth + o.gap : 0);
  const itemsX1 = half - o.padding;
  const slots: ItemSlot[] = [];
  const rowSlots: RowSlot[] = [];
  const seen = new Set<string>();
  rows.forEach((row, r) => {
    const y1 = -o.padding - r * (o.rowHeight + o.gap);
    const y0 = y1 - o.rowHeight;
    const total = row.items.reduce((sum, item) => sum + Math.max(item.width ?? 1, 0.01), 0);
    const span = itemsX1 - itemsX0 - o.gap * Math.max(row.items.length - 1, 0);
    let x = itemsX0;
    rowSlots.push({ label: row.label ?? null, first: slots.length, count: row.items.length, y0, y1 });
    for (const item of row.items) {
      if (seen.has(item.id)) throw new Error(`XrPanel: duplicate item id "${item.id}"`);
      seen.add(item.id);
      const w = (span * Math.max(item.width ?? 1, 0.01)) / total;
      // A persisting id keeps its state (the current tool stays active when the layer rows change).
      const before = previous?.get(item.id);
      slots.push({
        id: item.id,
        label: item.label,
        kind: item.kind ?? 'button',
        color: item.color ?? null,
        row: r,
        x0: x,
        x1: x + w,
        y0,
        y1,
        active: before?.active ?? false,
        disabled: before?.disabled ?? false,
      });
      x += w + o.gap;
    }
  });
  const height = 2 * o.padding + rows.length * o.rowHeight + Math.max(rows.length - 1, 0) * o.gap;
  const bannerY0 = o.bannerGap;
  const bannerY1 = bannerY0 + o.bannerHeight;
  return {
    options: o,
    slots,
    rows: rowSlots,
    body: { x0: -half, x1: half, y0: -height, y1: 0 },
    banner: { x0: -half, x1: half, y0: bannerY0, y1: bannerY1 },
    menu: { x: -half - o.gap - o.menuButtonRadius, y: (bannerY0 + bannerY1) / 2, r: o.menuButtonRadius },
    itemsX0,
  };
}

export function inRect(r: Rect, x: number, y: number): boolean {
  return x >= r.x0 && x <= r.x1 && y >= r.y0 && y <= r.y1;
}

/** The slot under (x, y) in panel metres, or null (between items, on a row label, off the body). */
export function slotAt(layout: PanelLayout, x: number, y: number): ItemSlot | null {
  const o = layout.options;
  // Rows are evenly spaced: find the row arithmetically, then scan its few items.
  const r = Math.floor((-y - o.padding) / (o.rowHeight + o.gap));
  if (r < 0 || r >= layout.rows.length) return null;
  const row = layout.rows[r];
  if (y < row.y0 || y > row.y1) return null;
  for (let i = row.first; i < row.first + row.count; i++) {
    const s = layout.slots[i];
    if (x >= s.x0 && x <= s.x1) return s;
  }
  return null;
}
