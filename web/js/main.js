// The client's entry point: builds the editor, the viewer and its section, the sliders, the
// display modes, the live pipeline, the documents and the library, the account and the share
// dialog, and wires them to each other and to the page's buttons, menus, keyboard shortcuts,
// theme switch and splitter. A model the caller may only view hides the editor and the save
// controls and is shown in the modes its protection allows.
import * as api from './api.js';
import { createEditor } from './editor.js';
import { createViewer } from './viewer.js';
import { createSection } from './section.js';
import { createParams } from './params.js';
import { createLive } from './live.js';
import { createStatus } from './status.js';
import { createDocuments } from './documents.js';
import { createLibrary } from './library.js';
import { pickFile, download, readMeshFile, fileStem } from './files.js';
import { showProblems } from './problems.js';
import { createModes } from './modes.js';
import { createServerMesh, RESOLUTION } from './server-mesh.js';
import { createClientMesh } from './client-mesh.js';
import { createRaymarch } from './raymarch.js';
import { createServerImages } from './server-images.js';
import { createDelivery } from './delivery.js';
import { modeStarted } from './frames.js';
import { createAccount } from './account.js';
import { createShare } from './share.js';

const $ = (id) => document.getElementById(id);
const DEFAULT_EXAMPLE = 'toy_car.hf';
/** The display modes a viewer of a model of each protection may use (the others: every mode). */
const VIEWER_MODES = { pictures: ['server-images'], partial: ['server-mesh', 'server-images'] };
/** What each protection gives a viewer, for the view-only note's title. */
const PROTECTION = {
  source: 'viewers may read the source',
  shapes: 'meshes, pictures and compiled code, never the source',
  pictures: 'pictures drawn by the server only',
  partial: 'only the part of the model facing the camera',
};

const status = createStatus({ compile: $('st-compile'), mesh: $('st-mesh'), time: $('st-time'), message: $('st-message') });
const viewer = createViewer($('viewer'));
const objectSelect = $('object-select');
const note = $('viewer-note');
let freshParams = true; // the next compile's parameters belong to a newly opened model

const editor = createEditor($('editor'), {
  onChange: () => { documents.edited(); live.edited(); },
  onRun: () => live.rebuild(),
});
const section = createSection(viewer, {
  buttons: [...document.querySelectorAll('[data-axis]')],
  slider: $('section-position'),
  output: $('section-value'),
  flipButton: $('section-flip'),
  onChange: (commit) => live.sectionChanged(commit),
});
const params = createParams({
  panel: $('params'),
  list: $('param-list'),
  resetButton: $('params-reset'),
  foldButton: $('params-fold'),
  onInput: () => live.paramsChanged(false),
  onCommit: () => live.paramsChanged(true),
});

const modes = createModes({
  container: $('display-modes'),
  onSwitch(mode, previous, { forced }) {
    if (!forced) localStorage.setItem('wrmr.mode', mode.name);
    modeStarted(mode.name);
    live.redisplay();
  },
});
const serverImages = createServerImages({
  viewer,
  status,
  surface: $('pictures'),
  img: $('picture'),
  tools: {
    element: $('images-tools'),
    viewButtons: [...document.querySelectorAll('[data-images]')],
    gridSelect: $('slides-grid'),
    speedInput: $('slides-speed'),
    speedOutput: $('slides-speed-value'),
    slideTools: $('slides-tools'),
  },
  onSlides: (request) => delivery.setSlides(request),
});
// Without WebGL only the server's pictures can show the model.
const available = viewer.drawing
  ? [createServerMesh({ viewer, status, partial: () => documents.viewing && documents.current.protection === 'partial' }), createClientMesh({ viewer, status }), createRaymarch({ viewer, status }), serverImages]
  : [serverImages];
for (const mode of available) modes.register(mode);

if (!viewer.drawing) {
  note.hidden = false;
  note.textContent = 'This browser cannot draw WebGL, so the server draws pictures of the model; editing, saving and export work as ever.';
}

function showObjects(objects) {
  const previous = objectSelect.value;
  objectSelect.hidden = objects.length < 2;
  objectSelect.replaceChildren(...objects.map((name) => Object.assign(document.createElement('option'), { value: name, textContent: name })));
  const fallback = objects.find((o) => o.toLowerCase() === 'my_model') ?? objects[0];
  objectSelect.value = objects.includes(previous) ? previous : fallback ?? '';
}

