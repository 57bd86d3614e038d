// The server-mesh display mode: meshes from /api/mesh of rising resolution, coarse first,
// finer next, the finest once the user is idle, each followed by the cross-section's slice at
// the same quality; while a slider is dragged, coarse meshes only. A new job (an edit, another
// slider value, a mode switch) aborts the meshes in flight and the finest one waiting.
// For a viewer of a `partial` model (`partial()` true) the server sends only the part facing
// the camera: each request carries the camera as `view`, and as the camera moves the meshes
// are asked for anew for the new view, a few times a second at most.
import * as api from './api.js';
import { geometryFromMesh } from './viewer.js';
import { frameShown } from './frames.js';
import { SHOWN_MESH_RESOLUTION } from './facts.js';

/** The cells along the box's longest side of the mesh of each quality; the fine one is what
 * the server's cost estimate takes the viewer to show. */
export const RESOLUTION = { coarse: 32, fine: SHOWN_MESH_RESOLUTION, finest: 160 };
/** The finest mesh is asked for once the model has rested this long. */
const IDLE_MS = 1200;
/** A partial model's meshes follow a moving camera at most this often. */
const VIEW_EVERY_MS = 250;

export function createServerMesh({ viewer, status, partial = () => false }) {
  let shown = null; // the quality of the mesh in view
  let active = false;
  let last = null; // the last job, whose model a moved camera asks for again
  let viewJob = null; // the controller of the meshes asked for after a camera move
  let viewTimer = 0;

  /** The camera as a partial model's mesh request names it. */
  function view() {
    const { camera, controls } = viewer;
    return { eye: camera.position.toArray(), target: controls.target.toArray(), up: camera.up.toArray(), fov: camera.fov, aspect: camera.aspect };
  }

  // While the camera moves, a new view is asked for every VIEW_EVERY_MS at most (each one
  // replacing the last in flight), and one more once it stops.
  viewer.controls.addEventListener('change', () => {
    if (!active || !partial() || !last || last.signal.aborted || viewTimer) return;
    viewTimer = setTimeout(() => {
      viewTimer = 0;
      const job = last;
      if (!active || job.signal.aborted) return;
      viewJob?.abort();
      viewJob = new AbortController();
      const mine = viewJob;
      job.signal.addEventListener('abort', () => mine.abort(), { once: true });
      refine(['fine'], { ...job, signal: mine.signal }); // the finest follows once idle
    }, VIEW_EVERY_MS);
  });

  async function mesh(quality, { model, signal, slice }) {
    const resolution = RESOLUTION[quality];
    status.meshing(resolution);
    const started = performance.now();
    const request = partial() ? { ...model, resolution, view: view() } : { ...model, resolution };
    const result = await api.mesh(request, signal);
    if (signal.aborted) return;
    shown = quality;
    viewer.show([geometryFromMesh(result)]);
    frameShown('server-mesh');
    status.meshed(resolution, result.triangleCount, performance.now() - started);
    await slice(quality);
  }

  /** Meshes at each quality in turn, then the finest after a quiet moment. */
  async function refine(qualities, job) {
    const { signal } = job;
    if (signal.aborted) return;
    status.busy(true);
    try {
      for (const quality of qualities) {
        await mesh(quality, job);
        if (signal.aborted) return;
      }
    } catch (error) {
      job.failed(error, 'mesh');
      return;
    }
    status.busy(false);
    if (shown !== 'finest') {
      const idle = setTimeout(() => refine(['finest'], job), IDLE_MS);
      signal.addEventListener('abort', () => clearTimeout(idle), { once: true });
    }
  }

  return {
    name: 'server-mesh',
    label: 'Server mesh',
    title: 'Meshed by the server, coarse first, then finer',
    slices: true,
    activate() { active = true; },
    deactivate() {
      active = false;
      clearTimeout(viewTimer);
      viewTimer = 0;
      viewJob?.abort();
    },
    async update(job) {
      const { change, commit } = job;
      last = job;
      viewJob?.abort();
      if (change === 'section') {
        // The plane came to rest: its slice as fine as the mesh, and the finest mesh if not yet.
        const sliced = job.slice(shown === 'finest' ? 'finest' : 'fine');
        if (shown !== 'finest') refine([], job);
        return sliced;
      }
      if (!commit) return mesh('coarse', job);
      return refine(change === 'model' ? ['coarse', 'fine'] : ['fine'], job);
    },
  };
}
