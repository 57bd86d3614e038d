// The server's live view over the WebSocket /api/live (docs/API.md): the scene (the model,
// its parameters and the cut plane) and camera requests go out as JSON; every answer is a
// JSON frame header followed by one binary JPEG. One request is in flight at a time and the
// newest waits for it, older waiting ones being dropped, so a drag never builds a queue of
// stale frames on a slow link or a busy server.

export function createLiveImages({ onFrame }) {
  const url = `${location.protocol === 'https:' ? 'wss:' : 'ws:'}//${location.host}/api/live`;
  let socket = null;
  let ready = null; // resolves when the socket is open
  let scene = null; // the last scene, sent again on a new connection
  let sceneSent = false;
  let inFlight = null; // { message, resolve, reject } sent, waiting for its frame
  let waiting = null; // the newest request not sent yet
  let header = null; // the frame header whose image comes next
  let seq = 0;

  function settle(request, error, frame) {
    if (!request) return;
    if (error) request.reject(error);
    else request.resolve(frame);
  }

  function connect() {
    if (socket) return ready;
    const mine = new WebSocket(url);
    mine.binaryType = 'blob';
    socket = mine;
    sceneSent = false;
    ready = new Promise((resolve, reject) => {
      mine.addEventListener('open', resolve, { once: true });
      mine.addEventListener('error', () => reject(new Error('the live view cannot reach the server')), { once: true });
    });
    mine.addEventListener('message', ({ data }) => {
      if (typeof data !== 'string') {
        const frame = { ...header, blob: new Blob([data], { type: 'image/jpeg' }), quality: inFlight?.message.quality };
        header = null;
        onFrame(frame);
        finish(null, frame);
        return;
      }
      const message = JSON.parse(data);
      if (message.type === 'frame') header = message;
      else if (message.type === 'error') {
        const error = new Error(message.error ?? 'the live view failed');
        error.status = message.status;
        error.diagnostics = message.diagnostics ?? [];
        finish(error);
      }
    });
    mine.addEventListener('close', () => {
      if (socket !== mine) return;
      socket = null;
      header = null;
      finish(new Error('the live view lost its connection'));
    });
    return ready;
  }

  function finish(error, frame) {
    const done = inFlight;
    inFlight = null;
    settle(done, error, frame);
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
      if (inFlight === mine) finish(error);
      return;
    }
    if (inFlight !== mine) return;
    if (!sceneSent && scene) {
      socket.send(JSON.stringify(scene));
      sceneSent = true;
    }
    socket.send(JSON.stringify(mine.message));
  }

  return {
    /** The model to draw: `{ source, params, object?, plane? }`. */
    setScene(next) {
      scene = { type: 'scene', ...next };
      sceneSent = false;
      if (socket?.readyState === WebSocket.OPEN && !inFlight) {
        socket.send(JSON.stringify(scene));
        sceneSent = true;
      }
    },
    /**
     * Asks for a frame of `camera` ({ eye, target, up, fov, width, height }) at `quality`
     * ('draft' or 'full'); resolves with { blob, width, height, ms, quality } when it is
     * shown, or with null when a newer request replaced it before it was sent.
     */
    request(camera, quality) {
      return new Promise((resolve, reject) => {
        settle(waiting, null, null);
        waiting = { message: { type: 'camera', seq: ++seq, quality, ...camera }, resolve, reject };
        pump();
      });
    },
    close() {
      settle(waiting, null, null);
      waiting = null;
      const open = socket;
      socket = null;
      finish(null, null);
      open?.close();
    },
  };
}
