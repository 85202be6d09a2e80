/**
 * Canvas 2D drawing of the XR panel: body, banner and menu button. Colours are chosen for an additive
 * display, where black is transparent and brightness is opacity: mid-tone tinted backgrounds, white text,
 * saturated highlights. Nothing here is per frame: the panel redraws only when its state changed.
 */
import type { ItemSlot, PanelLayout } from './layout';

export type PanelCanvas = HTMLCanvasElement | OffscreenCanvas;
export type PanelContext = CanvasRenderingContext2D | OffscreenCanvasRenderingContext2D;
/** Makes the canvas a texture is drawn into; null where there is none (Node), and the panel then draws nothing. */
export type CanvasFactory = (width: number, height: number) => PanelCanvas | null;

export const defaultCanvasFactory: CanvasFactory = (width, height) => {
  if (typeof document !== 'undefined') {
    const canvas = document.createElement('canvas');
    canvas.width = width;
    canvas.height = height;
    return canvas;
  }
  if (typeof OffscreenCanvas !== 'undefined') return new OffscreenCanvas(width, height);
  return null;
};

export const THEME = {
  /** Desaturated blue at ~42 % brightness: visible on an additive display, quiet behind white text. */
  background: '#42546c',
  border: '#9db4d3',
  banner: '#3d4e66',
  button: '#5e7494',
  active: '#2f8cff',
  disabled: '#4b5d77',
  text: '#ffffff',
  textDisabled: '#9aa8bb',
  rowLabel: '#dce6f4',
  hover: '#00ffff',
  pressed: '#ffe600',
  /** On the yellow flash: dark text reads as a knockout on an additive display, which is still legible. */
  textOnPressed: '#1c2638',
  swatchBorder: '#d8e2ef',
} as const;

const FONT = '"Segoe UI", system-ui, sans-serif';

export interface DrawState {
  isHovered(id: string): boolean;
  pressedId: string | null;
}

function roundRect(ctx: PanelContext, x: number, y: number, w: number, h: number, r: number): void {
  const k = Math.min(r, w / 2, h / 2);
  ctx.beginPath();
  ctx.moveTo(x + k, y);
  ctx.arcTo(x + w, y, x + w, y + h, k);
  ctx.arcTo(x + w, y + h, x, y + h, k);
  ctx.arcTo(x, y + h, x, y, k);
  ctx.arcTo(x, y, x + w, y, k);
  ctx.closePath();
}

/** Sets a font that fits `text` into `maxWidth`, shrinking from `px` down to `minPx`, then ellipsizing. */
function fitText(ctx: PanelContext, text: string, px: number, minPx: number, maxWidth: number, weight = 600): string {
  let size = px;
  ctx.font = `${weight} ${size}px ${FONT}`;
  let width = ctx.measureText(text).width;
  if (width > maxWidth && width > 0) {
    size = Math.max(minPx, Math.floor((px * maxWidth) / width));
    ctx.font = `${weight} ${size}px ${FONT}`;
    width = ctx.measureText(text).width;
  }
  if (width <= maxWidth) return text;
  let cut = text;
  while (cut.length > 1 && ctx.measureText(`${cut}…`).width > maxWidth) cut = cut.slice(0, -1);
  return `${cut}…`;
}

export interface BodyMetrics {
  /** Canvas pixels per panel metre, horizontally and vertically. */
  sx: number;
  sy: number;
  fontPx: number;
}

export function drawBody(ctx: PanelContext, layout: PanelLayout, m: BodyMetrics, state: DrawState): void {
  const { body } = layout;
  const W = (body.x1 - body.x0) * m.sx;
  const H = (body.y1 - body.y0) * m.sy;
  const px = (x: number) => (x - body.x0) * m.sx;
  const py = (y: number) => (body.y1 - y) * m.sy;
  ctx.fillStyle = THEME.background;
  ctx.fillRect(0, 0, W, H);
  ctx.strokeStyle = THEME.border;
  ctx.lineWidth = 4;
  ctx.strokeRect(2, 2, W - 4, H - 4);
  ctx.textBaseline = 'middle';

  const labelPx = Math.max(20, Math.round(m.fontPx * 0.8));
  for (const row of layout.rows) {
    if (!row.label) continue;
    const x0 = px(body.x0 + layout.options.padding);
    const maxWidth = px(layout.itemsX0 - layout.options.gap) - x0;
    ctx.fillStyle = THEME.rowLabel;
    ctx.textAlign = 'left';
    const text = fitText(ctx, row.label, labelPx, 20, maxWidth, 500);
    ctx.fillText(text, x0, py((row.y0 + row.y1) / 2));
  }

  for (const slot of layout.slots)
    drawItem(ctx, slot, px(slot.x0), py(slot.y1), (slot.x1 - slot.x0) * m.sx, (slot.y1 - slot.y0) * m.sy, m, state);
}

