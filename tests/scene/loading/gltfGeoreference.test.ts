import { describe, expect, it } from 'vitest';
import { modelToWorld } from '../../../src/core/georef/modelFrame';
import { readGltfGeoreference } from '../../../src/scene/loading/gltfGeoreference';
import { loadModel } from '../../../src/scene/loading/loadModel';
import { bytesOf, cubeArrays } from '../../helpers/fixtures';
import { buildGltf } from '../../helpers/glb';
import { nodeServices } from '../../helpers/nodeServices';

/** Loads a cube glTF whose JSON `edit` changes first (the .bin given as a companion file). */
async function loadCubeGltf(edit: (json: Record<string, unknown>) => void) {
  const { json, bin } = buildGltf([cubeArrays()]);
  (json.buffers as { uri?: string }[])[0].uri = 'cube.bin';
  edit(json);
  return loadModel(
    {
      kind: 'bytes',
      name: 'site.gltf',
      bytes: bytesOf(JSON.stringify(json)),
      companions: new Map([['cube.bin', new Blob([bin as Uint8Array<ArrayBuffer>])]]),
    },
    nodeServices(),
  );
}

/** The model's warnings about its place (the cube also gets one about its generated UV atlas). */
const placeWarnings = (warnings: string[]) => warnings.filter((w) => /georeference|CESIUM_RTC/.test(w));

const asset = (json: Record<string, unknown>) => json.asset as Record<string, unknown>;

describe('glTF georeference', () => {
  it('reads asset.extras.georeference into the model frame', async () => {
    const model = await loadCubeGltf((json) => {
      asset(json).extras = { georeference: { origin: [500_000.25, 5_000_000.5, 312.75], epsg: 32632 } };
    });
    expect(model.frame).toEqual({
      offset: [0, 0, 0],
      up: 'y',
      georeference: { origin: [500_000.25, 5_000_000.5, 312.75], epsg: 32632, source: 'gltf-extras' },
    });
    expect(placeWarnings(model.warnings)).toEqual([]);
    // The cube's (1, 1, 0) corner, Y-up: 1 m east, 1 m up.
    const world = [0, 0, 0];
    modelToWorld(model.frame, 1, 1, 0, world);
    expect(world).toEqual([500_001.25, 5_000_000.5, 313.75]);
  });

  it('takes a georeference without epsg as an unknown CRS', async () => {
    const model = await loadCubeGltf((json) => {
      asset(json).extras = { georeference: { origin: [10, 20, 30] } };
    });
    expect(model.frame.georeference).toEqual({ origin: [10, 20, 30], epsg: null, source: 'gltf-extras' });
  });

  it('reads a CESIUM_RTC centre as an Earth-centred origin and keeps the positions relative to it', async () => {
    const center = [4_189_126.25, 738_532.5, 4_741_622.75];
    const model = await loadCubeGltf((json) => {
      json.extensions = { CESIUM_RTC: { center } };
      json.extensionsUsed = ['CESIUM_RTC'];
      json.extensionsRequired = ['CESIUM_RTC'];
    });
    expect(model.frame.georeference).toEqual({ origin: center, epsg: 4978, source: 'cesium-rtc' });
    expect(model.frame.offset).toEqual([0, 0, 0]);
    expect(model.bounds).toEqual({ min: [0, 0, 0], max: [1, 1, 1] });
  });

  it('loads with a warning, and no georeference, when the georeference is malformed', async () => {
    const cases: [unknown, RegExp][] = [
      [{ origin: [1, 2] }, /"origin" is \[1,2\], not three finite numbers/],
      [{ origin: [1, 2, '3'] }, /"origin" is \[1,2,"3"\]/],
      [{ origin: [1, 2, 3], epsg: -4326 }, /"epsg" is -4326, not a positive integer/],
      [{ origin: [1, 2, 3], epsg: 32632.5 }, /"epsg" is 32632\.5/],
      ['EPSG:32632', /it is "EPSG:32632", not an object/],
      [{ epsg: 32632 }, /"origin" is missing/],
    ];
    for (const [georeference, problem] of cases) {
      const model = await loadCubeGltf((json) => {
        asset(json).extras = { georeference };
      });
      expect(model.triangleCount).toBe(12);
      expect(model.frame.georeference).toBeNull();
      const warnings = placeWarnings(model.warnings);
      expect(warnings).toHaveLength(1);
      expect(warnings[0]).toMatch(/^site\.gltf: asset\.extras\.georeference is ignored: /);
      expect(warnings[0]).toMatch(problem);
    }
  });

  it('warns about a CESIUM_RTC without a usable centre', async () => {
    const model = await loadCubeGltf((json) => {
      json.extensions = { CESIUM_RTC: { center: [1, Number.NaN] } };
    });
    expect(model.frame.georeference).toBeNull();
    expect(model.warnings.join()).toMatch(
      /site\.gltf: the CESIUM_RTC extension is ignored: its "center" is \[1,null\]/,
    );
  });

  it('prefers asset.extras.georeference over CESIUM_RTC, and says so', () => {
    const result = readGltfGeoreference(
      {
        asset: { version: '2.0', extras: { georeference: { origin: [1, 2, 3], epsg: 2056 } } },
        extensions: { CESIUM_RTC: { center: [4, 5, 6] } },
      },
      'both.glb',
    );
    expect(result.georeference).toEqual({ origin: [1, 2, 3], epsg: 2056, source: 'gltf-extras' });
    expect(result.warnings).toEqual([
      'both.glb: both asset.extras.georeference and a CESIUM_RTC centre are given; asset.extras.georeference is used.',
    ]);
  });

  it('finds nothing in a plain file, or in JSON that is not an object', () => {
    expect(readGltfGeoreference({ asset: { version: '2.0' } }, 'a.glb')).toEqual({ georeference: null, warnings: [] });
    expect(readGltfGeoreference(null, 'a.glb')).toEqual({ georeference: null, warnings: [] });
    expect(readGltfGeoreference({ asset: { extras: 'x' } }, 'a.glb')).toEqual({ georeference: null, warnings: [] });
  });
});
