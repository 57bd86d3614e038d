// Image slides (docs/API.md, POST /api/slides): a matrix of server-rendered views around the
// model, `lon` columns of azimuth (360° * i / lon) by `lat` rows of elevation (-90° to 90°),
// shown one at a time. Only views near the one on show are fetched, into a small buffer that
// forgets the farthest, never the whole matrix. Dragging (as the 3-D viewer's orbit: a full
// turn per viewer height), the arrow keys and the auto-rotation speed turn it a view at a time.

/** Pictures kept at most. */
const BUFFER = 24;
/** Columns fetched on each side of the view (more ahead while it spins); rows one each side. */
const AROUND = 2;
const AHEAD = 4;
/** Slides fetched at once: the server renders each on first request, so more would only queue there. */
const PARALLEL = 2;

export function createImageSlides({ surface, img, onTurn, onShown }) {
  let deck = null; // { lon, lat, path(i, j), controller } of the slides on show
  let at = { i: 0, j: 0 };
  let speed = 0; // degrees a second, positive turns the azimuth up
  let spin = { last: 0, carry: 0, frame: 0 };
  const buffer = new Map(); // 'i,j' -> { i, j, url: Promise<object URL>, objectUrl }
  let fetched = 0;

  const wrap = (i) => ((i % deck.lon) + deck.lon) % deck.lon;
  const clampRow = (j) => Math.min(Math.max(j, 0), deck.lat - 1);
  const azimuth = (i) => (360 * i) / deck.lon;
  const elevation = (j) => (deck.lat === 1 ? 0 : -90 + (180 * j) / (deck.lat - 1));

  function distance(entry) {
    const di = Math.abs(entry.i - at.i);
    return Math.min(di, deck.lon - di) + Math.abs(entry.j - at.j);
  }

  function forget(entry) {
    buffer.delete(`${entry.i},${entry.j}`);
    if (entry.start) {
      queue = queue.filter((s) => s !== entry.start);
      entry.drop(); // never started: whoever waits for it hears so
    }
    if (entry.objectUrl) URL.revokeObjectURL(entry.objectUrl);
  }

  // Fetches wait in `queue`, the view on show first, PARALLEL at a time.
  let queue = [];
  let running = 0;
  function next() {
    while (running < PARALLEL && queue.length) {
      const start = queue.shift();
      running += 1;
      start().finally(() => { running -= 1; next(); });
    }
  }

  /** The picture of view (i, j), fetched once while it stays in the buffer; `first` jumps the queue. */
  function get(i, j, first = false) {
    const key = `${i},${j}`;
    let entry = buffer.get(key);
    if (entry?.start && first) queue = [entry.start, ...queue.filter((s) => s !== entry.start)];
    if (!entry) {
      const { controller, path } = deck;
      entry = { i, j, objectUrl: null };
      entry.url = new Promise((resolve, reject) => {
        entry.drop = () => reject(new DOMException('the slide left the buffer', 'AbortError'));
        entry.start = () => {
          entry.start = null;
          const fetched = fetch(path(i, j), { signal: controller.signal }).then(async (response) => {
            if (!response.ok) throw new Error(`the slide ${i},${j} failed: ${response.status}`);
            entry.objectUrl = URL.createObjectURL(await response.blob());
            return entry.objectUrl;
          });
          fetched.then(resolve, reject);
          return fetched.catch(() => {});
        };
      });
      if (first) queue.unshift(entry.start);
      else queue.push(entry.start);
      next();
      entry.url.catch(() => buffer.get(key) === entry && buffer.delete(key));
      buffer.set(key, entry);
      fetched += 1;
      surface.dataset.fetched = fetched;
      for (const far of [...buffer.values()].sort((a, b) => distance(b) - distance(a))) {
        if (buffer.size <= BUFFER) break;
        if (far !== entry) forget(far);
      }
    }
    return entry.url;
  }

  function prefetch() {
    const ahead = Math.sign(speed);
    const columns = [];
    for (let d = 1; d <= AROUND; d++) columns.push(d, -d);
    for (let d = AROUND + 1; ahead && d <= AHEAD; d++) columns.push(ahead * d);
    const wanted = columns.map((d) => [wrap(at.i + d), at.j]);
    for (const dj of [1, -1]) {
      const j = clampRow(at.j + dj);
      if (j !== at.j) for (const d of [0, 1, -1]) wanted.push([wrap(at.i + d), j]);
    }
    for (const [i, j] of wanted) get(i, j).catch(() => {});
  }

  /** Shows view (i, j) (wrapped around in azimuth, clamped in elevation) once it is fetched. */
  async function show(i, j) {
    if (!deck) return;
    const mine = deck;
    at = { i: wrap(i), j: clampRow(j) };
    const { i: ci, j: cj } = at;
    onTurn(azimuth(ci), elevation(cj));
    const picture = get(ci, cj, true);
    prefetch();
    const url = await picture;
    const current = () => deck === mine && at.i === ci && at.j === cj;
    if (!current()) return;
    img.src = url;
    await img.decode().catch(() => {});
    // Another view (or deck) may have been asked for while this one decoded.
    if (!current()) return;
    surface.dataset.slide = `${ci},${cj}`;
    onShown();
  }

  function turn(di, dj) {
    return show(at.i + di, at.j + dj);
  }

  // ---- dragging and keys, as the 3-D viewer's orbit turns ----
  let drag = null;
  surface.addEventListener('pointerdown', (event) => {
    if (!deck) return;
    surface.focus();
    surface.setPointerCapture(event.pointerId);
    drag = { x: event.clientX, y: event.clientY };
  });
  surface.addEventListener('pointermove', (event) => {
    if (!drag || !deck) return;
    const height = surface.clientHeight || 1;
    const columns = Math.trunc(((event.clientX - drag.x) * deck.lon) / height);
    const rows = Math.trunc(((event.clientY - drag.y) * 2 * (deck.lat - 1)) / height);
    if (!columns && !rows) return;
    drag.x += (columns * height) / deck.lon;
    drag.y += (rows * height) / (2 * Math.max(deck.lat - 1, 1));
    turn(-columns, rows);
  });
  const endDrag = () => { drag = null; };
  surface.addEventListener('pointerup', endDrag);
  surface.addEventListener('pointercancel', endDrag);
  const KEYS = { ArrowLeft: [1, 0], ArrowRight: [-1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
  surface.addEventListener('keydown', (event) => {
    const step = KEYS[event.key];
    if (!step || !deck) return;
    event.preventDefault();
    turn(...step);
  });

  // ---- auto-rotation: a view at a time, waiting for the next picture when it lags ----
  let turning = false;
  function tick(now) {
    spin.frame = speed && deck ? requestAnimationFrame(tick) : 0;
    if (!spin.frame) return;
    const dt = spin.last ? (now - spin.last) / 1000 : 0;
    spin.last = now;
    if (turning) return;
    spin.carry += (speed * dt * deck.lon) / 360;
    if (Math.abs(spin.carry) < 1) return;
    const step = Math.sign(spin.carry);
    spin.carry -= step;
    turning = true;
    turn(step, 0).finally(() => { turning = false; });
  }

  return {
    /** Shows the slides `{ grid: [lon, lat], url }` from the view nearest (azimuth, elevation). */
    load({ grid, url }, view) {
      deck?.controller.abort();
      for (const entry of [...buffer.values()]) forget(entry);
      queue = [];
      const [lon, lat] = grid;
      deck = {
        lon, lat, controller: new AbortController(),
        path: (i, j) => url.replace('{lon}', i).replace('{lat}', j),
      };
      surface.dataset.grid = `${lon}x${lat}`;
      delete surface.dataset.slide; // until a view of these slides is on show
      const i = Math.round((((view.azimuth % 360) + 360) % 360) / (360 / lon));
      const j = lat === 1 ? 0 : Math.round(((view.elevation + 90) / 180) * (lat - 1));
      this.setSpeed(speed);
      return show(i, j);
    },
    /** Auto-rotation in degrees a second (0 stops it). */
    setSpeed(degrees) {
      speed = degrees;
      spin.carry = 0;
      spin.last = 0;
      if (speed && deck && !spin.frame) spin.frame = requestAnimationFrame(tick);
    },
    turn,
    /** Stops fetching and spinning, and forgets the pictures. */
    clear() {
      deck?.controller.abort();
      cancelAnimationFrame(spin.frame);
      spin.frame = 0;
      for (const entry of [...buffer.values()]) forget(entry);
      queue = [];
      deck = null;
    },
    get view() { return deck ? { ...at, azimuth: azimuth(at.i), elevation: elevation(at.j) } : null; },
  };
}
