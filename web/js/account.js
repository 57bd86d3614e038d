// Who is using the page (docs/API.md, "Accounts"): asks `/api/auth/me` at start and shows it in
// the top bar. In local mode (no accounts yet) the page works as it always did, with a note
// that says so and, when this page may create the first account (`setup`: the server is on
// loopback), the form that turns accounts on. With accounts: the sign-in form for a visitor
// (who may still view public and unlisted models), the user's menu with the API tokens and
// sign out. The session's CSRF token goes to api.js, which sends it with every
// state-changing request; a 401 from any request shows the sign-in form again. Signing in,
// turning accounts on and signing out reload the page, which then starts as the new caller
// (unsaved work is in the kept session, so it survives the reload).
import * as api from './api.js';

const $ = (id) => document.getElementById(id);

/** What a failed sign-in says: a wrong name or password, a rate limit with its wait, or the server's words. */
export function signInMessage(error) {
  if (error.status === 401) return 'wrong user name or password';
  if (error.status === 429) {
    const wait = error.retryAfter;
    return wait ? `too many attempts: try again in ${wait < 120 ? `${wait} s` : `${Math.ceil(wait / 60)} min`}` : 'too many attempts: try again later';
  }
  return error.message;
}

function showError(element, text) {
  element.textContent = text ?? '';
  element.hidden = !text;
}

/** A <form> in a <dialog>: `submit(values)` runs on submit; its error (a thrown message) is shown in `error`. */
function dialogForm({ dialog, form, error, cancel, submit }) {
  const button = form.querySelector('[type="submit"]');
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    showError(error, null);
    button.disabled = true;
    try {
      await submit();
    } catch (e) {
      showError(error, e.message);
    } finally {
      button.disabled = false;
    }
  });
  cancel.addEventListener('click', () => dialog.close());
  return {
    open() {
      showError(error, null);
      if (!dialog.open) dialog.showModal();
      form.querySelector('input')?.focus();
    },
  };
}

/** `onSignOut()` forgets what this browser keeps of the user's work (before the reload). */
export function createAccount({ status, onSignOut }) {
  let state = { mode: 'local', user: { name: 'local', admin: true }, setup: false };

  /** Reloads the page as the caller it now is (the kept session reopens the model on show). */
  const reload = () => location.reload();

  const signIn = dialogForm({
    dialog: $('signin-dialog'),
    form: $('signin-form'),
    error: $('signin-error'),
    cancel: $('signin-cancel'),
    async submit() {
      try {
        const result = await api.login($('signin-user').value.trim(), $('signin-password').value);
        api.setCsrf(result.csrf);
      } catch (error) {
        $('signin-password').value = '';
        throw new Error(signInMessage(error));
      }
      reload();
    },
  });

  const setup = dialogForm({
    dialog: $('setup-dialog'),
    form: $('setup-form'),
    error: $('setup-error'),
    cancel: $('setup-cancel'),
    async submit() {
      if ($('setup-password').value !== $('setup-password2').value) throw new Error('the two passwords differ');
      const result = await api.setup($('setup-user').value.trim(), $('setup-password').value);
      api.setCsrf(result.csrf);
      reload();
    },
  });

  // ---- API tokens ----
  const tokenList = $('token-list');
  async function listTokens() {
    showError($('tokens-error'), null);
    let tokens;
    try {
      tokens = await api.listTokens();
    } catch (error) {
      showError($('tokens-error'), `tokens: ${error.message}`);
      return;
    }
    tokenList.replaceChildren(...(tokens.length ? tokens.map((t) => {
      const li = document.createElement('li');
      li.dataset.token = t.id;
      const name = Object.assign(document.createElement('span'), { className: 'token-name', textContent: t.name || `token ${t.id}` });
      const day = (iso) => new Date(iso).toLocaleDateString(undefined, { year: 'numeric', month: 'short', day: 'numeric' });
      const dates = [`made ${day(t.created)}`, t.last_used ? `used ${day(t.last_used)}` : 'never used', t.expires ? `expires ${day(t.expires)}` : null];
      const when = Object.assign(document.createElement('span'), { className: 'token-when', textContent: dates.filter(Boolean).join(' · ') });
      const revoke = Object.assign(document.createElement('button'), { className: 'danger', type: 'button', textContent: 'Revoke', title: 'Scripts using this token are refused from now on' });
      revoke.addEventListener('click', async () => {
        try {
          await api.revokeToken(t.id);
          await listTokens();
        } catch (error) {
          showError($('tokens-error'), `revoke: ${error.message}`);
        }
      });
      li.append(name, when, revoke);
      return li;
    }) : [Object.assign(document.createElement('li'), { className: 'empty', textContent: 'No tokens yet.' })]));
  }
  $('token-form').addEventListener('submit', async (event) => {
    event.preventDefault();
    showError($('tokens-error'), null);
    try {
      const made = await api.createToken($('token-name').value.trim() || 'script');
      $('token-value').textContent = made.token;
      $('token-new').hidden = false;
      $('token-name').value = '';
      await listTokens();
    } catch (error) {
      showError($('tokens-error'), `token: ${error.message}`);
    }
  });
  $('tokens-close').addEventListener('click', () => $('tokens-dialog').close());
  $('tokens-dialog').addEventListener('close', () => {
    $('token-new').hidden = true;
    $('token-value').textContent = '';
  });
  $('act-tokens').addEventListener('click', () => {
    $('tokens-dialog').showModal();
    listTokens();
  });

  $('act-signout').addEventListener('click', async () => {
    try {
      await api.logout();
    } catch (error) {
      if (error.status !== 401) { // an expired session is signed out already
        status.message(`sign out: ${error.message}`, 'error');
        return;
      }
    }
    api.setCsrf(null);
    onSignOut();
    reload();
  });
  $('act-signin').addEventListener('click', () => signIn.open());
  $('visitor-signin').addEventListener('click', () => signIn.open());
  $('act-setup').addEventListener('click', () => setup.open());

  // A request answered 401: the session ended (or never began); offer to sign in again.
  api.events.addEventListener('unauthorized', () => {
    if (state.mode === 'accounts') signIn.open();
  });

  function render() {
    const { mode, user } = state;
    const account = mode === 'local' ? 'local' : user ? 'user' : 'anonymous';
    document.body.dataset.account = account;
    $('local-note').hidden = account !== 'local';
    $('act-setup').hidden = !(account === 'local' && state.setup);
    $('act-signin').hidden = account !== 'anonymous';
    $('user-menu').hidden = account !== 'user';
    $('account-name').textContent = user?.name ?? '';
    $('act-user').title = user?.admin ? `Signed in as ${user.name} (administrator)` : `Signed in as ${user?.name ?? ''}`;
    $('models-heading').textContent = account === 'local' ? 'My models' : 'Models';
  }

  return {
    /** Asks the server who this is; a server without accounts (no /api/auth/me) is local mode. */
    async start() {
      try {
        state = await api.me();
      } catch (error) {
        if (error.status !== 404) status.message(`account: ${error.message}`, 'error');
        state = { mode: 'local', user: { name: 'local', admin: true }, setup: false };
      }
      api.setCsrf(state.csrf);
      render();
      return state;
    },
    get mode() { return state.mode; },
    get user() { return state.user; },
    /** Whether the caller may make and compute models of their own (local mode or signed in). */
    get mayCompute() { return state.mode === 'local' || !!state.user; },
    /** The user's name as owners are named, or null in local mode and for visitors. */
    get name() { return state.mode === 'accounts' ? state.user?.name ?? null : null; },
    signIn: () => signIn.open(),
  };
}
