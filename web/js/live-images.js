// The server's live view over the WebSocket /api/live (docs/API.md): the scene (the model,
// its parameters and the cut plane) and camera requests go out as JSON; every frame comes as
// a JSON header, echoing the camera's `seq`, and one binary JPEG. One camera is in flight at a
// time and the newest waits for it, older waiting ones being dropped, so a drag never builds a
// queue of stale frames on a slow link or a busy server. A new scene needs no camera: the
// server redraws the last one it had.

export function createLiveImages({ onFrame }) {
  const url = `${location.protocol === 'https:' ? 'wss:' : 'ws:'}//${location.host}/api/live`;
  let socket = null;
  let ready = null; // resolves when the socket is open
  let scene = null; // the last scene message, sent again on a new connection
  let sceneSent = false;
  let cameraSent = false; // on this connection, so the server can redraw for a new scene
  let inFlight = null; // { message, resolve, reject } sent, waiting for its frame
  let waiting = null; // the newest camera not sent yet
  let sceneWaiters = []; // callers waiting for the first frame of the newest scene
  let header = null; // the frame header whose image comes next
  let seq = 0;

  const send = (message) => socket.send(JSON.stringify(message));

  function received(frame) {
    const answers = inFlight && frame.seq === inFlight.message.seq;
    frame.quality = answers ? inFlight.message.quality : 'full'; // a new scene's redraw is full
    onFrame(frame);
    for (const w of sceneWaiters.splice(0)) w.resolve(frame);
    if (answers) finish(null, frame);
  }

  function failed(error) {
    for (const w of sceneWaiters.splice(0)) w.reject(error);
    finish(error);
  }

  function connect() {
    if (socket) return ready;
    const mine = new WebSocket(url);
    mine.binaryType = 'blob';
    socket = mine;
    sceneSent = false;
    cameraSent = false;
    ready = new Promise((resolve, reject) => {
      mine.addEventListener('open', resolve, { once: true });
      mine.addEventListener('error', () => reject(new Error('the live view cannot reach the server')), { once: true });
    });
    mine.addEventListener('message', ({ data }) => {
      if (typeof data !== 'string') {
        const frame = { ...header, blob: new Blob([data], { type: 'image/jpeg' }) };
        header = null;
        received(frame);
        return;
      }
      const message = JSON.parse(data);
      if (message.type === 'frame') header = message;
      else if (message.type === 'error') {
        const error = new Error(message.error ?? 'the live view failed');
        error.status = message.status;
        error.diagnostics = message.diagnostics ?? [];
        failed(error);
      }
    });
    mine.addEventListener('close', () => {
      if (socket !== mine) return;
      socket = null;
      header = null;
      failed(new Error('the live view lost its connection'));
    });
    return ready;
  }

  function finish(error, frame) {
    const done = inFlight;
    inFlight = null;
    if (error) done?.reject(error);
    else done?.resolve(frame);
    pump();
  }

  async function pump() {
    if (inFlight || !waiting) return;
    inFlight = waiting;
    waiting = null;
    const mine = inFlight;
    try {
      await connect();
    } catch (error) {
      socket = null;
      if (inFlight === mine) failed(error);
      return;
    }
    if (inFlight !== mine) return;
    if (!sceneSent && scene) {
      send(scene);
      sceneSent = true;
    }
    send(mine.message);
    cameraSent = true;
  }

  /**
   * Asks for a frame of `camera` ({ eye, target, up, fov, width, height }) at `quality`
   * ('draft' or 'full'); resolves with the frame { blob, seq, width, height, ms, quality } once it is
   * shown, or with null when a newer camera replaced it before it was sent.
   */
  function request(camera, quality) {
    return new Promise((resolve, reject) => {
      waiting?.resolve(null);
      waiting = { message: { type: 'camera', seq: ++seq, quality, ...camera }, resolve, reject };
      pump();
    });
  }

  return {
    request,
    /**
     * Shows the model `{ source, params, object?, plane? }`; resolves with its first frame.
     * `camera` is asked for only when the server has none to redraw.
     */
    setScene(next, camera) {
      scene = { type: 'scene', ...next };
      sceneSent = false;
      const first = new Promise((resolve, reject) => sceneWaiters.push({ resolve, reject }));
      if (socket?.readyState === WebSocket.OPEN) {
        send(scene);
        sceneSent = true;
      }
      if (!cameraSent) request(camera, 'full').catch(() => {});
      return first;
    },
    close() {
      waiting?.resolve(null);
      waiting = null;
      for (const w of sceneWaiters.splice(0)) w.resolve(null);
      const open = socket;
      socket = null;
      finish(null, null);
      open?.close();
    },
  };
}
