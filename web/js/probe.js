// The client probe: what this browser and its link to the server can do, as the profile of
// docs/API.md ("The client profile") that the adaptive engine (crates/adapt) decides from.
// Network figures (latency, bandwidth) and the cheap facts (WebGL, screen, device) are taken
// at every measure(); the GPU and JavaScript benchmarks once per page, since they cost the
// device half a second and do not change while it is open.

// The GPU benchmark frame (GPU_BENCH: size x size pixels, iterations loops of 8 operations
// each), from which the server scales ray-marching frames; the largest download timed; the
// renderer strings of GPUs that run on the CPU.
import { GPU_BENCH, MAX_PROBE_BYTES, SOFTWARE_RENDERERS } from './facts.js';

/** Time the benchmark frames may take, after the first. */
const GPU_BENCH_BUDGET_MS = 150;
/** Operations of one point of the JavaScript benchmark, counted as the model's tape counts. */
const JS_OPS_PER_POINT = 21;
const JS_POINTS = 4096;
const JS_WARM_UP_MS = 40;
const JS_SLICES = 4;
const JS_SLICE_MS = 15;
/** A download is grown until one takes this long, to be long enough to time. */
const TRANSFER_TARGET_MS = 400;
const FIRST_TRANSFER_BYTES = 64 << 10;
/** The whole bandwidth measurement stops growing once this much time has gone. */
const BANDWIDTH_BUDGET_MS = 6000;
const PING_ROUNDS = 5;

const now = () => performance.now();
const median = (values) => [...values].sort((a, b) => a - b)[Math.floor(values.length / 2)];

/**
 * The round trip in ms: the median of a few `ping()`s (a function that resolves when the
 * server answered, e.g. a WebSocket ping), or of small HTTP requests without one.
 */
export async function measureLatency(ping = () => fetch('/api/health', { cache: 'no-store' }).then((r) => r.arrayBuffer())) {
  const times = [];
  for (let i = 0; i < PING_ROUNDS; i++) {
    const started = now();
    await ping();
    times.push(now() - started);
  }
  return median(times);
}

/**
 * Download bandwidth in Mbit/s: timed transfers of random bytes from /api/probe/download,
 * each four times the last until one takes long enough to time (or the cap or the time
 * budget is reached). `latencyMs`, the round trip, is taken off each transfer's time.
 */
export async function measureBandwidth({ latencyMs = 0, maxBytes = MAX_PROBE_BYTES } = {}) {
  const started = now();
  let bytes = FIRST_TRANSFER_BYTES;
  for (;;) {
    const t0 = now();
    const response = await fetch(`/api/probe/download?bytes=${bytes}&nocache=${Math.random()}`, { cache: 'no-store' });
    if (!response.ok) throw new Error(`the bandwidth probe failed: ${response.status}`);
    const received = (await response.arrayBuffer()).byteLength;
    const elapsed = now() - t0;
    const transferMs = Math.max(elapsed - latencyMs, elapsed / 10, 0.05);
    const mbps = (received * 8) / (transferMs * 1000);
    const spent = now() - started;
    // The next transfer would take four times this one: stop when it is long enough now,
    // at the cap, or when the next one would run past the budget.
    if (elapsed >= TRANSFER_TARGET_MS || bytes >= maxBytes || spent + 4 * elapsed > BANDWIDTH_BUDGET_MS) {
      return mbps;
    }
    bytes = Math.min(bytes * 4, maxBytes);
  }
}

const software = (renderer) => SOFTWARE_RENDERERS.some((name) => renderer.toLowerCase().includes(name));

/** WebGL 1/2 availability, the unmasked renderer string and some limits. */
export function webglInfo() {
  const canvas = document.createElement('canvas');
  const gl2 = canvas.getContext('webgl2');
  const gl = gl2 ?? canvas.getContext('webgl');
  if (!gl) return { webgl: 0, renderer: '', vendor: '', limits: null, software: false };
  const debug = gl.getExtension('WEBGL_debug_renderer_info');
  const renderer = debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  const vendor = debug ? gl.getParameter(debug.UNMASKED_VENDOR_WEBGL) : gl.getParameter(gl.VENDOR);
  const limits = {
    max_texture_size: gl.getParameter(gl.MAX_TEXTURE_SIZE),
    max_renderbuffer_size: gl.getParameter(gl.MAX_RENDERBUFFER_SIZE),
    max_fragment_uniform_vectors: gl.getParameter(gl.MAX_FRAGMENT_UNIFORM_VECTORS),
    max_viewport_dims: Array.from(gl.getParameter(gl.MAX_VIEWPORT_DIMS)),
  };
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return { webgl: gl2 ? 2 : 1, renderer: String(renderer), vendor: String(vendor), limits, software: software(String(renderer)) };
}

