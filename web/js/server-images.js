// The server-images display mode, for browsers that cannot draw 3-D (or when chosen): the
// viewer shows pictures the server renders (crates/render) instead of drawing the model. Two
// views: `live`, frames over /api/live for the viewer's own camera (orbit drags still move it:
// drafts while it moves, a full frame once it rests), and `slides`, a matrix of views from
// /api/slides turned by drag, arrows or auto-rotation. Both keep the viewer's camera in step
// (a slide moves the camera to its view), so switching to and from 3-D modes keeps the view.
// Whatever the view, the slides it would show are told to `onSlides` (for the adaptive
// session, which has the server render them ahead) whenever the model or the grid changes.
import * as api from './api.js';
import { createLiveImages } from './live-images.js';
import { createImageSlides } from './image-slides.js';
import { frameShown } from './frames.js';
import { DEFAULT_EYE } from './facts.js';

/** A draft is this fraction of the full frame's size on each side. */
const DRAFT_SCALE = 0.35;
/** The longest side of a full live frame, and of a slide, in pixels. */
const MAX_FRAME = 1024;
const MAX_SLIDE = 480;
/** After the camera has not moved for this long, the full frame is asked for. */
const REST_MS = 180;
/** Slides look from the viewer's default eye distance (render::slides). */
const SLIDE_DISTANCE = Math.hypot(...DEFAULT_EYE);

