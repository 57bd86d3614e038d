// The model being edited: its name, whether and as which version it is saved, unsaved changes
// (the title and its dot), the session kept in localStorage so a reload reopens it as it was,
// the banner shown for an old version, and the storage actions: save, save as, delete, open a
// version, restore one. A model the caller may only view (role "viewer") is opened without its
// source: the editor stays empty and every request names the model by id (`ref()`), so no
// request of the page ever asks for the source.
import * as api from './api.js';
import { promptName, confirmAction } from './dialogs.js';

const SESSION_KEY = 'wrmr.session';
const NEW_MODEL = `-- A new model: the solid is where the function is >= 0.
-- @param a[1] radius 1..9 = 6  (radius of the ball)

my_model(x[3], a[1])
{
  array centre[3];
  centre = [0, 0, 0];
  my_model = hfSphere(x, centre, a[1]);
}
`;
const el = (id) => document.getElementById(id);

export function createDocuments({ editor, onOpened, onStored, status }) {
  // id/latest: the saved model, if any; version: the version in the editor (null = not saved);
  // role/owner/protection: the caller's access to a saved model (no role: one's own)
  let doc = { name: 'untitled', id: null, latest: null, version: null };
  let savedSource = '';

  const dirty = () => editor.getSource() !== savedSource;

  function render() {
    el('doc-name').textContent = doc.name;
    const badge = el('doc-version');
    badge.hidden = doc.version === null;
    badge.textContent = doc.version === null ? '' : `v${doc.version}`;
    el('doc-dirty').hidden = !dirty();
    document.title = `${dirty() ? '● ' : ''}${doc.name} — wrmr`;
    const old = doc.id !== null && doc.version !== null && doc.version < doc.latest;
    el('version-banner').hidden = !old;
    if (old) el('version-banner-text').textContent = `Version ${doc.version} of ${doc.latest}: saving or restoring makes it the latest.`;
    el('act-delete').disabled = doc.id === null || (doc.role != null && doc.role !== 'owner');
  }

  const viewing = () => doc.role === 'viewer';

  function keepSession() {
    localStorage.setItem(SESSION_KEY, JSON.stringify({ doc, savedSource, source: editor.getSource() }));
  }

  /** Puts a model into the editor; `saved` is the text that counts as unchanged. */
  function load(next, source, saved = source) {
    doc = next;
    savedSource = saved;
    editor.setSource(source);
    render();
    keepSession();
    onOpened();
  }

  async function discardChanges() {
    return !dirty() || confirmAction('Discard your changes?', `“${doc.name}” has changes that are not saved.`, 'Discard');
  }

  async function stored(result, name) {
    const access = result.id === doc.id ? doc : { role: 'owner' }; // a new model is the caller's
    doc = { ...access, name, id: result.id, latest: result.version, version: result.version };
    savedSource = editor.getSource();
    render();
    keepSession();
    status.message(`Saved “${name}” as version ${result.version}`, 'ok');
    onStored();
  }

  async function saveAs() {
    const name = await promptName('Save as a new model', doc.id === null ? doc.name : `${doc.name} copy`);
    if (!name) return;
    await stored(await api.createModel(name, editor.getSource()), name);
  }

  const guard = (action) => async (...args) => {
    try {
      return await action(...args);
    } catch (error) {
      status.message(error.message, 'error');
      return undefined;
    }
  };

  return {
    get current() { return doc; },
    /** Whether the open model is one the caller may only view (no source, no saving). */
    get viewing() { return viewing(); },
    /** The model as evaluation requests name it: its source, or for a viewer its id and version. */
    ref() {
      if (!viewing()) return { source: editor.getSource() };
      return doc.version !== null && doc.version !== doc.latest ? { model: doc.id, version: doc.version } : { model: doc.id };
    },
    /** Reopens what the last session had open, unsaved changes included; true when there was
     * one. With `viewOnly` (a visitor who is not signed in) only a model being viewed is. */
    restoreSession({ viewOnly = false } = {}) {
      const session = JSON.parse(localStorage.getItem(SESSION_KEY) ?? 'null');
      if (!session || (viewOnly && session.doc.role !== 'viewer')) return false;
      load(session.doc, session.source, session.savedSource);
      return true;
    },
    /** Forgets the session kept in this browser (signing out). */
    forgetSession() { localStorage.removeItem(SESSION_KEY); },
    edited() { render(); keepSession(); },
    newModel: guard(async () => {
      if (!(await discardChanges())) return;
      load({ name: 'untitled', id: null, latest: null, version: null }, NEW_MODEL);
    }),
    openExample: guard(async (example) => {
      if (!(await discardChanges())) return;
      load({ name: example.name, id: null, latest: null, version: null }, example.source);
    }),
    openFile: guard(async (file) => {
      if (!(await discardChanges())) return;
      const name = file.name.replace(/\.hf$/i, '');
      load({ name, id: null, latest: null, version: null }, await file.text());
    }),
    openModel: guard(async (id, version) => {
      if (!(await discardChanges())) return;
      const latest = await api.getModel(id);
      // A server in local mode answers no role: the local user owns every model.
      const access = { role: latest.role ?? 'owner', owner: null, protection: latest.protection ?? null };
      if (access.role === 'viewer') {
        // No source: the view asks for the model by id. The owner's name is in the list (an
        // unlisted model opened by its link is not, and its owner goes unnamed).
        access.owner = (await api.listModels()).find((m) => m.id === latest.id)?.owner ?? null;
        load({ name: latest.name, id: latest.id, latest: latest.version, version: version ?? latest.version, ...access }, '');
        return;
      }
      const shown = version ? await api.getVersion(id, version) : null;
      const m = shown ?? latest;
      load({ name: latest.name, id: latest.id, latest: latest.version, version: m.version, ...access }, m.source);
    }),
    save: guard(async () => {
      if (viewing()) return undefined;
      if (doc.id === null) return saveAs();
      const result = await api.saveModel(doc.id, editor.getSource(), doc.name);
      return stored(result, doc.name);
    }),
    saveAs: guard(async () => (viewing() ? undefined : saveAs())),
    /** Saves version n of a model again as its latest version. */
    restore: guard(async (id, n) => {
      if (doc.id === id && !(await discardChanges())) return;
      const old = await api.getVersion(id, n);
      const result = await api.saveModel(id, old.source);
      if (doc.id === id) {
        doc = { ...doc, latest: result.version, version: result.version };
        savedSource = old.source;
        if (editor.getSource() !== old.source) {
          editor.setSource(old.source);
          onOpened();
        }
        render();
        keepSession();
      }
      status.message(`Restored version ${n} of “${old.name}” as version ${result.version}`, 'ok');
      onStored();
    }),
    remove: guard(async () => {
      if (doc.id === null) return;
      if (!(await confirmAction(`Delete “${doc.name}”?`, 'It leaves your list of models; the text stays in the editor, unsaved.', 'Delete'))) return;
      await api.deleteModel(doc.id);
      status.message(`Deleted “${doc.name}”`);
      doc = { name: doc.name, id: null, latest: null, version: null };
      savedSource = '';
      render();
      keepSession();
      onStored();
    }),
  };
}
