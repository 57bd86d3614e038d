// The module worker of the client-mesh mode: imports a model's generated JavaScript, meshes
// it with mesher.js at rising resolutions, and posts each mesh (its arrays transferred) as it
// is done. Coarse first, finer as far as the budget allows: a probe of the model's speed adds
// coarser resolutions in front where even the first would take longer than the budget, and a
// resolution whose predicted time (the last one's, times the growth in cells) exceeds the
// budget is not started. The page cancels a job by terminating the worker.
import { polygonise } from './mesher.js';

/** Evaluations per grid point, about: the samples, then the vertices' placing, normals, colours. */
const EVALUATIONS_PER_POINT = 2;
const COARSEST = 8;

/** Milliseconds per evaluated point, from a small batch (after one to warm up). */
function probe(model, params, bounds) {
  const n = 2048;
  const [xs, ys, zs] = [0, 1, 2].map((k) => Float32Array.from({ length: n }, (_, i) => bounds[k] + ((i * 0.618034 * (k + 1)) % 1) * (bounds[k + 3] - bounds[k])));
  const out = new Float32Array(n);
  model.evaluateBatch(xs.subarray(0, 64), ys.subarray(0, 64), zs.subarray(0, 64), params, out.subarray(0, 64));
  const started = performance.now();
  model.evaluateBatch(xs, ys, zs, params, out);
  return (performance.now() - started) / n;
}

self.onmessage = async ({ data: { code, params, bounds, resolutions, budgetMs } }) => {
  try {
    const url = URL.createObjectURL(new Blob([code], { type: 'text/javascript' }));
    const model = await import(url);
    URL.revokeObjectURL(url);
    const perPoint = probe(model, params, bounds);
    const planned = [...resolutions];
    while (planned[0] > COARSEST && perPoint * EVALUATIONS_PER_POINT * (planned[0] + 1) ** 3 > budgetMs) planned.unshift(planned[0] / 2);
    let last = null;
    for (const resolution of planned) {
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
