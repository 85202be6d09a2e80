import { type ImageBitmapLoader, type Loader, type Material, type Object3D, Texture, type TextureLoader } from 'three';
import type { GLTFLoaderPlugin, GLTFParser } from 'three/addons/loaders/GLTFLoader.js';

const UNDECODABLE = 'd2vUndecodable';

/**
 * GLTFLoader logs "Couldn't load texture blob:…" to the console for every image it cannot decode (a
 * truncated GLB, a corrupt PNG, a fetch aborted because a newer load superseded this one) and leaves the
 * image's blob URL unrevoked. This plugin loads plain (PNG/JPEG) textures through the parser's own loader,
 * but a failure yields an empty texture marked undecodable instead of an error: the load goes on quietly
 * and {@link removeUndecodableTextures} takes the marked ones out and says so in the app's own words.
 * Textures of extensions (KTX2, WebP, AVIF) stay with their plugins, which run before this one.
 */
export class QuietTexturesPlugin implements GLTFLoaderPlugin {
  readonly name = 'D2V_quiet_textures';

  constructor(private readonly parser: GLTFParser) {}

  loadTexture(textureIndex: number): Promise<Texture> | null {
    const parser = this.parser;
    const sourceIndex: number | undefined = parser.json.textures[textureIndex].source;
    if (sourceIndex === undefined) return null;
    const uri: string | undefined = parser.json.images[sourceIndex].uri;
    // A URI with a handler of its own (the manager's KTX2 or DDS loader): the default path.
    if (uri && parser.options.manager.getHandler(uri)) return null;
    return parser.loadTextureImage(textureIndex, sourceIndex, quietLoader(parser.textureLoader));
  }
}

/**
 * Looks like a TextureLoader to GLTFLoader (its result is passed on as the texture); never reports an
 * error: a failed image becomes an empty marked texture, so GLTFLoader's blob URL is revoked as on success.
 */
function quietLoader(inner: TextureLoader | ImageBitmapLoader): Loader {
  return {
    isImageBitmapLoader: false,
    load(url: string, onLoad: (texture: Texture) => void) {
      const fromBitmap = (inner as ImageBitmapLoader).isImageBitmapLoader === true;
      const loaded = (result: Texture | ImageBitmap) => {
        if (!fromBitmap) return onLoad(result as Texture);
        // As GLTFLoader does with an ImageBitmapLoader's result.
        const texture = new Texture(result as ImageBitmap);
        texture.needsUpdate = true;
        onLoad(texture);
      };
      const failed = () => {
        const texture = new Texture();
        texture.userData[UNDECODABLE] = true;
        onLoad(texture);
      };
      try {
        (inner as Loader<Texture | ImageBitmap>).load(url, loaded, undefined, failed);
      } catch {
        failed(); // a loader that cannot run here at all (TextureLoader without a DOM, in Node)
      }
    },
  } as unknown as Loader;
}

/** Takes the textures that could not be decoded off their materials; returns how many materials lost one. */
export function removeUndecodableTextures(root: Object3D): number {
  const materials = new Set<Material>();
  root.traverse((o) => {
    const material = (o as { material?: Material | Material[] }).material;
    if (material) for (const m of Array.isArray(material) ? material : [material]) materials.add(m);
  });
  let affected = 0;
  for (const m of materials) {
    let lost = false;
    const slots = m as unknown as Record<string, unknown>;
    for (const [key, value] of Object.entries(slots)) {
      const texture = value as Texture | null;
      if (!texture?.isTexture || !texture.userData[UNDECODABLE]) continue;
      slots[key] = null;
      lost = true;
    }
    if (lost) {
      m.needsUpdate = true;
      affected++;
    }
  }
  return affected;
}
