// The cross-section: its controls (axis, position, which side is kept), the clipping plane it
// puts on the viewer's materials, and the cut face: a quad on the plane textured with the
// server's slice of the model (alpha-tested, so the inside shows with its colours).
import * as THREE from '../vendor/three.module.js';
import { DEFAULT_BOUNDS } from './facts.js';

const AXES = { x: [1, 0, 0], y: [0, 1, 0], z: [0, 0, 1] };
/** Half the side of the cut face, which covers the box models are drawn in. */
const EXTENT = Math.max(...DEFAULT_BOUNDS.map(Math.abs));

/** The in-plane basis the server uses for a slice (docs/API.md, POST /api/slice). */
function basis(normal) {
  const helper = Math.abs(normal.z) > 0.9 ? new THREE.Vector3(1, 0, 0) : new THREE.Vector3(0, 0, 1);
  const u = new THREE.Vector3().crossVectors(helper, normal).normalize();
  const v = new THREE.Vector3().crossVectors(normal, u);
  return { u, v };
}

export function createSection(viewer, { buttons, slider, output, flipButton, onChange }) {
  let axis = '';
  let flipped = false;
  const plane = new THREE.Plane();

  const texture = new THREE.DataTexture(new Uint8Array(4), 1, 1);
  const fill = new THREE.Mesh(
    new THREE.PlaneGeometry(2 * EXTENT, 2 * EXTENT),
    new THREE.MeshBasicMaterial({ map: texture, alphaTest: 0.5, side: THREE.DoubleSide, toneMapped: false }),
  );
  fill.matrixAutoUpdate = false;
  fill.visible = false;
  const outline = new THREE.LineLoop(
    new THREE.BufferGeometry().setFromPoints([[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([a, b]) => new THREE.Vector3(a * EXTENT, b * EXTENT, 0))),
    new THREE.LineBasicMaterial({ color: 0xf0a040, transparent: true, opacity: 0.45 }),
  );
  outline.matrixAutoUpdate = false;
  outline.visible = false;
  viewer.scene.add(fill, outline);

  const normal = () => new THREE.Vector3(...AXES[axis]);
  const position = () => Number(slider.value);

  function place(u, v) {
    const n = normal();
    const matrix = new THREE.Matrix4().makeBasis(u, v, n).setPosition(n.clone().multiplyScalar(position()));
    fill.matrix.copy(matrix);
    outline.matrix.copy(matrix);
  }

  function update() {
    for (const b of buttons) b.classList.toggle('on', b.dataset.axis === axis);
    slider.disabled = flipButton.disabled = !axis;
    output.textContent = position().toFixed(2);
    viewer.clippingPlanes.length = 0;
    outline.visible = !!axis;
    if (axis) {
      const n = normal();
      plane.set(flipped ? n.clone() : n.clone().negate(), flipped ? -position() : position());
      viewer.clippingPlanes.push(plane);
      const { u, v } = basis(n);
      place(u, v);
    } else {
      fill.visible = false;
    }
    viewer.requestRender();
  }

  for (const b of buttons) {
    b.addEventListener('click', () => {
      axis = b.dataset.axis;
      // cut away the half towards the camera, so the cut face looks at the user
      if (axis) flipped = viewer.camera.position.dot(normal()) < position();
      update();
      onChange(true);
    });
  }
  slider.addEventListener('input', () => { update(); onChange(false); });
  slider.addEventListener('change', () => onChange(true));
  flipButton.addEventListener('click', () => { flipped = !flipped; update(); });
  update();

  return {
    get active() { return !!axis; },
    /** The plane as /api/slice wants it, or null when the section is off. */
    request(resolution) {
      if (!axis) return null;
      const n = normal();
      return { point: n.clone().multiplyScalar(position()).toArray(), normal: n.toArray(), extent: EXTENT, resolution };
    },
    /** Shows a slice from api.slice() as the cut face. */
    show(slice) {
      if (!axis) return;
      const { size, rgba } = slice;
      const rows = new Uint8Array(rgba.length);
      const stride = 4 * size;
      for (let r = 0; r < size; r++) rows.set(rgba.subarray(r * stride, (r + 1) * stride), (size - 1 - r) * stride);
      fill.material.map.dispose();
      const map = new THREE.DataTexture(rows, size, size, THREE.RGBAFormat);
      map.colorSpace = THREE.SRGBColorSpace;
      map.magFilter = THREE.LinearFilter;
      map.needsUpdate = true;
      fill.material.map = map;
      fill.material.needsUpdate = true;
      place(new THREE.Vector3(...slice.u), new THREE.Vector3(...slice.v));
      fill.visible = true;
      viewer.requestRender();
    },
    /** Hides the cut face (for a mesh that has no model behind it, e.g. an imported file). */
    hideFill() { fill.visible = false; viewer.requestRender(); },
  };
}
