import { CustomBlending, OneFactor, OneMinusSrcAlphaFactor, ZeroFactor } from 'three';

/*
 * The paint passes' blend states, as material parameters: the stamp pass (RawStampPass) and the layer
 * blend (PaintEngine) must blend alike, so both spread these.
 */

/** Premultiplied "over": dst = src + dst × (1 − src.a), colour and alpha alike (layers are premultiplied). */
export const PREMULTIPLIED_OVER = {
  transparent: true,
  blending: CustomBlending,
  blendSrc: OneFactor,
  blendDst: OneMinusSrcAlphaFactor,
  blendSrcAlpha: OneFactor,
  blendDstAlpha: OneMinusSrcAlphaFactor,
} as const;

/** Erase: dst = dst × (1 − coverage), colour and alpha alike (the layer is premultiplied). */
export const ERASE = {
  transparent: true,
  blending: CustomBlending,
  blendSrc: ZeroFactor,
  blendDst: OneMinusSrcAlphaFactor,
  blendSrcAlpha: ZeroFactor,
  blendDstAlpha: OneMinusSrcAlphaFactor,
} as const;
