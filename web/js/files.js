// Files on the user's computer: picking one, saving a blob as a download, and reading OBJ and
// STL meshes into three.js geometries (in the browser, with the three.js loaders).
import { OBJLoader } from '../vendor/OBJLoader.js';
import { STLLoader } from '../vendor/STLLoader.js';

/** Lets the user pick a file through a hidden <input type=file>; null when cancelled. */
export function pickFile(input) {
  return new Promise((resolve) => {
    input.value = '';
    input.addEventListener('change', () => resolve(input.files[0] ?? null), { once: true });
    input.addEventListener('cancel', () => resolve(null), { once: true });
    input.click();
  });
}

export function download(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = Object.assign(document.createElement('a'), { href: url, download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** The geometries of an .obj or .stl file. */
export async function readMeshFile(file) {
  const name = file.name.toLowerCase();
  if (name.endsWith('.stl')) return [new STLLoader().parse(await file.arrayBuffer())];
  if (name.endsWith('.obj')) {
    const geometries = [];
    new OBJLoader().parse(await file.text()).traverse((o) => { if (o.isMesh) geometries.push(o.geometry); });
    if (!geometries.length) throw new Error('the file has no faces');
    return geometries;
  }
  throw new Error('only .obj and .stl files can be viewed');
}

/** A file name made of a model name: letters, digits, - and _ kept, the rest as _. */
export const fileStem = (name) => name.trim().replace(/\.hf$/i, '').replace(/[^\w-]+/g, '_') || 'model';