const VERTEX = 'attribute vec2 p; void main() { gl_Position = vec4(p, 0.0, 1.0); }';

// 8 operations an iteration (mul, add, sin; sub, abs, sqrt, mul, add), as GPU_BENCH says.
const fragment = (iterations) => `precision highp float;
uniform float seed;
void main() {
  float a = gl_FragCoord.x * 0.013 + seed, b = gl_FragCoord.y * 0.017;
  for (int i = 0; i < ${iterations}; i++) {
    a = sin(a * 1.3 + b);
    b = sqrt(abs(b - a)) * 0.7 + a;
  }
  gl_FragColor = vec4(fract(a), fract(b), 0.5, 1.0);
}`;

/**
 * The time in ms of the benchmark frame's work on the GPU: the best of a few frames, each
 * finished by reading a pixel back, less the same for an empty shader (the fixed cost of a
 * frame and the read). `null` without WebGL.
 */
export function gpuBenchmark() {
  const canvas = Object.assign(document.createElement('canvas'), { width: GPU_BENCH.size, height: GPU_BENCH.size });
  const gl = canvas.getContext('webgl2', { antialias: false }) ?? canvas.getContext('webgl', { antialias: false });
  if (!gl) return null;
  try {
    const program = (iterations) => {
      const p = gl.createProgram();
      for (const [type, text] of [[gl.VERTEX_SHADER, VERTEX], [gl.FRAGMENT_SHADER, fragment(iterations)]]) {
        const s = gl.createShader(type);
        gl.shaderSource(s, text);
        gl.compileShader(s);
        gl.attachShader(p, s);
      }
      gl.linkProgram(p);
      if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
      return p;
    };
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
    const pixel = new Uint8Array(4);
    const frame = (p, seed) => {
      gl.useProgram(p);
      const at = gl.getAttribLocation(p, 'p');
      gl.enableVertexAttribArray(at);
      gl.vertexAttribPointer(at, 2, gl.FLOAT, false, 0, 0);
      gl.uniform1f(gl.getUniformLocation(p, 'seed'), seed);
      const started = now();
      gl.drawArrays(gl.TRIANGLES, 0, 3);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      return now() - started;
    };
    // The best of up to three frames after the first (which compiles the shader for the
    // GPU), fewer when they are slow: a software GPU needs no third frame to be told weak.
    const best = (p) => {
      frame(p, 0);
      let fastest = Infinity;
      let spent = 0;
      for (let seed = 1; seed <= 3 && spent < GPU_BENCH_BUDGET_MS; seed++) {
        const ms = frame(p, seed);
        fastest = Math.min(fastest, ms);
        spent += ms;
      }
      return fastest;
    };
    const heavy = best(program(GPU_BENCH.iterations));
    const empty = best(program(0));
    return Math.max(heavy - empty, 0.01);
  } finally {
    gl.getExtension('WEBGL_lose_context')?.loseContext();
  }
}

