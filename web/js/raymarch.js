// The client-raymarch display mode: the model's GLSL fragment shader (POST /api/convert, to
// "glsl") traced on a full-screen pass drawn over the viewer's scene in the same canvas, with
// the uniforms the shader reads (docs/CODEGEN.md) taken from the three.js camera, the
// section's clipping plane and the viewer's lights at every frame. The parameters a[] are the
// uniform array u_a, so a slider sets numbers and never compiles a shader; only a new model
// (or object) fetches and compiles a new one.
import * as THREE from '../vendor/three.module.js';
import * as api from './api.js';
import { frameShown } from './frames.js';

const VERTEX = 'in vec3 position;\nvoid main() { gl_Position = vec4(position.xy, 0.0, 1.0); }\n';
const target = new THREE.Vector3();

/** Sets `out` to the direction towards a directional light, as three.js lights the scene:
 * from its target's world position to its own. */
function towards(light, out) {
  return light.getWorldPosition(out).sub(light.target.getWorldPosition(target)).normalize();
}

export function createRaymarch({ viewer, status }) {
  const uniforms = {
    u_inverseViewProjection: { value: new THREE.Matrix4() },
    u_resolution: { value: new THREE.Vector2() },
    u_a: { value: [0] },
    u_planeNormal: { value: new THREE.Vector3(0, 0, 1) },
    u_planeOffset: { value: 0 },
    u_planeEnabled: { value: false },
    u_light: { value: new THREE.Vector3() },
    u_rimLight: { value: new THREE.Vector3() },
    u_lipschitz: { value: 0 },
  };
  const material = new THREE.RawShaderMaterial({
    glslVersion: THREE.GLSL3, vertexShader: VERTEX, fragmentShader: 'out vec4 c;\nvoid main() { c = vec4(0.0); }\n',
    uniforms, transparent: true, premultipliedAlpha: true, depthTest: false, depthWrite: false,
  });
  const quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), material);
  quad.frustumCulled = false;
  const pass = new THREE.Scene().add(quad);
  const screen = new THREE.Camera();
  let active = false;
  let shader = null; // { key } of the model whose shader is loaded
  let frames = 0;

  function draw(renderer, camera) {
    if (!active || !shader) return;
    // A shader this browser's driver refuses is said on the status line, not just the console.
    renderer.debug.onShaderError ??= (gl, program, vertex, fragment) => {
      const log = (gl.getShaderInfoLog(fragment) || gl.getProgramInfoLog(program) || 'no reason given').trim();
      status.message(`ray march: this browser cannot compile the shader: ${log.split('\n')[0]}`, 'error');
    };
    uniforms.u_inverseViewProjection.value.multiplyMatrices(camera.matrixWorld, camera.projectionMatrixInverse);
    renderer.getDrawingBufferSize(uniforms.u_resolution.value);
    // three.js keeps n·p + c >= 0; the shader cuts away dot(normal, p) > offset.
    const plane = viewer.clippingPlanes[0];
    uniforms.u_planeEnabled.value = !!plane;
    if (plane) {
      uniforms.u_planeNormal.value.copy(plane.normal).negate();
      uniforms.u_planeOffset.value = plane.constant;
    }
    towards(viewer.lights.key, uniforms.u_light.value);
    towards(viewer.lights.rim, uniforms.u_rimLight.value);
    const clear = renderer.autoClear;
    renderer.autoClear = false;
    renderer.render(pass, screen);
    renderer.autoClear = clear;
    viewer.element.dataset.frames = ++frames;
    frameShown('client-raymarch');
  }
  viewer.addPass(draw);

  async function load(model, signal) {
    const { params, ...named } = model; // the source, or a viewer's model by id, and the object
    const key = JSON.stringify(named);
    if (shader?.key === key) return;
    status.showing('Converting to GLSL…');
    const text = await api.convert({ ...named, to: 'glsl' }, signal);
    if (signal.aborted) return;
    const slots = Number(/uniform float u_a\[(\d+)\]/.exec(text)?.[1] ?? 1);
    material.fragmentShader = text.replace(/^#version[^\n]*\n/, '');
    material.needsUpdate = true;
    uniforms.u_a.value = new Array(slots).fill(0);
    shader = { key, kb: text.length / 1024 };
    viewer.element.dataset.shaders = Number(viewer.element.dataset.shaders ?? 0) + 1;
  }

  return {
    name: 'client-raymarch',
    label: 'Ray march',
    title: 'Ray-marched on the GPU from the model’s GLSL; sliders only set uniforms',
    slices: false,
    activate() { active = true; viewer.setModelVisible(false); },
    deactivate() { active = false; viewer.setModelVisible(true); },
    async update({ model, signal }) {
      await load(model, signal);
      if (signal.aborted) return;
      status.showing(`Ray-marched · ${shader.kb.toFixed(0)} KB shader`);
      model.params.forEach((v, i) => { if (i < uniforms.u_a.value.length) uniforms.u_a.value[i] = v; });
      viewer.requestRender();
    },
  };
}
