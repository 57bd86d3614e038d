// The library panel: the saved models (each opens its latest version and lists all of them, to
// open or restore), the bundled examples, and the panel's open/closed state. With accounts
// each model shows the caller's role on it, its owner when that is someone else, and who may
// see it; a model the caller only views lists no versions to restore, and an owner's model
// links to its activity log.
import * as api from './api.js';

const OPEN_KEY = 'wrmr.library';

function when(iso) {
  const date = new Date(iso);
  if (Number.isNaN(date.getTime())) return '';
  const seconds = (Date.now() - date.getTime()) / 1000;
  if (seconds < 60) return 'just now';
  if (seconds < 3600) return `${Math.floor(seconds / 60)} min ago`;
  if (seconds < 86400) return `${Math.floor(seconds / 3600)} h ago`;
  return date.toLocaleDateString(undefined, { year: 'numeric', month: 'short', day: 'numeric' });
}

/** What an example is: the first sentence of its header comment, without the file name. */
function summary(example) {
  const header = [];
  for (const line of example.source.split('\n')) {
    const m = /^\s*--\s?(.*)$/.exec(line);
    if (!m || m[1].startsWith('@')) break;
    header.push(m[1].trim());
  }
  const text = header.join(' ').replace(new RegExp(`^${example.file.replace('.', '\\.')}:\\s*`), '');
  const sentence = /^.*?[.!?](\s|$)/.exec(text)?.[0] ?? text;
  const result = (sentence || example.description).trim();
  return result.charAt(0).toUpperCase() + result.slice(1);
}

function node(tag, props = {}, ...children) {
  const element = Object.assign(document.createElement(tag), props);
  element.append(...children);
  return element;
}

/** The badges of a listed model with accounts on: the caller's role, its owner if another, its visibility. */
function badges(m, me) {
  const list = [];
  if (m.role) list.push(node('span', { className: `badge role role-${m.role}`, textContent: m.role, title: { owner: 'Yours', editor: 'You may edit it', viewer: 'You may view it' }[m.role] ?? '' }));
  if (m.owner && m.owner !== me) list.push(node('span', { className: 'badge owner', textContent: `by ${m.owner}` }));
  if (m.visibility) list.push(node('span', { className: `badge visibility visibility-${m.visibility}`, textContent: m.visibility }));
  return list;
}

export function createLibrary({ workspace, toggle, modelsList, examplesList, documents, status, account }) {
  let models = [];
  let examples = [];
  let expanded = null; // the model whose versions are listed
  const versions = new Map(); // model id -> its versions

  function setOpen(open) {
    workspace.classList.toggle('library-open', open);
    toggle.setAttribute('aria-expanded', String(open));
    localStorage.setItem(OPEN_KEY, open ? 'open' : 'closed');
  }
  toggle.addEventListener('click', () => setOpen(!workspace.classList.contains('library-open')));
  const remembered = localStorage.getItem(OPEN_KEY);
  setOpen(remembered ? remembered === 'open' : window.innerWidth >= 1300);

  /** On a narrow screen the panel covers the editor: get it out of the way after a choice. */
  const chosen = () => { if (window.innerWidth < 1300) setOpen(false); };
  const panel = workspace.querySelector('.library');
  document.addEventListener('pointerdown', (event) => {
    if (window.innerWidth < 1300 && !panel.contains(event.target) && !toggle.contains(event.target) && !event.target.closest('dialog')) chosen();
  });

  function renderVersions(model) {
    const doc = documents.current;
    const list = node('ul', { className: 'versions' });
    for (const v of [...(versions.get(model.id) ?? [])].reverse()) {
      const current = doc.id === model.id && doc.version === v.version;
      const open = node('button', {
        className: 'v-open',
        textContent: `v${v.version} · ${when(v.created)} · ${v.bytes} B`,
        title: `Open version ${v.version}`,
        onclick: () => documents.openModel(model.id, v.version).then(chosen),
      });
      const li = node('li', { className: current ? 'current' : '' }, open);
      li.dataset.version = v.version;
      if (v.version !== model.version) {
        li.append(node('button', {
          className: 'v-restore', textContent: 'restore', title: `Save version ${v.version} again as the latest`,
          onclick: () => documents.restore(model.id, v.version),
        }));
      }
      list.append(li);
    }
    return list;
  }

  function renderModels() {
    const doc = documents.current;
    modelsList.replaceChildren();
    if (!models.length) {
      const empty = account.mayCompute ? 'Nothing saved yet: “Save” keeps the model here, with every version.' : 'No public models yet.';
      modelsList.append(node('li', { className: 'empty', textContent: empty }));
    }
    for (const m of models) {
      const main = node('button', {
        className: 'item-main',
        title: `Open the latest version of ${m.name}`,
        onclick: async () => {
          expanded = m.id;
          await documents.openModel(m.id);
          chosen();
        },
      },
      node('span', { className: 'item-name' }, node('span', { textContent: m.name }), node('span', { className: 'badge', textContent: `v${m.version}` })),
      node('span', { className: 'item-sub', textContent: `saved ${when(m.updated)}` }));
      if (account.mode === 'accounts') main.append(node('span', { className: 'item-badges' }, ...badges(m, account.name)));
      const li = node('li', { className: `item${doc.id === m.id ? ' current' : ''}` }, main);
      li.dataset.model = m.id;
      if (m.role) li.dataset.role = m.role;
      if (expanded === m.id) {
        if (m.role !== 'viewer') li.append(renderVersions(m));
        if (account.mode === 'accounts' && m.role === 'owner') {
          li.append(node('a', { className: 'item-link', href: `activity.html?model=${m.id}`, target: '_blank', textContent: 'Activity log', title: `Who opened, saved or exported ${m.name}` }));
        }
      }
      modelsList.append(li);
    }
  }

  function renderExamples() {
    const doc = documents.current;
    examplesList.replaceChildren();
    for (const e of examples) {
      const li = node('li', { className: `item${doc.id === null && doc.name === e.name ? ' current' : ''}` },
        node('button', {
          className: 'item-main',
          title: e.file,
          onclick: () => documents.openExample(e).then(chosen),
        }, node('span', { className: 'item-name', textContent: e.name }), node('span', { className: 'item-sub clamp', textContent: summary(e) })));
      li.dataset.example = e.file;
      examplesList.append(li);
    }
  }

  async function refresh() {
    try {
      models = await api.listModels();
      const doc = documents.current;
      if (doc.id !== null) expanded = doc.id;
      const open = models.find((m) => m.id === expanded);
      if (open && open.role !== 'viewer') versions.set(expanded, await api.listVersions(expanded));
    } catch (error) {
      status.message(`models: ${error.message}`, 'error');
    }
    renderModels();
  }

  return {
    refresh,
    async loadExamples() {
      try {
        examples = await api.listExamples();
      } catch (error) {
        status.message(`examples: ${error.message}`, 'error');
      }
      renderExamples();
      return examples;
    },
    /** Marks the open model, listing its versions (call when the document changes). */
    highlight() { renderExamples(); return refresh(); },
  };
}