const live = createLive({
  getRef: () => documents.ref(),
  getParams: () => params.values(),
  getObject: () => (objectSelect.hidden ? null : objectSelect.value),
  getMode: () => modes.current,
  section,
  status,
  onCompiled(result) {
    editor.setDiagnostics(result.diagnostics);
    showProblems($('problems'), $('problem-count'), result.diagnostics, editor.jumpTo);
    if (viewer.drawing) {
      note.hidden = result.ok || !viewer.hasContent;
      note.textContent = 'The model does not compile: the view shows the last one that did.';
    }
    if (result.ok) {
      params.setSpecs(result.params ?? [], { fresh: freshParams });
      freshParams = false;
      showObjects(result.objects ?? []);
      delivery.setModel({ ...documents.ref(), object: objectSelect.hidden ? null : objectSelect.value });
    }
  },
  onSlice: (slice) => section.show(slice),
  // A cut face is geometry: not for viewers of pictures-only or partial models.
  maySlice: () => !(documents.viewing && ['pictures', 'partial'].includes(documents.current.protection)),
});

// The mode chosen last time, once the pipeline it hands models to exists; then the engine's.
if (modes.names.includes(localStorage.getItem('wrmr.mode'))) modes.setMode(localStorage.getItem('wrmr.mode'));
modeStarted(modes.current.name);
const delivery = createDelivery({
  modes,
  available,
  menu: $('delivery-menu'),
  reason: $('delivery-reason'),
  interval: 30_000,
});

const account = createAccount({ status, onSignOut: () => documents.forgetSession() });
const share = createShare({ status, onShared: () => library.refresh() });

/** Shows what the caller may do with the open model: a viewer gets no editor and no saving,
 * the modes its protection allows and a note that says whose it is; an owner may share it. */
function showAccess() {
  const doc = documents.current;
  const viewing = documents.viewing;
  document.body.dataset.role = viewing ? 'viewer' : doc.role ?? 'owner';
  const only = $('view-only');
  only.hidden = !viewing;
  if (viewing) {
    only.textContent = `View only: shared by ${doc.owner ?? 'its owner'} (protection: ${doc.protection ?? 'shapes'})`;
    only.title = PROTECTION[doc.protection] ?? '';
  }
  if (available.length > 1) modes.allow(viewing ? VIEWER_MODES[doc.protection] ?? null : null);
  // No exports of a model that gives viewers no geometry; of a `shapes` one, the server
  // refuses a format the owner does not allow and says which it does.
  $('act-export').disabled = viewing && (doc.protection === 'pictures' || doc.protection === 'partial');
  const owner = account.mode === 'accounts' && doc.id !== null && doc.role === 'owner';
  for (const item of document.querySelectorAll('.owner-only')) item.hidden = !owner;
  if (owner) $('act-activity').href = `activity.html?model=${doc.id}`;
  $('visitor-note').hidden = true;
}

const documents = createDocuments({
  editor,
  status,
  onOpened() {
    freshParams = true;
    showAccess();
    library.highlight();
    live.rebuild();
  },
  onStored: () => { showAccess(); library.refresh(); },
});
const library = createLibrary({
  workspace: document.querySelector('.workspace'),
  toggle: $('library-toggle'),
  modelsList: $('models'),
  examplesList: $('examples'),
  documents,
  status,
  account,
});

// ---- buttons and menus ----
$('act-new').addEventListener('click', () => documents.newModel());
$('act-save').addEventListener('click', () => documents.save());
$('act-save-as').addEventListener('click', () => documents.saveAs());
$('act-delete').addEventListener('click', () => documents.remove());
$('act-share').addEventListener('click', () => {
  const { id, name } = documents.current;
  if (id !== null) share.open({ id, name });
});
$('version-restore').addEventListener('click', () => documents.restore(documents.current.id, documents.current.version));
$('version-latest').addEventListener('click', () => documents.openModel(documents.current.id));
$('act-open-hf').addEventListener('click', async () => {
  const file = await pickFile($('file-hf'));
  if (file) documents.openFile(file);
});
$('act-download-hf').addEventListener('click', () => {
  download(new Blob([editor.getSource()], { type: 'text/plain' }), `${fileStem(documents.current.name)}.hf`);
});
$('act-import-mesh').addEventListener('click', async () => {
  const file = await pickFile($('file-mesh'));
  if (!file) return;
  try {
    const geometries = await readMeshFile(file);
    live.stop();
    viewer.show(geometries);
    viewer.fit();
    section.hideFill();
    const triangles = geometries.reduce((n, g) => n + (g.index ? g.index.count : g.attributes.position.count) / 3, 0);
    status.imported(file.name, triangles);
    note.hidden = false;
    note.textContent = `Viewing ${file.name}. Edit the model (or press Ctrl+Enter) to see it again.`;
  } catch (error) {
    status.message(`${file.name}: ${error.message}`, 'error');
  }
});
for (const button of $('export-menu').querySelectorAll('[data-format]')) {
  button.addEventListener('click', async () => {
    const request = { ...documents.ref(), params: params.values(), resolution: Number($('export-resolution').value), format: button.dataset.format };
    if (!objectSelect.hidden) request.object = objectSelect.value;
    status.message(`Exporting ${button.dataset.format.toUpperCase()} at ${request.resolution}…`);
    try {
      const { blob, filename } = await api.exportMesh(request);
      const named = filename.replace(/^model/, fileStem(documents.current.name));
      download(blob, named);
      status.message(`Exported ${named} (${(blob.size / 1024).toFixed(0)} KB)`, 'ok');
    } catch (error) {
      status.message(`export: ${error.message}`, 'error');
    }
  });
}
objectSelect.addEventListener('change', () => live.paramsChanged(true));