/** Millions of model-like operations a second in JavaScript, on the page's thread. */
export function jsBenchmark() {
  const xs = new Float32Array(JS_POINTS), ys = new Float32Array(JS_POINTS), zs = new Float32Array(JS_POINTS);
  const out = new Float32Array(JS_POINTS);
  for (let i = 0; i < JS_POINTS; i++) {
    xs[i] = ((i * 0.618034) % 1) * 20 - 10;
    ys[i] = ((i * 0.754878) % 1) * 20 - 10;
    zs[i] = ((i * 0.56984) % 1) * 20 - 10;
  }
  const kernel = () => {
    for (let i = 0; i < JS_POINTS; i++) {
      const x = xs[i], y = ys[i], z = zs[i];
      const r = Math.sqrt(x * x + y * y + z * z);
      const s = Math.sin(x * 0.7) * Math.cos(y * 0.3);
      const u = Math.min(r - 2.5, s + z * 0.5);
      const v = Math.max(u, -(x + y) * 0.25);
      out[i] = v * v - u;
    }
  };
  // Run until the engine has compiled it at its top tier, then take the best of a few
  // slices: another tab or a garbage collection only ever slows one down.
  const run = (ms) => {
    let rounds = 0;
    const started = now();
    while (now() - started < ms) {
      kernel();
      rounds += 1;
    }
    return (rounds * JS_POINTS * JS_OPS_PER_POINT) / ((now() - started) * 1000);
  };
  run(JS_WARM_UP_MS);
  return Math.max(...Array.from({ length: JS_SLICES }, () => run(JS_SLICE_MS)));
}

/** mobile, tablet or desktop, from UA data, touch and the screen's shorter side. */
export function deviceClass() {
  const ua = navigator.userAgent;
  const touch = navigator.maxTouchPoints > 0 || 'ontouchstart' in window;
  const shorter = Math.min(screen.width, screen.height);
  if (/iPad|Tablet/i.test(ua) || (/Android/i.test(ua) && !/Mobile/i.test(ua))) return 'tablet';
  if (navigator.userAgentData?.mobile || /Mobi|iPhone|Android/i.test(ua)) return 'mobile';
  if (touch && shorter < 600) return 'mobile';
  if (touch && shorter < 1024 && !/Windows|Macintosh|X11|Linux x86/i.test(ua)) return 'tablet';
  return 'desktop';
}

function osAndBrowser() {
  const ua = navigator.userAgent;
  const data = navigator.userAgentData;
  const os = data?.platform || (/Windows/.test(ua) ? 'Windows' : /iPhone|iPad|Mac OS/.test(ua) ? (/iPhone|iPad/.test(ua) ? 'iOS' : 'macOS')
    : /Android/.test(ua) ? 'Android' : /Linux/.test(ua) ? 'Linux' : '');
  const brand = data?.brands?.find((b) => !/Not.?A.?Brand|Chromium/i.test(b.brand)) ?? data?.brands?.find((b) => /Chromium/.test(b.brand));
  const match = ua.match(/(Firefox|Edg|OPR|Chrome|Version)\/([\d.]+)/);
  const browser = brand ? `${brand.brand} ${brand.version}`
    : match ? `${{ Edg: 'Edge', OPR: 'Opera', Version: 'Safari' }[match[1]] ?? match[1]} ${match[2].split('.')[0]}` : '';
  return { os, browser };
}

let benchmarks = null;

/** The GPU and JavaScript benchmarks, run once per page. */
function hardwareBenchmarks() {
  benchmarks ??= { gpu_frame_ms: gpuBenchmark(), js_score: jsBenchmark() };
  return benchmarks;
}

/**
 * Measures everything and returns the profile: `{ webgl, renderer, bandwidth_mbps,
 * latency_ms, cores, memory_gb, device, gpu_frame_ms, js_score, screen_width,
 * screen_height, pixel_ratio, os, browser, ... }`, leaving out what the browser does not
 * tell (the server then takes its conservative default). `ping` as for measureLatency.
 */
export async function measure({ ping } = {}) {
  const gl = webglInfo();
  const latency = await measureLatency(ping);
  const bandwidth = await measureBandwidth({ latencyMs: latency });
  const { gpu_frame_ms, js_score } = hardwareBenchmarks();
  const profile = {
    webgl: gl.webgl,
    renderer: gl.renderer,
    gpu_vendor: gl.vendor,
    gpu_limits: gl.limits,
    bandwidth_mbps: bandwidth,
    latency_ms: latency,
    cores: navigator.hardwareConcurrency || undefined,
    memory_gb: navigator.deviceMemory || undefined,
    device: deviceClass(),
    gpu_frame_ms: gpu_frame_ms ?? undefined,
    js_score,
    screen_width: screen.width,
    screen_height: screen.height,
    pixel_ratio: window.devicePixelRatio || 1,
    ...osAndBrowser(),
    connection_type: navigator.connection?.effectiveType,
  };
  return JSON.parse(JSON.stringify(profile)); // without the undefined fields
}
