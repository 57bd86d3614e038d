// The adaptive session (docs/API.md, `/api/session`): opens the WebSocket, measures the
// profile with web/js/probe.js on connect and then every `interval` ms and whenever the
// network changes (online, offline, connection type), sends it with the model on show, and
// hands each decision (mode, reason, estimates, switched) to `onDecision`. The UI sets the
// model with setModel(), the slides it would show in server-images mode with setSlides() (the
// server renders them ahead once it puts the client in that mode) and the user's choice with
// override(mode | null).
import { measure } from './probe.js';

const RECONNECT_MS = [1000, 2000, 5000, 10000, 30000];
/** A network event is followed by a new measurement after this pause (events come in bursts). */
const SETTLE_MS = 1500;

/**
 * `onDecision({ mode, reason, estimates, switched })`, `onError({ error, status,
 * diagnostics })` and `onProfile(profile)` are called as things arrive. Returns
 * `{ setModel, override, measureNow, close, profile }`.
 */
export function connectAdaptive({ onDecision = () => {}, onError = () => {}, onProfile = () => {}, interval = 30000 } = {}) {
  let socket = null;
  let model = null;
  let slides = null;
  let pinned = null;
  let profile = null;
  let closed = false;
  let attempts = 0;
  let timer = null;
  let settle = null;
  let measuring = null;
  const pings = new Map();
  let nextPing = 0;

  const url = `${location.protocol === 'https:' ? 'wss:' : 'ws:'}//${location.host}/api/session`;
  const open = () => socket?.readyState === WebSocket.OPEN;
  const send = (message) => { if (open()) socket.send(JSON.stringify(message)); };

  /** A round trip over the socket; over HTTP while the socket is not open. */
  const ping = () => {
    if (!open()) return fetch('/api/health', { cache: 'no-store' }).then((r) => r.arrayBuffer());
    const t = nextPing++;
    return new Promise((resolve) => {
      pings.set(t, resolve);
      send({ type: 'ping', t });
    });
  };

  async function measureNow() {
    // One measurement at a time: a request during one waits for it.
    measuring ??= (async () => {
      try {
        profile = await measure({ ping });
        onProfile(profile);
        send({ type: 'profile', profile });
      } catch (error) {
        onError({ error: `the probe failed: ${error.message}`, status: 0 });
      } finally {
        measuring = null;
      }
    })();
    return measuring;
  }

  function connect() {
    if (closed) return; // a reconnection planned before close()
    socket = new WebSocket(url);
    socket.addEventListener('open', () => {
      attempts = 0;
      if (pinned) send({ type: 'override', mode: pinned });
      if (model) send({ type: 'model', ...model });
      if (slides) send({ type: 'slides', ...slides });
      measureNow();
    });
    socket.addEventListener('message', (event) => {
      const message = JSON.parse(event.data);
      if (message.type === 'pong') {
        pings.get(message.t)?.();
        pings.delete(message.t);
      } else if (message.type === 'decision') {
        const { mode, reason, estimates, switched } = message;
        onDecision({ mode, reason, estimates, switched });
      } else if (message.type === 'error') {
        onError(message);
      }
    });
    socket.addEventListener('close', () => {
      for (const resolve of pings.values()) resolve();
      pings.clear();
      if (!closed) setTimeout(connect, RECONNECT_MS[Math.min(attempts++, RECONNECT_MS.length - 1)]);
    });
  }

  const soon = () => {
    clearTimeout(settle);
    settle = setTimeout(measureNow, SETTLE_MS);
  };
  window.addEventListener('online', soon);
  window.addEventListener('offline', soon);
  navigator.connection?.addEventListener('change', soon);
  timer = setInterval(measureNow, interval);
  connect();

  return {
    /** The model on show: `{ source, params?, object? }` or `{ model: id }`. */
    setModel(next) {
      model = next;
      send({ type: 'model', ...model });
    },
    /** The slides the viewer would show: the body of POST /api/slides, with the camera's `view`. */
    setSlides(next) {
      slides = next;
      send({ type: 'slides', ...slides });
    },
    /** Pins a mode (`server-images`, ...) or, with null, lets the server decide again. */
    override(mode) {
      pinned = mode;
      send({ type: 'override', mode });
    },
    measureNow,
    get profile() { return profile; },
    close() {
      closed = true;
      clearInterval(timer);
      clearTimeout(settle);
      window.removeEventListener('online', soon);
      window.removeEventListener('offline', soon);
      navigator.connection?.removeEventListener('change', soon);
      socket?.close();
    },
  };
}