for (const menu of document.querySelectorAll('.menu')) {
  const button = menu.querySelector('button');
  button.addEventListener('click', (event) => {
    event.stopPropagation();
    const open = !menu.classList.contains('open');
    for (const m of document.querySelectorAll('.menu.open')) m.classList.remove('open');
    menu.classList.toggle('open', open);
  });
  menu.querySelector('.menu-items').addEventListener('click', (event) => {
    if (event.target.closest('button')) menu.classList.remove('open');
  });
}
document.addEventListener('click', (event) => {
  for (const m of document.querySelectorAll('.menu.open')) if (!m.contains(event.target)) m.classList.remove('open');
});

for (const button of document.querySelectorAll('[data-view]')) {
  button.addEventListener('click', () => {
    for (const b of document.querySelectorAll('[data-view]')) b.classList.toggle('on', b === button);
    viewer.setLook(button.dataset.view);
  });
}
$('toggle-axes').addEventListener('click', (event) => {
  const on = event.currentTarget.classList.toggle('on');
  viewer.setHelpers(on);
});
$('fit-camera').addEventListener('click', () => viewer.fit());

$('theme-toggle').addEventListener('click', () => {
  const theme = document.documentElement.dataset.theme === 'dark' ? 'light' : 'dark';
  document.documentElement.dataset.theme = theme;
  localStorage.setItem('wrmr.theme', theme);
  viewer.themeChanged();
});

document.addEventListener('keydown', (event) => {
  if (event.key === 'Escape') for (const m of document.querySelectorAll('.menu.open')) m.classList.remove('open');
  if ((event.ctrlKey || event.metaKey) && event.key.toLowerCase() === 's') {
    event.preventDefault();
    if (documents.viewing) return;
    if (event.shiftKey) documents.saveAs();
    else documents.save();
  }
});

// ---- the splitter between the editor and the viewer ----
const workspace = document.querySelector('.workspace');
const splitter = $('splitter');
const savedWidth = localStorage.getItem('wrmr.editorWidth');
if (savedWidth) workspace.style.setProperty('--editor-width', savedWidth);
splitter.addEventListener('pointerdown', (event) => {
  splitter.setPointerCapture(event.pointerId);
  splitter.classList.add('dragging');
  const editorPane = document.querySelector('.editor-pane');
  const left = editorPane.getBoundingClientRect().left;
  const move = (e) => {
    const width = Math.min(Math.max(e.clientX - left, 260), workspace.clientWidth - 300);
    workspace.style.setProperty('--editor-width', `${width}px`);
  };
  const up = () => {
    splitter.classList.remove('dragging');
    splitter.removeEventListener('pointermove', move);
    localStorage.setItem('wrmr.editorWidth', workspace.style.getPropertyValue('--editor-width'));
  };
  splitter.addEventListener('pointermove', move);
  splitter.addEventListener('pointerup', up, { once: true });
});

// ---- start: who is calling, the last session, then what a link asks for: #new,
// #example=FILE or #model=ID (asking first if that would drop unsaved changes); with neither,
// an example. A visitor of a server with accounts (not signed in) may only view models: the
// sign-in form, unless a link or the last session names a model to view. ----
async function start() {
  await account.start();
  const [examples] = await Promise.all([library.loadExamples(), library.refresh()]);
  const hash = new URLSearchParams(location.hash.slice(1));
  history.replaceState(null, '', location.pathname); // a reload reopens the session, not the link
  if (!account.mayCompute) {
    const restored = documents.restoreSession({ viewOnly: true });
    if (hash.get('model')) await documents.openModel(hash.get('model'));
    if (!restored && !hash.get('model')) {
      document.body.dataset.role = 'viewer';
      $('visitor-note').hidden = false;
      account.signIn();
    }
    return;
  }
  const restored = documents.restoreSession();
  const linked = examples.find((e) => e.file === hash.get('example'));
  if (hash.has('new')) await documents.newModel();
  else if (hash.get('model')) await documents.openModel(hash.get('model'));
  else if (linked) await documents.openExample(linked);
  else if (!restored) {
    const first = examples.find((e) => e.file === DEFAULT_EXAMPLE) ?? examples[0];
    if (first) await documents.openExample(first);
    else await documents.newModel();
  }
  status.message(`Ready. Edits recompile after a pause; meshes refine from coarse to ${RESOLUTION.fine} and finer.`);
}
start();

// The page's parts, for scripts that import this module (the browser tests).
export { viewer, modes, delivery, documents, account };
