// The client-mesh display mode: the model's JavaScript (POST /api/convert) meshed in a module
// worker (mesh-worker.js) at 32, 64, then 128 cells as far as the time budget allows, each
// mesh replacing the last in the viewer, then the cross-section's slice from the server. A new
// model or parameter value terminates the worker in flight, so stale work stops at once; the
// code is fetched again only for a new model.
import * as api from './api.js';
import { geometryFromMesh } from './viewer.js';
import { frameShown } from './frames.js';
import { DEFAULT_BOUNDS } from './facts.js';

const RESOLUTIONS = [32, 64, 128];
/** A finer mesh is started only if it is predicted to take less than this. */
const BUDGET_MS = 6000;

export function createClientMesh({ viewer, status }) {
  let worker = null;
  let code = null; // { key, text } of the last converted model

  function stop() {
    worker?.terminate();
    worker = null;
  }

  /** The model's JavaScript; a viewer's model is named by id (the server compiles it without its source). */
  async function moduleFor(model, signal) {
    const { params, ...named } = model;
    const key = JSON.stringify(named);
    if (code?.key !== key) code = { key, text: await api.convert({ ...named, to: 'js' }, signal) };
    return code.text;
  }

  /** Meshes `model` in a fresh worker; settles when it is done, has failed or was aborted. */
  function mesh(text, model, resolutions, signal) {
    stop();
    const mine = new Worker(new URL('./mesh-worker.js', import.meta.url), { type: 'module' });
    worker = mine;
    status.meshing(resolutions[0]);
    return new Promise((resolve, reject) => {
      const end = (error) => {
        if (worker === mine) stop();
        if (error) reject(error); else resolve();
      };
      signal.addEventListener('abort', () => end(), { once: true });
      mine.onmessage = ({ data }) => {
        if (worker !== mine) return;
        if (data.type === 'mesh') {
          viewer.show([geometryFromMesh(data.mesh)]);
          frameShown('client-mesh');
          status.meshed(data.resolution, data.mesh.triangleCount, data.ms);
          const next = resolutions.find((r) => r > data.resolution);
          if (next) status.meshing(next);
        } else {
          end(data.type === 'error' ? new Error(data.message) : null);
        }
      };
      mine.onerror = (event) => end(new Error(event.message || 'the mesh worker failed'));
      mine.postMessage({ code: text, params: model.params, bounds: DEFAULT_BOUNDS, resolutions, budgetMs: BUDGET_MS });
    });
  }

  return {
    name: 'client-mesh',
    label: 'Client mesh',
    title: 'Meshed in this browser from the model’s JavaScript (marching cubes in a worker)',
    slices: true,
    deactivate: stop,
    async update({ model, change, commit, signal, slice }) {
      if (change === 'section') return slice('fine'); // the clipping plane needs no new mesh
      const text = await moduleFor(model, signal);
      if (signal.aborted) return;
      await mesh(text, model, commit ? RESOLUTIONS : RESOLUTIONS.slice(0, 1), signal);
      if (commit && !signal.aborted) await slice('fine');
    },
  };
}
