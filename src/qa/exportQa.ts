import { encodeBase64 } from '../core/document/base64';
import { exportGlb, type GlbExportOptions } from '../scene/export/glbExport';
import { exportTextureMaps } from '../scene/export/textureMaps';
import type { DrawingController } from '../ui/DrawingController';
import type { ModelController } from '../ui/ModelController';

/** One exported PNG, as JSON for Playwright. */
export interface QATextureMap {
  name: string;
  meshIndex: number;
  layerId: string;
  kind: 'paint' | 'over-texture';
  /** The PNG file, base64. */
  base64: string;
}

/**
 * Export functions for QA, until the export buttons exist (and after: to read what they would write without a
 * download). Meant to be hung on the QA handle (e.g. `window.draw2vector.exports`); it never changes the
 * document. Rejects when no drawing is open.
 */
export interface ExportQaHandle {
  /** exportTextureMaps for every layer of the current drawing (bottom first). */
  textureMaps(): Promise<QATextureMap[]>;
  /** exportGlb of the current model and drawing (every curve; hidden ones are left out by the export); base64. */
  glb(options: GlbExportOptions): Promise<string>;
}

export function createExportQa(deps: { models: ModelController; drawing: DrawingController }): ExportQaHandle {
  const current = () => {
    const model = deps.models.model;
    const session = deps.drawing.session;
    if (!model || !session || session.model !== model) throw new Error('export: no drawing is open');
    return { model, session };
  };
  return {
    async textureMaps() {
      const { model, session } = current();
      const layers = session.doc.getLayers().map((l) => ({ id: l.id, name: l.name }));
      const files = await exportTextureMaps(session.paint, model, layers);
      return files.map((f) => ({
        name: f.name,
        meshIndex: f.meshIndex,
        layerId: f.layerId,
        kind: f.kind,
        base64: encodeBase64(f.png),
      }));
    },
    async glb(options) {
      const { model, session } = current();
      const layers = new Map(
        session.doc.getLayers().map((l) => [l.id as string, { name: l.name, visible: l.visible }]),
      );
      const glb = await exportGlb(model, session.paint, session.doc.getCurves(), layers, options);
      return encodeBase64(new Uint8Array(glb));
    },
  };
}
