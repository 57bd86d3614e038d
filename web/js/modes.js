// The viewer's display modes and the control that switches them. A mode decides how the
// current model reaches the screen: `server-mesh` (meshes from /api/mesh), `client-mesh` (the
// model's JavaScript meshed in a worker), `client-raymarch` (its GLSL traced on a full-screen
// pass) and `server-images` (pictures the server renders). All share the viewer, its camera
// and the cross-section, so switching keeps the view.
//
// A mode is an object { name, label, title, slices, activate(), deactivate(), update(job) }
// where activate and deactivate may be left out. The live pipeline (live.js) calls
// `update({ model, change, commit, signal, slice, failed })` with the compiled model's request
// ({ source, params, object? }) when the model, its parameters or the section changed (change
// 'model' | 'params' | 'section'); `commit` is false while a slider is dragged. A mode that
// shows the server's slice on the cut face (`slices`) asks for it with `slice(quality)`
// ('coarse' | 'fine' | 'finest'), and is told of the section only once the plane rests: the
// pipeline slices a dragged plane itself. `failed(error, what)` reports a failure of work the
// mode goes on with after update has settled. Modes join with register(), and anything (the
// adaptive engine) may call setMode(); a 'change' event tells of a switch. `allow(names)`
// narrows the modes to those a viewed model's protection permits (null: all again): the
// others' buttons are disabled, and if the current one is not among them the first that is
// takes over, with a 'change' event whose `forced` is true; an 'allow' event tells of it.

export function createModes({ container, onSwitch }) {
  const modes = new Map();
  const events = new EventTarget();
  let current = null;
  let permitted = null; // the names allowed, or null for all
  const allowed = (name) => permitted === null || permitted.includes(name);

  function button(mode) {
    const b = Object.assign(document.createElement('button'), { textContent: mode.label, title: mode.title ?? mode.label });
    b.dataset.mode = mode.name;
    b.setAttribute('role', 'radio');
    b.addEventListener('click', () => setMode(mode.name));
    return b;
  }

  function showCurrent() {
    for (const b of container.querySelectorAll('[data-mode]')) {
      const on = b.dataset.mode === current?.name;
      b.classList.toggle('on', on);
      b.setAttribute('aria-checked', String(on));
      b.disabled = !allowed(b.dataset.mode);
    }
    container.dataset.current = current?.name ?? '';
  }

  /** Switches to the mode called `name`; an unknown name is an error, the same one does nothing. */
  function setMode(name, { forced = false } = {}) {
    const next = modes.get(name);
    if (!next) throw new Error(`there is no display mode "${name}"`);
    if (!allowed(name)) throw new Error(`the display mode "${name}" is not allowed for this model`);
    if (next === current) return;
    const previous = current;
    previous?.deactivate?.();
    current = next;
    next.activate?.();
    showCurrent();
    onSwitch?.(next, previous, { forced });
    events.dispatchEvent(new CustomEvent('change', { detail: { mode: name, previous: previous?.name ?? null, forced } }));
  }

  return {
    /** Adds a mode, with its button in the control; the first one registered is the current. */
    register(mode) {
      if (modes.has(mode.name)) throw new Error(`the display mode "${mode.name}" is registered twice`);
      modes.set(mode.name, mode);
      container.append(button(mode));
      if (!current) { current = mode; mode.activate?.(); }
      showCurrent();
    },
    setMode,
    allowed,
    /** Allows only the modes `names` (null: every mode). */
    allow(names) {
      permitted = names === null ? null : [...names];
      const first = [...modes.keys()].find(allowed);
      if (current && !allowed(current.name) && first) setMode(first, { forced: true });
      showCurrent();
      events.dispatchEvent(new CustomEvent('allow', { detail: { modes: permitted } }));
    },
    get current() { return current; },
    get names() { return [...modes.keys()]; },
    addEventListener: (...args) => events.addEventListener(...args),
    removeEventListener: (...args) => events.removeEventListener(...args),
  };
}
