// The module worker of the client-mesh mode: imports a model's generated JavaScript, meshes
// it with mesher.js at rising resolutions, and posts each mesh (its arrays transferred) as it
// is done. It stops before a resolution whose predicted time (the last one's, times the
// growth in cells) exceeds the budget. The page cancels a job by terminating the worker.
import { polygonise } from './mesher.js';

self.onmessage = async ({ data: { code, params, bounds, resolutions, budgetMs } }) => {
  try {
    const url = URL.createObjectURL(new Blob([code], { type: 'text/javascript' }));
    const model = await import(url);
    URL.revokeObjectURL(url);
    let last = null;
    for (const resolution of resolutions) {
      if (last && last.ms * (resolution / last.resolution) ** 3 > budgetMs) break;
      const started = performance.now();
      const mesh = polygonise(model, { params, bounds, resolution });
      const ms = performance.now() - started;
      last = { resolution, ms };
      const transfer = [mesh.positions.buffer, mesh.normals.buffer, mesh.indices.buffer];
      if (mesh.colors) transfer.push(mesh.colors.buffer);
      self.postMessage({ type: 'mesh', resolution, ms, mesh }, transfer);
    }
    self.postMessage({ type: 'done' });
  } catch (error) {
    self.postMessage({ type: 'error', message: error.message ?? String(error) });
  }
};