export function createServerImages({ viewer, status, surface, img, tools, onSlides = () => {} }) {
  const { viewButtons, gridSelect, speedInput, speedOutput, slideTools } = tools;
  let active = false;
  let view = 'live';
  let scene = null; // { source, params, object?, plane? } of the model on show
  let restTimer = 0;
  let frames = 0;

  function shown(what) {
    frames += 1;
    surface.dataset.frames = frames;
    surface.dataset.quality = what;
    if (what === 'draft') surface.dataset.drafts = Number(surface.dataset.drafts ?? 0) + 1;
    frameShown('server-images');
  }

  const live = createLiveImages({
    onFrame(frame) {
      if (!active || view !== 'live') return;
      const previous = img.src;
      img.src = URL.createObjectURL(frame.blob);
      img.decode().catch(() => {}).then(() => {
        if (previous.startsWith('blob:')) URL.revokeObjectURL(previous);
      });
      shown(frame.quality);
      status.showing(`Server picture ${frame.width}×${frame.height} · ${Math.round(frame.ms)} ms`);
    },
  });
  const slides = createImageSlides({
    surface,
    img,
    onShown: () => shown('full'),
    onTurn(azimuth, elevation) {
      // The camera of the slide, so the 3-D modes take over its view.
      const el = (Math.min(Math.max(elevation, -89.9), 89.9) * Math.PI) / 180;
      const az = (azimuth * Math.PI) / 180;
      viewer.controls.target.set(0, 0, 0);
      viewer.camera.position.set(Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)).multiplyScalar(SLIDE_DISTANCE);
      viewer.camera.lookAt(0, 0, 0);
      viewer.controls.update();
    },
  });

  /** The pixels of a frame for the viewer's size: the full one, or a draft's. */
  function frameSize(quality) {
    const { clientWidth: w, clientHeight: h } = viewer.element;
    const scale = Math.min(window.devicePixelRatio || 1, 2, MAX_FRAME / Math.max(w, h, 1)) * (quality === 'draft' ? DRAFT_SCALE : 1);
    return { width: Math.max(16, Math.round(w * scale)), height: Math.max(16, Math.round(h * scale)) };
  }

  function camera(quality) {
    const { camera: c, controls } = viewer;
    return { eye: c.position.toArray(), target: controls.target.toArray(), up: c.up.toArray(), fov: c.fov, ...frameSize(quality) };
  }

  /** The section's plane as the renderer takes it: the side `normal` points to is cut away. */
  function plane() {
    const p = viewer.clippingPlanes[0];
    if (!p) return null;
    return { point: p.normal.clone().multiplyScalar(-p.constant).toArray(), normal: p.normal.clone().negate().toArray() };
  }

  function failed(error) {
    if (error?.name !== 'AbortError') status.message(`pictures: ${error.message}`, 'error');
  }

  // While the live view is on, orbit drags ask for drafts and the rest for a full frame.
  viewer.controls.addEventListener('change', () => {
    if (!active || view !== 'live' || !scene) return;
    live.request(camera('draft'), 'draft').catch(failed);
    clearTimeout(restTimer);
    restTimer = setTimeout(() => live.request(camera('full'), 'full').catch(failed), REST_MS);
  });

  /** The slides of the scene for the viewer's size and the chosen grid: the body of POST /api/slides. */
  function deckRequest() {
    const { clientWidth: w, clientHeight: h } = viewer.element;
    const scale = Math.min(window.devicePixelRatio || 1, 1, MAX_SLIDE / Math.max(w, h, 1));
    const size = [Math.max(16, Math.round(w * scale)), Math.max(16, Math.round(h * scale))];
    return { ...scene, grid: gridSelect.value.split('x').map(Number), size };
  }

  /** The camera's direction from the origin (which slides look at) as a view on the orbit, in degrees. */
  function cameraView() {
    const direction = viewer.camera.position.clone().normalize();
    return {
      azimuth: (Math.atan2(direction.y, direction.x) * 180) / Math.PI,
      elevation: (Math.asin(Math.min(Math.max(direction.z, -1), 1)) * 180) / Math.PI,
    };
  }

  const announceSlides = () => onSlides({ ...deckRequest(), view: cameraView() });

  let slidesAsked = 0; // the newest deck asked for: an older one answered later is dropped

  async function loadSlides(signal) {
    const asked = ++slidesAsked;
    const deck = await api.slides(deckRequest(), signal);
    if (signal?.aborted || !active || view !== 'slides' || asked !== slidesAsked) return;
    await slides.load(deck, cameraView());
    status.showing(`Image slides ${deck.grid[0]}×${deck.grid[1]} · ${deck.size[0]}×${deck.size[1]}`);
  }

  function setView(next) {
    view = next;
    for (const b of viewButtons) b.classList.toggle('on', b.dataset.images === view);
    slideTools.hidden = view !== 'slides';
    surface.classList.toggle('slides', view === 'slides');
    surface.dataset.view = view;
    if (!active || !scene) return;
    if (view === 'slides') loadSlides().catch(failed);
    else {
      slides.clear();
      live.request(camera('full'), 'full').catch(failed);
    }
  }
  for (const b of viewButtons) b.addEventListener('click', () => setView(b.dataset.images));
  gridSelect.addEventListener('change', () => {
    if (!active || !scene) return;
    announceSlides();
    if (view === 'slides') loadSlides().catch(failed);
  });
  speedInput.addEventListener('input', () => {
    const degrees = Number(speedInput.value);
    speedOutput.textContent = `${degrees}°/s`;
    slides.setSpeed(degrees);
  });

  return {
    name: 'server-images',
    label: 'Pictures',
    title: 'Pictures drawn by the server: a live view of your camera, or image slides around the model',
    slices: false,
    activate() {
      active = true;
      surface.hidden = false;
      tools.element.hidden = false;
      viewer.setModelVisible(false);
      setView(view);
    },
    deactivate() {
      active = false;
      surface.hidden = true;
      tools.element.hidden = true;
      clearTimeout(restTimer);
      live.close();
      slides.clear();
      viewer.setModelVisible(true);
    },
    async update({ model, commit, signal }) {
      scene = { ...model, plane: plane() };
      if (commit) announceSlides();
      if (view === 'slides') {
        if (!commit) return; // the slides of a slider being dragged would be stale at once
        await loadSlides(signal);
        return;
      }
      await live.setScene(scene, camera('full'));
    },
  };
}
