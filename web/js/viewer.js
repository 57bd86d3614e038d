// The 3-D view: a three.js scene (z up) with orbit controls, lights, axes and the -10..10 box,
// the displayed mesh in one of three looks (smooth, flat-shaded facets with their edges, edges
// only), vertex colours when the mesh has them, and rendering on demand. Display modes that
// draw the model another way add a pass drawn after the scene and may hide the mesh.
import * as THREE from '../vendor/three.module.js';
import { OrbitControls } from '../vendor/OrbitControls.js';
import { DEFAULT_BOUNDS, DEFAULT_COLOUR, DEFAULT_EYE, DEFAULT_FOV } from './facts.js';

const DEFAULT_COLOR = new THREE.Color().setRGB(...DEFAULT_COLOUR.map((c) => c / 255), THREE.SRGBColorSpace);
/** The box models are drawn in unless they say otherwise. */
const defaultBox = () => new THREE.Box3(new THREE.Vector3(...DEFAULT_BOUNDS.slice(0, 3)), new THREE.Vector3(...DEFAULT_BOUNDS.slice(3)));

/** A WebGL renderer, or null where the browser cannot draw WebGL (the rest of the page still works). */
function makeRenderer() {
  try {
    const renderer = new THREE.WebGLRenderer({ antialias: true, alpha: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    renderer.localClippingEnabled = true;
    return renderer;
  } catch {
    return null;
  }
}

export function createViewer(container) {
  const renderer = makeRenderer();
  const canvas = renderer?.domElement ?? document.createElement('canvas');
  container.appendChild(canvas);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(DEFAULT_FOV, 1, 0.05, 500);
  camera.up.set(0, 0, 1);
  camera.position.set(...DEFAULT_EYE);
  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = true;
  controls.dampingFactor = 0.12;

  scene.add(new THREE.HemisphereLight(0xf2f4ff, 0x3a3026, 1.3));
  const key = new THREE.DirectionalLight(0xffffff, 2.0);
  key.position.set(0.6, -0.8, 1.4);
  const rim = new THREE.DirectionalLight(0xc8d8ff, 0.7);
  rim.position.set(-1, 1, 0.4);
  camera.add(key, rim); // the lights turn with the camera, so the side in view is always lit
  scene.add(camera);

  const helpers = new THREE.Group();
  helpers.add(new THREE.AxesHelper(11));
  const box = new THREE.Box3Helper(defaultBox(), 0x808890);
  box.material.transparent = true;
  box.material.opacity = 0.25;
  helpers.add(box);
  scene.add(helpers);

  const clippingPlanes = [];
  const solid = new THREE.MeshStandardMaterial({
    roughness: 0.55, metalness: 0.05, side: THREE.DoubleSide, clippingPlanes,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  });
  const edges = new THREE.MeshBasicMaterial({ wireframe: true, transparent: true, opacity: 0.45, clippingPlanes });
  const modelGroup = new THREE.Group();
  scene.add(modelGroup);

  let look = 'smooth';
  let hasContent = false;
  let bounds = null;
  let frame = 0;
  const passes = [];

  function render() {
    frame = 0;
    if (controls.update()) requestRender(); // still gliding after a drag
    if (!renderer) return;
    renderer.render(scene, camera);
    for (const pass of passes) pass(renderer, camera);
  }
  function requestRender() {
    if (!frame) frame = requestAnimationFrame(render);
  }
  controls.addEventListener('change', requestRender);

  function resize() {
    const { clientWidth: w, clientHeight: h } = container;
    if (!w || !h) return;
    renderer?.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  }
  new ResizeObserver(resize).observe(container);

  function applyLook() {
    const colored = modelGroup.children.some((m) => m.geometry.hasAttribute('color'));
    solid.vertexColors = colored;
    solid.color.copy(colored ? new THREE.Color(0xffffff) : DEFAULT_COLOR);
    solid.flatShading = look !== 'smooth';
    solid.visible = look !== 'wire';
    solid.needsUpdate = true;
    const dark = document.documentElement.dataset.theme !== 'light';
    edges.color.set(look === 'wire' ? (dark ? 0xb8f0c8 : 0x1d5a35) : 0x000000);
    edges.opacity = look === 'wire' ? 0.8 : 0.35;
    for (const mesh of modelGroup.children) mesh.children[0].visible = look !== 'smooth';
    requestRender();
  }

  /** Replaces what is shown by these geometries; each keeps its own colours if it has them. */
  function show(geometries) {
    for (const mesh of modelGroup.children) mesh.geometry.dispose();
    modelGroup.clear();
    for (const geometry of geometries) {
      if (!geometry.hasAttribute('normal')) geometry.computeVertexNormals();
      const mesh = new THREE.Mesh(geometry, solid);
      mesh.add(new THREE.Mesh(geometry, edges));
      modelGroup.add(mesh);
    }
    bounds = new THREE.Box3().setFromObject(modelGroup);
    const first = !hasContent && !bounds.isEmpty();
    hasContent ||= first;
    applyLook();
    if (first) fit();
  }

  /** Frames the shown model (or the -10..10 box when there is none), keeping the view direction. */
  function fit() {
    const target = bounds && !bounds.isEmpty() ? bounds : defaultBox();
    const sphere = target.getBoundingSphere(new THREE.Sphere());
    const direction = camera.position.clone().sub(controls.target).normalize();
    const distance = sphere.radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * (camera.aspect < 1 ? 1.1 / camera.aspect : 1.1);
    controls.target.copy(sphere.center);
    camera.position.copy(sphere.center).addScaledVector(direction, Math.max(distance, 1));
    camera.updateProjectionMatrix();
    controls.update();
    requestRender();
  }

  resize();
  return {
    scene,
    camera,
    controls,
    element: container,
    drawing: renderer !== null,
    get hasContent() { return hasContent; },
    clippingPlanes,
    /** The directional lights, for passes that shade as the scene does. */
    lights: { key, rim },
    requestRender,
    show,
    fit,
    setLook(name) { look = name; applyLook(); },
    setHelpers(visible) { helpers.visible = visible; requestRender(); },
    /** Adds `pass(renderer, camera)`, drawn after the scene at every frame. */
    addPass(pass) { passes.push(pass); requestRender(); },
    setModelVisible(visible) { modelGroup.visible = visible; requestRender(); },
    themeChanged: applyLook,
  };
}

// The mesh's colours are sRGB bytes; three.js lights in linear space.
const SRGB_TO_LINEAR = Float32Array.from({ length: 256 }, (_, i) => new THREE.Color().setRGB(i / 255, 0, 0, THREE.SRGBColorSpace).r);

/** A three.js geometry from a mesh that api.mesh() decoded. */
export function geometryFromMesh(mesh) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(mesh.positions, 3));
  if (mesh.normals) geometry.setAttribute('normal', new THREE.BufferAttribute(mesh.normals, 3));
  if (mesh.colors) {
    const linear = new Float32Array(3 * mesh.vertexCount);
    for (let i = 0; i < mesh.vertexCount; i++) {
      for (let c = 0; c < 3; c++) linear[3 * i + c] = SRGB_TO_LINEAR[mesh.colors[4 * i + c]];
    }
    geometry.setAttribute('color', new THREE.BufferAttribute(linear, 3));
  }
  geometry.setIndex(new THREE.BufferAttribute(mesh.indices, 1));
  return geometry;
}
