// The live pipeline: an edit, after a short pause, compiles (diagnostics, parameters), then
// hands the compiled model to the current display mode (modes.js), which shows it and asks
// for the cross-section's slice when it wants one. A new edit aborts everything in flight.
// Dragging a slider or the section plane asks for one coarse answer at a time, the newest.
// The model is named by `getRef()`: `{ source }`, or `{ model, version? }` for one the caller
// may only view (whose source the page never has).
import * as api from './api.js';

const PAUSE_MS = 400;
/** The pixels of the section's slice at each quality a mode asks for. */
const SLICE_RESOLUTION = { coarse: 128, fine: 256, finest: 320 };

/** `maySlice()` is false for a model whose viewer may not have its cross-section's picture
 * (geometry): the section then only clips. */
export function createLive({ getRef, getParams, getObject, getMode, section, onCompiled, onSlice, status, maySlice = () => true }) {
  let pauseTimer = 0;
  let controller = null; // of the current job: an edit, a committed slider, a section move
  let compiled = null; // { ref, ok } of the last compile
  const dragging = { mesh: null, slice: null }; // a drag's request in flight, and whether a newer one waits

  const model = () => {
    const request = { ...compiled.ref, params: getParams() };
    const object = getObject();
    if (object) request.object = object;
    return request;
  };

  function newJob() {
    controller?.abort();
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

  async function slice(quality, signal) {
    const plane = section.request(SLICE_RESOLUTION[quality]);
    if (!plane || !compiled?.ok || !maySlice()) return;
    const started = performance.now();
    const result = await api.slice({ ...model(), ...plane }, signal);
    if (signal.aborted) return;
    onSlice(result);
    status.sliced(result.size, performance.now() - started);
  }

  /** What a mode's update() is handed (modes.js). */
  const job = (change, commit, signal) => ({ model: model(), change, commit, signal, slice: (quality) => slice(quality, signal), failed });

  /** Hands the model to the display mode, with the status busy until it has shown it. */
  async function showIn(mode, change, signal) {
    status.busy(true);
    try {
      await mode.update(job(change, true, signal));
    } catch (error) {
      failed(error, mode.label.toLowerCase());
      return;
    }
    if (!signal.aborted) status.busy(false);
  }

  async function rebuild() {
    clearTimeout(pauseTimer);
    const signal = newJob();
    const ref = getRef();
    status.busy(true);
    status.compiling();
    const started = performance.now();
    let result;
    try {
      result = await api.compile(ref, signal);
    } catch (error) {
      if (error.status === 403 && !('source' in ref)) {
        // A viewer may not compile this model (its protection shows pictures only): it is
        // shown without sliders, as the server draws it.
        result = { ok: true, diagnostics: [], params: [], objects: [] };
      } else {
        if (error.name !== 'AbortError') status.compileFailed();
        failed(error, 'compile');
        return;
      }
    }
    if (signal.aborted) return;
    compiled = { ref, ok: result.ok };
    onCompiled(result);
    status.compiled(result, performance.now() - started);
    if (result.ok) showIn(getMode(), 'model', signal);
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
      if (commit) showIn(mode, 'params', newJob());
      else dragStep('mesh', (signal) => mode.update(job('params', false, signal)));
    },
    /** The section plane moved or changed axis. A mode that shows the server's slice gets a
     * coarse one while the plane is dragged and is told when it rests; any other is told of
     * every move. */
    sectionChanged(commit) {
      if (!compiled?.ok) return;
      const mode = getMode();
      if (mode.slices && !commit) dragStep('slice', (signal) => slice('coarse', signal));
      else mode.update(job('section', commit, newJob())).catch((error) => failed(error, mode.slices ? 'slice' : mode.label));
    },
    /** Shows the last compiled model again, in a display mode just switched to. */
    redisplay() {
      if (compiled?.ok) showIn(getMode(), 'model', newJob());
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
