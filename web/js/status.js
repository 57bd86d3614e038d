// The status line: compile state, the resolution and triangle count of the mesh in view, how
// long things took, and the latest message. It also marks <body data-busy> while the pipeline
// works and counts meshes and slices shown (data-count, data-slices), which the browser tests
// wait on.

export function createStatus({ compile, mesh, time, message }) {
  let compileMs = 0;
  let meshText = ''; // what the mesh field said before the request in flight
  const set = (el, text, kind = '') => {
    el.textContent = text;
    el.className = `st ${kind}`.trim();
  };
  const plural = (n, word) => `${n} ${word}${n === 1 ? '' : 's'}`;

  return {
    compiling() {
      set(compile, 'Compiling…', 'busy');
      set(message, '');
    },
    compiled(result, ms) {
      compileMs = ms;
      const errors = result.diagnostics.filter((d) => d.severity !== 'warning').length;
      const warnings = result.diagnostics.length - errors;
      if (result.ok) set(compile, warnings ? `Compiled, ${plural(warnings, 'warning')}` : 'Compiled', 'ok');
      else set(compile, `${plural(errors, 'error')}${warnings ? `, ${plural(warnings, 'warning')}` : ''}`, 'error');
      set(time, `compile ${ms.toFixed(0)} ms`);
      document.body.dataset.compile = result.ok ? 'ok' : 'error';
      document.body.dataset.compiles = Number(document.body.dataset.compiles ?? 0) + 1;
    },
    compileFailed() {
      set(compile, 'Not compiled', 'error');
    },
    meshing(resolution) {
      if (!mesh.classList.contains('busy')) meshText = mesh.textContent;
      set(mesh, `Meshing at ${resolution}…`, 'busy');
    },
    meshed(resolution, triangles, ms) {
      set(mesh, `${resolution}³ · ${triangles.toLocaleString('en')} triangles`);
      set(time, `compile ${compileMs.toFixed(0)} ms · mesh ${ms.toFixed(0)} ms`);
      mesh.dataset.resolution = resolution;
      mesh.dataset.triangles = triangles;
      mesh.dataset.count = Number(mesh.dataset.count ?? 0) + 1;
    },
    /** The view shows the model some other way than as a mesh (a display mode): say how. */
    showing(text) {
      set(mesh, text);
    },
    sliced(size, ms) {
      set(time, `compile ${compileMs.toFixed(0)} ms · section ${size}² ${ms.toFixed(0)} ms`);
      mesh.dataset.slices = Number(mesh.dataset.slices ?? 0) + 1;
    },
    imported(name, triangles) {
      set(compile, `Viewing ${name}`);
      set(mesh, `${triangles.toLocaleString('en')} triangles`);
      set(time, '');
    },
    busy(on) {
      document.body.dataset.busy = on ? 'true' : 'false';
      if (!on && mesh.classList.contains('busy')) set(mesh, meshText);
    },
    message(text, kind = '') {
      set(message, text, `message ${kind}`);
    },
  };
}
