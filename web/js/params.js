// The parameter sliders: one per `-- @param a[i] NAME MIN..MAX = DEFAULT (description)` line
// that /api/compile reports, the values of a[] they give, and their events (input while
// dragging, change on release), in a panel that folds away.

/** A step that gives about 500 positions over the range, rounded to 1, 2 or 5 times a power of ten. */
function niceStep(min, max) {
  const raw = (max - min) / 500 || 0.01;
  const power = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
}

const decimals = (step) => Math.max(0, -Math.floor(Math.log10(step)));

export function createParams({ panel, list, resetButton, foldButton, onInput, onCommit }) {
  let specs = [];
  const values = new Map(); // index -> the value the user chose
  const rows = new Map(); // index -> { range, number }

  function setValue(index, value, { commit }) {
    const spec = specs.find((s) => s.index === index);
    const v = Math.min(spec.max, Math.max(spec.min, value));
    values.set(index, v);
    const row = rows.get(index);
    row.range.value = v;
    row.number.value = v.toFixed(decimals(Number(row.range.step)));
    (commit ? onCommit : onInput)();
  }

  function build() {
    list.replaceChildren();
    rows.clear();
    panel.hidden = specs.length === 0;
    for (const spec of specs) {
      const step = niceStep(spec.min, spec.max);
      const value = values.get(spec.index) ?? spec.default;
      const row = document.createElement('div');
      row.className = 'param';
      row.title = spec.description ? `a[${spec.index}]: ${spec.description}` : `a[${spec.index}]`;
      const id = `param-${spec.index}`;
      const label = Object.assign(document.createElement('label'), { htmlFor: id, textContent: spec.name });
      const number = Object.assign(document.createElement('input'), {
        className: 'value', type: 'number', step, min: spec.min, max: spec.max, value: value.toFixed(decimals(step)),
      });
      number.setAttribute('aria-label', `${spec.name} value`);
      const range = Object.assign(document.createElement('input'), { id, type: 'range', min: spec.min, max: spec.max, step, value });
      range.dataset.index = spec.index;
      const ends = document.createElement('div');
      ends.className = 'range';
      ends.append(...[spec.min, `a[${spec.index}]`, spec.max].map((t) => Object.assign(document.createElement('span'), { textContent: t })));
      row.append(label, number, range, ends);
      if (spec.description) {
        row.append(Object.assign(document.createElement('div'), { className: 'description', textContent: spec.description }));
      }
      range.addEventListener('input', () => setValue(spec.index, Number(range.value), { commit: false }));
      range.addEventListener('change', () => setValue(spec.index, Number(range.value), { commit: true }));
      number.addEventListener('change', () => {
        if (Number.isFinite(number.valueAsNumber)) setValue(spec.index, number.valueAsNumber, { commit: true });
      });
      rows.set(spec.index, { range, number });
      list.append(row);
    }
  }

  const fold = (folded) => {
    panel.classList.toggle('folded', folded);
    foldButton.setAttribute('aria-expanded', String(!folded));
  };
  foldButton.addEventListener('click', () => fold(!panel.classList.contains('folded')));
  fold(window.innerWidth < 760); // on a phone the sliders would cover the model

  resetButton.addEventListener('click', () => {
    values.clear();
    build();
    onCommit();
  });

  const key = (list) => JSON.stringify(list.map((s) => [s.index, s.name, s.min, s.max, s.default, s.description]));

  return {
    /**
     * Takes the parameters of a fresh compile. Values the user chose survive while their
     * parameter keeps its index, name and range; `fresh` (another model) forgets them all.
     */
    setSpecs(next, { fresh = false } = {}) {
      if (fresh) values.clear();
      if (!fresh && key(next) === key(specs)) return;
      for (const [index, v] of values) {
        const spec = next.find((s) => s.index === index);
        const old = specs.find((s) => s.index === index);
        if (!spec || !old || spec.name !== old.name || spec.min !== old.min || spec.max !== old.max || v < spec.min || v > spec.max) values.delete(index);
      }
      specs = next;
      build();
    },
    /** The a[] array to evaluate with: the chosen or default values, 0 for undocumented items. */
    values() {
      const count = Math.max(0, ...specs.map((s) => s.index));
      const a = new Array(count).fill(0);
      for (const s of specs) a[s.index - 1] = values.get(s.index) ?? s.default;
      return a;
    },
  };
}
