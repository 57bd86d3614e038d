// The live pipeline: an edit, after a short pause, compiles (diagnostics, parameters), then
// asks for meshes of rising resolution, coarse first, finer next, the finest once the user is
// idle, each followed by the cross-section's slice. A new edit aborts everything in flight.
// Dragging a slider or the section plane asks for one coarse answer at a time, the newest.
// That is the server-mesh display mode; a mode with an `update` (modes.js) is handed the
// compiled model instead, with the server's slice of the section after it if it wants one.
import * as api from './api.js';

const PAUSE_MS = 400;
const COARSE = 32;
export const FINE = 96;
const IDLE = 160;
const IDLE_MS = 1200;
const SLICE_RESOLUTION = { [COARSE]: 128, [FINE]: 256, [IDLE]: 320 };

export function createLive({ getSource, getParams, getObject, getMode, section, onCompiled, onMesh, onSlice, status }) {
  let pauseTimer = 0;
  let idleTimer = 0;
  let controller = null; // of the current job: an edit, a committed slider, a section move
  let compiled = null; // { source, ok } of the last compile
  let shownResolution = 0;
  const dragging = { mesh: null, slice: null }; // a drag's request in flight, and whether a newer one waits

  const model = () => {
    const request = { source: compiled.source, params: getParams() };
    const object = getObject();
    if (object) request.object = object;
    return request;
  };

  function newJob() {
    controller?.abort();
    clearTimeout(idleTimer);
    controller = new AbortController();
    return controller.signal;
  }

  function failed(error, what) {
    if (error.name === 'AbortError') return;
    if (error.diagnostics?.length) onCompiled({ ok: false, diagnostics: error.diagnostics });
    const reason = {
      503: 'the server is busy; try again in a moment',
      504: `the ${what} took too long at this resolution`,
    }[error.status] ?? error.message;
    status.message(`${what}: ${reason}`, 'error');
    status.busy(false);
  }

  async function slice(resolution, signal) {
    const plane = section.request(SLICE_RESOLUTION[resolution] ?? resolution);
    if (!plane || !compiled?.ok) return;
    const started = performance.now();
    const result = await api.slice({ ...model(), ...plane }, signal);
    if (signal.aborted) return;
    onSlice(result);
    status.sliced(result.size, performance.now() - started);
  }

  async function mesh(resolution, signal) {
    status.meshing(resolution);
    const started = performance.now();
    const result = await api.mesh({ ...model(), resolution }, signal);
    if (signal.aborted) return;
    shownResolution = resolution;
    onMesh(result);
    status.meshed(resolution, result.triangleCount, performance.now() - started);
    await slice(resolution, signal);
  }

  /** Meshes at each resolution in turn, then the idle one after a quiet moment. */
  async function refine(resolutions, signal) {
    if (signal.aborted) return;
    status.busy(true);
    try {
      for (const r of resolutions) {
        await mesh(r, signal);
        if (signal.aborted) return;
      }
    } catch (error) {
      failed(error, 'mesh');
      return;
    }
    status.busy(false);
    if (shownResolution < IDLE) idleTimer = setTimeout(() => refine([IDLE], signal), IDLE_MS);
  }

  /** Hands the model to a display mode of its own, then slices it if the mode wants that. */
  async function showIn(mode, change, commit, signal) {
    status.busy(true);
    try {
      await mode.update({ model: model(), change, commit, signal });
      if (signal.aborted) return;
      if (mode.slices) await slice(commit ? FINE : COARSE, signal);
    } catch (error) {
      failed(error, mode.label.toLowerCase());
      return;
    }
    if (!signal.aborted) status.busy(false);
  }

  /** Shows the compiled model in the current display mode. */
  function display(signal) {
    const mode = getMode();
    if (mode.update) showIn(mode, 'model', true, signal);
    else refine([COARSE, FINE], signal);
  }

  async function rebuild() {
    clearTimeout(pauseTimer);
    const signal = newJob();
    const source = getSource();
    status.busy(true);
    status.compiling();
    const started = performance.now();
    let result;
    try {
      result = await api.compile(source, signal);
    } catch (error) {
      if (error.name !== 'AbortError') status.compileFailed();
      failed(error, 'compile');
      return;
    }
    if (signal.aborted) return;
    compiled = { source, ok: result.ok };
    onCompiled(result);
    status.compiled(result, performance.now() - started);
    if (result.ok) display(signal);
    else status.busy(false);
  }

  /** One coarse request at a time while dragging; a newer state waits for the one in flight. */
  async function dragStep(kind, run) {
    if (dragging[kind]) { dragging[kind].again = true; return; }
    const signal = newJob();
    dragging[kind] = { again: false };
    try {
      await run(signal);
    } catch (error) {
      failed(error, kind);
    }
    const { again } = dragging[kind];
    dragging[kind] = null;
    if (again && !signal.aborted) dragStep(kind, run);
  }

  return {
    /** The text changed: recompile after a pause. */
    edited() {
      clearTimeout(pauseTimer);
      pauseTimer = setTimeout(rebuild, PAUSE_MS);
    },
    /** Recompile now (another model was opened, or Ctrl+Enter). */
    rebuild,
    /** A parameter moved: coarse while dragging, fine on release. */
    paramsChanged(commit) {
      if (!compiled?.ok) return;
      const mode = getMode();
      if (mode.update) {
        if (commit) showIn(mode, 'params', true, newJob());
        else dragStep('mesh', (signal) => mode.update({ model: model(), change: 'params', commit: false, signal }));
      } else if (commit) refine([FINE], newJob());
      else dragStep('mesh', (signal) => mesh(COARSE, signal));
    },
    /** The section plane moved or changed axis: a coarse slice while dragging, a fine one after. */
    sectionChanged(commit) {
      if (!compiled?.ok) return;
      const mode = getMode();
      if (mode.update && !mode.slices) {
        mode.update({ model: model(), change: 'section', commit, signal: newJob() }).catch((error) => failed(error, mode.label));
      } else if (mode.update) {
        if (commit) slice(FINE, newJob()).catch((error) => failed(error, 'slice'));
        else dragStep('slice', (signal) => slice(COARSE, signal));
      } else if (commit) {
        const signal = newJob();
        slice(Math.max(shownResolution, FINE), signal).catch((error) => failed(error, 'slice'));
        if (shownResolution < IDLE) refine([], signal);
      } else {
        dragStep('slice', (signal) => slice(COARSE, signal));
      }
    },
    /** Shows the last compiled model again, in a display mode just switched to. */
    redisplay() {
      if (compiled?.ok) display(newJob());
    },
    /** Stops everything in flight (an imported mesh replaced the model in the view). */
    stop() {
      clearTimeout(pauseTimer);
      newJob();
      compiled = null;
      status.busy(false);
    },
  };
}
