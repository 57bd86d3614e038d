// The server's HTTP API (docs/API.md): JSON requests, errors as ApiError, the session's CSRF
// token sent with every state-changing request, and the decoders of the binary mesh ("WRMS")
// and slice ("WRSL") answers. A 401 (the session ended or never began) is told to whoever
// listens to `events` ('unauthorized'), which shows the sign-in form.

export class ApiError extends Error {
  constructor(status, message, body, response) {
    super(message);
    this.status = status;
    this.diagnostics = body?.diagnostics ?? [];
    this.detail = body?.detail;
    /** Seconds to wait before trying again (429), from `Retry-After`. */
    this.retryAfter = Number(response?.headers.get('Retry-After')) || null;
  }
}

/** 'unauthorized' events: a request answered 401 (its `detail` is the path). */
export const events = new EventTarget();
/** The session's CSRF token (from login or /api/auth/me), sent as `X-CSRF-Token`. */
let csrf = null;
export const setCsrf = (token) => { csrf = token ?? null; };
const SAFE = new Set(['GET', 'HEAD', 'OPTIONS']);

async function call(method, path, { json, signal, quiet401 = false } = {}) {
  const init = { method, signal, headers: {} };
  if (json !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(json);
  }
  if (csrf && !SAFE.has(method)) init.headers['X-CSRF-Token'] = csrf;
  let response;
  try {
    response = await fetch(path, init);
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, 'the server cannot be reached');
  }
  if (!response.ok) {
    let body = null;
    try { body = await response.json(); } catch { /* not JSON: the status says enough */ }
    const error = new ApiError(response.status, body?.error ?? `${response.status} ${response.statusText}`, body, response);
    if (response.status === 401 && !quiet401) events.dispatchEvent(new CustomEvent('unauthorized', { detail: path }));
    throw error;
  }
  return response;
}

const json = async (method, path, options) => {
  const response = await call(method, path, options);
  return response.status === 204 ? null : response.json();
};

export const listExamples = () => json('GET', '/api/examples').then((r) => r.examples);
export const listModels = () => json('GET', '/api/models').then((r) => r.models);
export const getModel = (id) => json('GET', `/api/models/${id}`);
export const createModel = (name, source) => json('POST', '/api/models', { json: { name, source } });
export const saveModel = (id, source, name) => json('PUT', `/api/models/${id}`, { json: { source, name } });
export const deleteModel = (id) => json('DELETE', `/api/models/${id}`);
export const listVersions = (id) => json('GET', `/api/models/${id}/versions`).then((r) => r.versions);
export const getVersion = (id, n) => json('GET', `/api/models/${id}/versions/${n}`);
/** Compiles a source text, or a saved model named as `{ model, version? }`. */
export const compile = (ref, signal) => json('POST', '/api/compile', { json: typeof ref === 'string' ? { source: ref } : ref, signal });

// ---- accounts (docs/API.md, "Accounts") ----
/** `{ mode: 'local' | 'accounts', user: { name, admin } | null, setup?, csrf? }`. */
export const me = () => json('GET', '/api/auth/me');
/** Signs in: `{ user, csrf }`; a 401 here is a wrong name or password, not a lost session. */
export const login = (username, password) => json('POST', '/api/auth/login', { json: { username, password }, quiet401: true });
/** Creates the first (admin) account from a local-mode page and signs in: `{ user, csrf }`. */
export const setup = (username, password) => json('POST', '/api/auth/setup', { json: { username, password }, quiet401: true });
export const logout = () => json('POST', '/api/auth/logout');
/** The caller's tokens: `[{ id, name, created, last_used, expires }]`, never the tokens themselves. */
export const listTokens = () => json('GET', '/api/auth/tokens').then((r) => r.tokens);
/** A new API token: `{ id, token, name }`, the token shown this once. */
export const createToken = (name) => json('POST', '/api/auth/tokens', { json: { name } });
export const revokeToken = (id) => json('DELETE', `/api/auth/tokens/${id}`);

// ---- sharing ----
/** `{ visibility, protection, exports, grants: [{ user, role }] }` (the owner only). */
export const getAccess = (id) => json('GET', `/api/models/${id}/access`);
export const putAccess = (id, access) => json('PUT', `/api/models/${id}/access`, { json: access });

/** The mesh of a model: { vertexCount, triangleCount, bounds, positions, normals?, colors?, indices }. */
export async function mesh(request, signal) {
  const response = await call('POST', '/api/mesh', { json: request, signal });
  return decodeMesh(await response.arrayBuffer());
}

/** The cut of a model by a plane: { size, u, v, rgba } (see docs/API.md for the layout). */
export async function slice(request, signal) {
  const response = await call('POST', '/api/slice', { json: request, signal });
  return decodeSlice(await response.arrayBuffer());
}

/** An exported mesh file: { blob, filename }. */
export async function exportMesh(request) {
  const response = await call('POST', '/api/export', { json: request });
  const disposition = response.headers.get('Content-Disposition') ?? '';
  const filename = /filename="?([^";]+)"?/.exec(disposition)?.[1] ?? `model.${request.format}`;
  return { blob: await response.blob(), filename };
}

function magic(view, text) {
  for (let i = 0; i < 4; i++) {
    if (view.getUint8(i) !== text.charCodeAt(i)) throw new Error(`not a ${text} answer`);
  }
}

function decodeMesh(buffer) {
  const view = new DataView(buffer);
  magic(view, 'WRMS');
  if (view.getUint32(4, true) !== 1) throw new Error('unknown mesh format version');
  const n = view.getUint32(8, true);
  const t = view.getUint32(12, true);
  const flags = view.getUint32(16, true);
  const bounds = new Float32Array(buffer, 20, 6);
  let offset = 44;
  const take = (Type, count) => {
    const array = new Type(buffer, offset, count);
    offset += array.byteLength;
    return array;
  };
  const positions = take(Float32Array, 3 * n);
  const normals = flags & 1 ? take(Float32Array, 3 * n) : null;
  const colors = flags & 2 ? take(Uint8Array, 4 * n) : null;
  const indices = take(Uint32Array, 3 * t);
  return { vertexCount: n, triangleCount: t, bounds: Array.from(bounds), positions, normals, colors, indices };
}

function decodeSlice(buffer) {
  const view = new DataView(buffer);
  magic(view, 'WRSL');
  if (view.getUint32(4, true) !== 1) throw new Error('unknown slice format version');
  const size = view.getUint32(8, true);
  const axes = new Float32Array(buffer, 12, 6);
  return { size, u: Array.from(axes.slice(0, 3)), v: Array.from(axes.slice(3, 6)), rgba: new Uint8Array(buffer, 36, 4 * size * size) };
}

/** The model as code (POST /api/convert): the JavaScript module's or the GLSL shader's text. */
export async function convert(request, signal) {
  const response = await call('POST', '/api/convert', { json: request, signal });
  return response.text();
}

/** Image slides of a model (POST /api/slides): { key, grid: [lon, lat], size: [w, h], url }. */
export const slides = (request, signal) => json('POST', '/api/slides', { json: request, signal });

/** One picture of the server's (a slide): a JPEG blob. */
export async function picture(path, signal) {
  const response = await call('GET', path, { signal });
  return response.blob();
}
