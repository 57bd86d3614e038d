// The image slider, for clients that cannot draw 3-D: one server-rendered view of a matrix of
// slides (POST /api/slides, docs/API.md) at a time, turned by dragging or the arrow keys or
// turning by itself at a chosen speed. The views next to the one in sight are fetched ahead
// into a small buffer (not the whole matrix), so turning shows them without waiting.

/** Slides kept fetched at once. */
const BUFFER = 24;
/** Pixels of drag per step of longitude or latitude. */
const DRAG_STEP = 12;
/** The fastest turn, in steps of longitude per second. */
export const MAX_SPEED = 30;

/**
 * A slider in `container`. `show(request)` announces the slides of a model (the body of
 * POST /api/slides) and shows the view from longitude 0 nearest the equator; `turn(dLon,
 * dLat)` moves the view (longitude wraps, latitude stops at the poles); `setSpeed(s)` turns
 * it by itself at `s` steps a second (0 stops). `view`, `fetched` and `buffered` tell what it
 * shows and has loaded, for the page and its tests.
 */
export function createSlides(container) {
  const root = document.createElement('div');
  root.className = 'slides';
  root.tabIndex = 0;
  const image = document.createElement('img');
  image.alt = 'the model, rendered by the server';
  image.draggable = false;
  // The drag is the slider's, not the page's scroll or an image drag.
  image.style.cssText = 'display: block; max-width: 100%; touch-action: none; user-select: none; cursor: grab;';
  const speed = document.createElement('input');
  Object.assign(speed, { type: 'range', min: 0, max: MAX_SPEED, step: 1, value: 0, title: 'turning speed' });
  speed.className = 'slides-speed';
  root.append(image, speed);
  container.appendChild(root);

  let deck = null;
  let view = { lon: 0, lat: 0 };
  let fetched = 0;
  const buffer = new Map(); // "lon,lat" -> Promise of an object URL, least recently used first
  let turning = 0;
  let frame = 0;
  let last = 0;
  let carried = 0;

  const wrap = (lon) => ((lon % deck.grid[0]) + deck.grid[0]) % deck.grid[0];
  const clampLat = (lat) => Math.max(0, Math.min(deck.grid[1] - 1, lat));
  const keyOf = (lon, lat) => `${lon},${lat}`;

  function load(lon, lat) {
    const key = keyOf(lon, lat);
    let entry = buffer.get(key);
    if (entry) {
      buffer.delete(key); // to the most recent end
    } else {
      fetched += 1;
      const url = deck.url.replace('{lon}', lon).replace('{lat}', lat);
      entry = fetch(url).then((r) => {
        if (!r.ok) throw new Error(`slide ${key}: ${r.status}`);
        return r.blob();
      }).then((blob) => URL.createObjectURL(blob));
      entry.catch(() => buffer.delete(key));
    }
    buffer.set(key, entry);
    while (buffer.size > BUFFER) {
      const [oldest, promise] = buffer.entries().next().value;
      buffer.delete(oldest);
      promise.then((u) => { if (image.dataset.slide !== oldest) URL.revokeObjectURL(u); }, () => {});
    }
    return entry;
  }

  /** The views a turn reaches next, nearest first. */
  function neighbours({ lon, lat }) {
    const around = [[1, 0], [-1, 0], [2, 0], [-2, 0], [0, 1], [0, -1], [1, 1], [-1, 1], [1, -1], [-1, -1], [3, 0], [-3, 0]];
    return around.map(([a, b]) => [wrap(lon + a), clampLat(lat + b)]).filter(([a, b]) => a !== lon || b !== lat);
  }

  async function display() {
    const { lon, lat } = view;
    const key = keyOf(lon, lat);
    const url = await load(lon, lat);
    if (keyOf(view.lon, view.lat) !== key) return; // turned on meanwhile
    image.src = url;
    image.dataset.slide = key;
    for (const [a, b] of neighbours(view)) load(a, b).catch(() => {});
  }

  function turn(dLon, dLat) {
    if (!deck) return;
    view = { lon: wrap(view.lon + dLon), lat: clampLat(view.lat + dLat) };
    display().catch(() => {});
  }

  function tick(now) {
    frame = 0;
    if (!turning) return;
    carried += ((now - (last || now)) / 1000) * turning;
    last = now;
    const steps = Math.floor(carried);
    if (steps) {
      carried -= steps;
      turn(steps, 0);
    }
    frame = requestAnimationFrame(tick);
  }

  function setSpeed(stepsPerSecond) {
    turning = Math.max(0, Math.min(MAX_SPEED, Number(stepsPerSecond) || 0));
    speed.value = String(turning);
    last = 0;
    carried = 0;
    if (turning && !frame) frame = requestAnimationFrame(tick);
  }

  speed.addEventListener('input', () => setSpeed(speed.value));
  root.addEventListener('keydown', (event) => {
    const moves = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
    const move = moves[event.key];
    if (!move) return;
    event.preventDefault();
    turn(...move);
  });
  let drag = null;
  image.addEventListener('pointerdown', (event) => {
    drag = { x: event.clientX, y: event.clientY };
    image.setPointerCapture?.(event.pointerId);
    root.focus();
  });
  image.addEventListener('pointermove', (event) => {
    if (!drag) return;
    // Dragging right turns the model right: the camera moves the other way round.
    const steps = [Math.trunc((drag.x - event.clientX) / DRAG_STEP), Math.trunc((event.clientY - drag.y) / DRAG_STEP)];
    if (!steps[0] && !steps[1]) return;
    drag = { x: drag.x - steps[0] * DRAG_STEP, y: drag.y + steps[1] * DRAG_STEP };
    turn(steps[0], steps[1]);
  });
  const endDrag = () => { drag = null; };
  image.addEventListener('pointerup', endDrag);
  image.addEventListener('pointercancel', endDrag);

  return {
    async show(request) {
      const response = await fetch('/api/slides', { method: 'POST', body: JSON.stringify(request) });
      const body = await response.json();
      if (!response.ok) throw new Error(body.error);
      for (const promise of buffer.values()) promise.then((u) => URL.revokeObjectURL(u), () => {});
      buffer.clear();
      deck = body;
      view = { lon: 0, lat: Math.floor(deck.grid[1] / 2) };
      await display();
    },
    turn,
    setSpeed,
    get view() { return { ...view }; },
    get fetched() { return fetched; },
    get buffered() { return buffer.size; },
    element: root,
    image,
    destroy() {
      setSpeed(0);
      root.remove();
    },
  };
}