function drawItem(
  ctx: PanelContext,
  s: ItemSlot,
  x: number,
  y: number,
  w: number,
  h: number,
  m: BodyMetrics,
  state: DrawState,
): void {
  const radius = h * 0.18;
  const pressed = state.pressedId === s.id;
  const interactive = s.kind !== 'label' && !s.disabled;
  let textColor: string = s.disabled ? THEME.textDisabled : THEME.text;

  if (pressed) {
    ctx.fillStyle = THEME.pressed;
    textColor = THEME.textOnPressed;
  } else if (s.kind === 'swatch') {
    ctx.fillStyle = s.color ?? THEME.button;
  } else if (s.kind === 'label') {
    ctx.fillStyle = THEME.background;
  } else if (s.disabled) {
    ctx.fillStyle = THEME.disabled;
  } else {
    ctx.fillStyle = s.active ? THEME.active : THEME.button;
  }
  roundRect(ctx, x, y, w, h, radius);
  ctx.fill();

  if (s.kind === 'swatch') {
    // A light rim so a dark colour (transparent on an additive display) still shows its slot.
    ctx.strokeStyle = THEME.swatchBorder;
    ctx.lineWidth = 3;
    roundRect(ctx, x + 1.5, y + 1.5, w - 3, h - 3, radius);
    ctx.stroke();
    if (s.active) {
      ctx.strokeStyle = THEME.text;
      ctx.lineWidth = 9;
      roundRect(ctx, x + 7.5, y + 7.5, w - 15, h - 15, radius * 0.7);
      ctx.stroke();
    }
  } else {
    let textX = x + w / 2;
    let maxWidth = w - 16;
    if (s.kind === 'toggle') {
      // On/off dot at the left: filled when on.
      const r = Math.min(h * 0.16, 12);
      const cx = x + 12 + r;
      const cy = y + h / 2;
      ctx.beginPath();
      ctx.arc(cx, cy, r, 0, Math.PI * 2);
      ctx.lineWidth = 3;
      ctx.strokeStyle = textColor;
      ctx.fillStyle = textColor;
      if (s.active) ctx.fill();
      else ctx.stroke();
      const left = cx + r + 8;
      textX = (left + x + w) / 2;
      maxWidth = x + w - left - 8;
    }
    ctx.fillStyle = textColor;
    ctx.textAlign = 'center';
    ctx.fillText(fitText(ctx, s.label, m.fontPx, 20, maxWidth), textX, y + h / 2 + 1);
  }

  if (interactive && state.isHovered(s.id)) {
    ctx.strokeStyle = THEME.hover;
    ctx.lineWidth = 6;
    roundRect(ctx, x + 3, y + 3, w - 6, h - 6, radius);
    ctx.stroke();
  }
}

export function drawBanner(ctx: PanelContext, width: number, height: number, text: string, color: string): void {
  ctx.fillStyle = THEME.banner;
  ctx.fillRect(0, 0, width, height);
  // The mode's colour twice: a stripe at the left and the text itself.
  ctx.fillStyle = color;
  ctx.fillRect(0, 0, 12, height);
  ctx.strokeStyle = THEME.border;
  ctx.lineWidth = 3;
  ctx.strokeRect(1.5, 1.5, width - 3, height - 3);
  ctx.textBaseline = 'middle';
  ctx.textAlign = 'left';
  const fontPx = Math.max(20, Math.round(height * 0.52));
  ctx.fillText(fitText(ctx, text, fontPx, 20, width - 40, 700), 26, height / 2 + 1);
}

export function drawMenuButton(
  ctx: PanelContext,
  size: number,
  open: boolean,
  hovered: boolean,
  pressed: boolean,
): void {
  const c = size / 2;
  ctx.clearRect(0, 0, size, size);
  ctx.beginPath();
  ctx.arc(c, c, c - 1, 0, Math.PI * 2);
  ctx.fillStyle = pressed ? THEME.pressed : open ? THEME.active : THEME.button;
  ctx.fill();
  ctx.lineWidth = size * 0.05;
  ctx.strokeStyle = hovered ? THEME.hover : THEME.border;
  ctx.beginPath();
  ctx.arc(c, c, c - ctx.lineWidth / 2 - 1, 0, Math.PI * 2);
  ctx.stroke();
  ctx.strokeStyle = pressed ? THEME.textOnPressed : THEME.text;
  ctx.lineWidth = size * 0.08;
  ctx.lineCap = 'round';
  ctx.beginPath();
  const a = size * 0.22;
  if (open) {
    // ×: dismiss.
    ctx.moveTo(c - a, c - a);
    ctx.lineTo(c + a, c + a);
    ctx.moveTo(c + a, c - a);
    ctx.lineTo(c - a, c + a);
  } else {
    // ≡: summon.
    for (const dy of [-a * 0.8, 0, a * 0.8]) {
      ctx.moveTo(c - a, c + dy);
      ctx.lineTo(c + a, c + dy);
    }
  }
  ctx.stroke();
}
