/// <reference lib="webworker" />
import { generateRockSlab, type RockSlabOptions } from '../core/model/rockSlab';
import { serveJobs } from './protocol';

serveJobs(self as unknown as DedicatedWorkerGlobalScope, (options: RockSlabOptions) => {
  const mesh = generateRockSlab(options);
  const arrays: ArrayBufferView[] = [mesh.positions, mesh.normals, mesh.uvs, mesh.index];
  if (mesh.texture) arrays.push(mesh.texture.data);
  const transfer = arrays.map((a) => a.buffer as ArrayBuffer);
  return { result: mesh, transfer };
});
