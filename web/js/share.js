// The owner's share dialog (docs/API.md, `GET`/`PUT /api/models/{id}/access`): who may view the
// model (private, unlisted with its link, public), what viewers receive (its protection), the
// export formats viewers may download, and the people it is shared with, each a viewer or an
// editor. The server checks every name and value; its refusal is shown in the dialog.
import * as api from './api.js';

const $ = (id) => document.getElementById(id);

export function createShare({ status, onShared }) {
  const dialog = $('share-dialog');
  const grantsList = $('share-grants');
  const error = $('share-error');
  let model = null; // { id, name } of the model being shared
  let grants = []; // [{ user, role }] as edited

  function say(text) {
    error.textContent = text ?? '';
    error.hidden = !text;
  }

  function showLink() {
    const visibility = $('share-visibility').value;
    $('share-link').hidden = visibility === 'private';
    $('share-url').textContent = `${location.origin}/#model=${model.id}`;
  }

  function renderGrants() {
    grantsList.replaceChildren(...(grants.length ? grants.map((grant, index) => {
      const li = document.createElement('li');
      li.dataset.user = grant.user;
      const name = Object.assign(document.createElement('span'), { className: 'grant-user', textContent: grant.user });
      const role = document.createElement('select');
      role.setAttribute('aria-label', `What ${grant.user} may do`);
      role.append(new Option('can view', 'viewer'), new Option('can edit', 'editor'));
      role.value = grant.role;
      role.addEventListener('change', () => { grants[index] = { ...grant, role: role.value }; });
      const remove = Object.assign(document.createElement('button'), { type: 'button', className: 'grant-remove', textContent: 'Remove', title: `Stop sharing with ${grant.user}` });
      remove.addEventListener('click', () => {
        grants.splice(index, 1);
        renderGrants();
      });
      li.append(name, role, remove);
      return li;
    }) : [Object.assign(document.createElement('li'), { className: 'empty', textContent: 'Not shared with anyone by name.' })]));
  }

  function add() {
    const user = $('share-user').value.trim();
    if (!user) return;
    const role = $('share-role').value;
    const at = grants.findIndex((g) => g.user === user);
    if (at >= 0) grants[at] = { user, role };
    else grants.push({ user, role });
    $('share-user').value = '';
    renderGrants();
  }
  $('share-add').addEventListener('click', add);
  $('share-user').addEventListener('keydown', (event) => {
    if (event.key === 'Enter') {
      event.preventDefault();
      add();
    }
  });
  $('share-visibility').addEventListener('change', showLink);
  $('share-cancel').addEventListener('click', () => dialog.close());

  $('share-form').addEventListener('submit', async (event) => {
    event.preventDefault();
    say(null);
    const access = {
      visibility: $('share-visibility').value,
      protection: $('share-protection').value,
      exports: [...dialog.querySelectorAll('.exports input:checked')].map((box) => box.value),
      grants,
    };
    const save = $('share-save');
    save.disabled = true;
    try {
      await api.putAccess(model.id, access);
      dialog.close();
      status.message(`Sharing of “${model.name}” saved`, 'ok');
      onShared(model.id, access);
    } catch (e) {
      say(e.status === 403 ? 'only the owner may change who the model is shared with' : e.message);
    } finally {
      save.disabled = false;
    }
  });

  return {
    /** Opens the dialog for the saved model `{ id, name }`, filled with its access as it is. */
    async open({ id, name }) {
      let access;
      try {
        access = await api.getAccess(id);
      } catch (e) {
        status.message(`share: ${e.status === 403 ? 'only the owner may share this model' : e.message}`, 'error');
        return;
      }
      model = { id, name };
      $('share-title').textContent = `Share “${name}”`;
      $('share-visibility').value = access.visibility ?? 'private';
      $('share-protection').value = access.protection ?? 'shapes';
      const exports = new Set(access.exports ?? []);
      for (const box of dialog.querySelectorAll('.exports input')) box.checked = exports.has(box.value);
      grants = (access.grants ?? []).map(({ user, role }) => ({ user, role }));
      renderGrants();
      showLink();
      say(null);
      dialog.showModal();
    },
  };
}
