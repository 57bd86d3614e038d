// Browser tests of accounts, sharing and viewers (issue 12) on the page.
//
// The first tests drive the page against the shared test server (local mode) with the
// accounts answers of docs/API.md played by the test (Playwright routes): the local-mode note
// and the form that turns accounts on, the sign-in form and what it says of a wrong password
// and a rate limit, the CSRF token on every state-changing request, the share dialog, the
// API tokens, and a viewer of each protection (no editor, no request that carries or asks for
// the source, the modes the protection allows, a partial model's meshes following the camera).
//
// The last test is the whole story against a server of its own with real accounts: the first
// account made from the page, a second user, a model shared view-only, the second user in a
// second browser context seeing it drawn with no editor and no byte of its source in any
// response or WebSocket frame, sign out, and a request without the CSRF token refused.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {
  openPage, waitForMesh, setSource, canvasPixels, centreCoverage, freePort, startServer, repoRoot, assert,
} from './harness.mjs';

const MARKER = 'wrmr-secret-marker-7f3a91c2';
/** A model whose source holds the marker in a comment and an unusual line. */
const SECRET_LINE = 'centre = [0.0312577, 0, 0];';
const secretBall = `-- ${MARKER}: no viewer may ever receive this line
-- @param a[1] radius 2..9 = 6  (radius)
my_model(x[3], a[1])
{
  array centre[3];
  ${SECRET_LINE}
  my_model = hfSphere(x, centre, a[1]);
}
`;

/** Routes `pattern` of a context or page to `handler`; a request cut off by the test's end
 * (its page or context closed while the handler fetched) is no failure, any other error is. */
const play = (target, pattern, handler) => target.route(pattern, (route) => Promise.resolve(handler(route)).catch((error) => {
  if (!/has been closed|Target closed|Request context disposed/i.test(error.message)) throw error;
}));

const json = (route, body, status = 200, headers = {}) => route.fulfill({ status, headers: { 'Content-Type': 'application/json', ...headers }, body: JSON.stringify(body) });

/** Plays `/api/auth/me` (and login, setup, logout) for a page: `auth.state` is what me answers. */
async function playAuth(context, state) {
  const auth = { state, logins: [], setups: [], logouts: 0, login: () => ({ status: 401, body: { error: 'wrong user name or password' } }) };
  await play(context, '**/api/auth/me', (route) => json(route, auth.state));
  await play(context, '**/api/auth/login', async (route) => {
    auth.logins.push(route.request().postDataJSON());
    const { status, body, headers } = auth.login(auth.logins.length);
    if (status === 200) auth.state = { mode: 'accounts', user: body.user, csrf: body.csrf };
    await json(route, body, status, headers);
  });
  await play(context, '**/api/auth/setup', async (route) => {
    auth.setups.push(route.request().postDataJSON());
    const { username } = route.request().postDataJSON();
    auth.state = { mode: 'accounts', user: { name: username, admin: true }, csrf: 'csrf-of-setup' };
    await json(route, { user: auth.state.user, csrf: auth.state.csrf });
  });
  await play(context, '**/api/auth/logout', async (route) => {
    auth.logouts += 1;
    auth.state = { mode: 'accounts', user: null };
    await route.fulfill({ status: 204 });
  });
  return auth;
}

/** A context whose `/api/auth/me` answers `state` from the first request on (before the page loads). */
async function pageAs(browser, url, state, options = {}) {
  let auth;
  const page = await openPage(browser, url, {
    ...options,
    async beforeGoto(context) { auth = await playAuth(context, state); },
  });
  return { page, auth };
}

/** Saves `source` on the shared server (local mode) and returns its id. */
async function saveOnServer(url, name, source) {
  const response = await fetch(`${url}/api/models`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ name, source }) });
  assert(response.status === 201 || response.status === 200, `saving ${name}: ${response.status}`);
  return (await response.json()).id;
}

/**
 * Plays the server's side of a viewer of model `id` (whose source only the test knows):
 * the model's answers say role viewer, owner alice and `protection`, without the source; a
 * compile by id is refused (403) as the server refuses it to viewers; the other evaluation
 * requests the page sends by id are answered as the shared server answers them for the
 * source (today's server takes the source there). Every request the page sends is kept
 * in `requests` ({ url, method, body }) to check none carries the source or asks for it.
 */
async function playViewer(context, page, { id, source, protection }) {
  const requests = [];
  context.on('request', (request) => requests.push({ url: request.url(), method: request.method(), body: request.postData() ?? '' }));
  page.on('websocket', (ws) => ws.on('framesent', ({ payload }) => requests.push({ url: ws.url(), method: 'WS', body: String(payload) })));
  const access = { role: 'viewer', owner: 'alice', protection, visibility: 'private' };
  await play(context, `**/api/models/${id}`, async (route) => {
    const response = await route.fetch();
    const { source: _withheld, ...model } = await response.json();
    await json(route, { ...model, ...access });
  });
  await play(context, '**/api/models', async (route) => {
    const response = await route.fetch();
    const { models } = await response.json();
    await json(route, { models: models.map((m) => (m.id === id ? { ...m, ...access } : { ...m, role: 'owner', owner: 'bob', visibility: 'private' })) });
  });
  // Viewers may not compile: the report's diagnostics, parameters and objects tell of the source.
  await play(context, '**/api/compile', (r) => (r.request().postDataJSON()?.model === id
    ? json(r, { error: 'viewers may not compile this model: its diagnostics, parameters and objects would reveal the source' }, 403)
    : r.continue()));
  for (const route of ['mesh', 'slice', 'convert', 'export']) {
    await play(context, `**/api/${route}`, async (r) => {
      const body = r.request().postDataJSON();
      if (body?.model !== id) return r.continue();
      const { model: _id, version: _version, view: _view, ...rest } = body;
      const response = await r.fetch({ postData: JSON.stringify({ ...rest, source }) });
      await r.fulfill({ response });
    });
  }
  return requests;
}

/** The requests (and WebSocket messages sent) that carry any line of the source or ask for it. */
function leaks(requests, source) {
  const lines = source.split('\n').map((l) => l.trim()).filter((l) => l.length > 12);
  return requests.filter((r) => lines.some((l) => r.body.includes(l)) || /"source"\s*:/.test(r.body) || /\/versions\/\d+$/.test(r.url));
}

const viewerState = { mode: 'accounts', user: { name: 'bob', admin: false }, csrf: 'csrf-of-bob' };
const mainModule = (page, what) => page.evaluate(async (w) => {
  const main = await import('/js/main.js');
  return { mode: main.modes.current.name, viewing: main.documents.viewing, role: document.body.dataset.role }[w];
}, what);

export const tests = [
  ['accounts: local mode says so, and the setup form turns accounts on', async ({ browser, url }) => {
    const { page, auth } = await pageAs(browser, url, { mode: 'local', user: { name: 'local', admin: true }, setup: true }, { hash: '#new' });
    await page.locator('#local-note').waitFor();
    const note = await page.locator('#local-note').innerText();
    assert(note.includes('Local mode: you own every model.'), `the note says: ${note}`);
    assert(await page.locator('#act-signin').isHidden(), 'local mode offers to sign in');
    await page.locator('.cm-editor').waitFor();
    await page.locator('#act-setup').click();
    await page.locator('#setup-dialog[open]').waitFor();
    await page.locator('#setup-user').fill('alice');
    await page.locator('#setup-password').fill('a long enough password');
    await page.locator('#setup-password2').fill('another password');
    await page.locator('#setup-submit').click();
    await page.locator('#setup-error', { hasText: 'the two passwords differ' }).waitFor();
    assert(auth.setups.length === 0, 'differing passwords were sent');
    await page.locator('#setup-password2').fill('a long enough password');
    await Promise.all([page.waitForEvent('load'), page.locator('#setup-submit').click()]);
    assert(JSON.stringify(auth.setups) === JSON.stringify([{ username: 'alice', password: 'a long enough password' }]), `setup sent ${JSON.stringify(auth.setups)}`);
    await page.locator('#account-name', { hasText: 'alice' }).waitFor();
    assert(await page.locator('#local-note').isHidden(), 'the local-mode note stays after accounts are on');

    // Signed in by cookie: every state-changing request carries the session's CSRF token.
    const sent = [];
    page.on('request', (r) => { if (!['GET', 'HEAD'].includes(r.method())) sent.push({ url: r.url(), token: r.headers()['x-csrf-token'] }); });
    await page.locator('.cm-editor').waitFor();
    await setSource(page, secretBall);
    await page.locator('#act-save').click();
    await page.locator('#dialog-input').fill('csrf test');
    await page.keyboard.press('Enter');
    await page.locator('#doc-version', { hasText: 'v1' }).waitFor();
    const save = sent.find((r) => r.url.endsWith('/api/models'));
    assert(save?.token === 'csrf-of-setup', `the save sent X-CSRF-Token ${save?.token}`);
    assert(sent.every((r) => r.token === 'csrf-of-setup'), `requests without the token: ${sent.filter((r) => r.token !== 'csrf-of-setup').map((r) => r.url)}`);
    return page;
  }],

  ['accounts: a visitor gets the sign-in form, which says why a sign-in failed', async ({ browser, url }) => {
    const { page, auth } = await pageAs(browser, url, { mode: 'accounts', user: null });
    await page.locator('#signin-dialog[open]').waitFor();
    assert(await page.locator('.editor-pane').isHidden(), 'a visitor sees the editor');
    assert(await page.locator('#act-save').isHidden(), 'a visitor sees Save');
    assert(await page.locator('#visitor-note').isVisible(), 'the visitor note is not shown');
    auth.login = (n) => (n === 1
      ? { status: 401, body: { error: 'wrong user name or password' } }
      : n === 2 ? { status: 429, body: { error: 'too many attempts' }, headers: { 'Retry-After': '30' } }
        : { status: 200, body: { user: { name: 'bob', admin: false }, csrf: 'csrf-of-bob' } });
    await page.locator('#signin-user').fill('bob');
    await page.locator('#signin-password').fill('not the password');
    await page.locator('#signin-submit').click();
    await page.locator('#signin-error', { hasText: 'wrong user name or password' }).waitFor();
    assert((await page.locator('#signin-password').inputValue()) === '', 'the wrong password stays in the form');
    await page.locator('#signin-password').fill('still not it');
    await page.locator('#signin-submit').click();
    await page.locator('#signin-error', { hasText: 'try again in 30 s' }).waitFor();
    await page.locator('#signin-password').fill('the password');
    await Promise.all([page.waitForEvent('load'), page.locator('#signin-submit').click()]);
    assert(auth.logins.at(-1).username === 'bob' && auth.logins.at(-1).password === 'the password', `login sent ${JSON.stringify(auth.logins.at(-1))}`);
    await page.locator('#account-name', { hasText: 'bob' }).waitFor();
    await page.locator('.cm-editor').waitFor();
    assert(await page.locator('#signin-dialog').evaluate((d) => !d.open), 'the sign-in form stays open once signed in');

    // Sign out: the server is told (with the token), and the page is a visitor's again.
    const logout = page.waitForRequest('**/api/auth/logout');
    await page.locator('#act-user').click();
    await Promise.all([page.waitForEvent('load'), page.locator('#act-signout').click()]);
    assert((await logout).headers()['x-csrf-token'] === 'csrf-of-bob', 'sign out sent no CSRF token');
    await page.locator('#signin-dialog[open]').waitFor();
    assert(await page.locator('#user-menu').isHidden(), 'the user menu stays after signing out');
    assert(!(await page.evaluate(() => localStorage.getItem('wrmr.session'))), 'signing out leaves the work in this browser');
    return page;
  }],

  ['accounts: a 401 from any request shows the sign-in form', async ({ browser, url }) => {
    const { page, auth } = await pageAs(browser, url, viewerState, { hash: '#new' });
    await waitForMesh(page, 32);
    auth.state = { mode: 'accounts', user: null }; // the session expired on the server
    await play(page, '**/api/compile', (route) => json(route, { error: 'sign in first' }, 401));
    await setSource(page, secretBall);
    await page.locator('#signin-dialog[open]').waitFor();
    return page;
  }],

  ['accounts: a viewer sees the model drawn, with no editor, and no request carries its source', async ({ browser, url }) => {
    const id = await saveOnServer(url, 'viewed ball', secretBall);
    let requests;
    const page = await openPage(browser, url, {
      hash: `#model=${id}`,
      async beforeGoto(context, p) {
        await playAuth(context, viewerState);
        requests = await playViewer(context, p, { id, source: secretBall, protection: 'shapes' });
      },
    });
    await waitForMesh(page, 96);
    const only = await page.locator('#view-only').innerText();
    assert(only === 'View only: shared by alice (protection: shapes)', `the note says: ${only}`);
    for (const hidden of ['.editor-pane', '#act-save', '#act-save-as', '#act-download-hf']) {
      assert(await page.locator(hidden).isHidden(), `a viewer sees ${hidden}`);
    }
    const coverage = centreCoverage(await canvasPixels(page));
    assert(coverage > 0.1, `the model is not drawn: ${(coverage * 100).toFixed(0)}% of the centre`);
    assert(await page.locator('#params').isHidden(), 'a viewer, refused the compile report, has sliders');
    const meshes = requests.filter((r) => r.url.endsWith('/api/mesh'));
    assert(meshes.length && meshes.every((r) => JSON.parse(r.body).model === id), `mesh requests: ${meshes.map((r) => r.body)}`);
    const leaked = leaks(requests, secretBall);
    assert(!leaked.length, `requests with or for the source: ${leaked.map((r) => `${r.method} ${r.url} ${r.body.slice(0, 80)}`)}`);
    assert(!(await page.evaluate(() => localStorage.getItem('wrmr.session'))).includes(MARKER), 'the kept session holds the source');

    // The client-side modes get the model's compiled code by id too.
    await page.evaluate(async () => (await import('/js/main.js')).modes.setMode('client-mesh'));
    await page.waitForFunction(() => document.body.dataset.busy === 'false' && document.getElementById('st-mesh').dataset.resolution >= 64, null, { timeout: 120_000 });
    const converts = requests.filter((r) => r.url.endsWith('/api/convert'));
    assert(converts.length && converts.every((r) => JSON.parse(r.body).model === id), `convert requests: ${converts.map((r) => r.body)}`);
    assert(!leaks(requests, secretBall).length, 'the client mesh asked for the source');
    return page;
  }],

  ['accounts: a viewer of a pictures-only model is shown server pictures only', async ({ browser, url }) => {
    const id = await saveOnServer(url, 'pictured ball', secretBall);
    let requests;
    const page = await openPage(browser, url, {
      hash: `#model=${id}`,
      async beforeGoto(context, p) {
        await playAuth(context, viewerState);
        requests = await playViewer(context, p, { id, source: secretBall, protection: 'pictures' });
      },
    });
    await page.waitForFunction(() => Number(document.getElementById('pictures').dataset.frames ?? 0) >= 1, null, { timeout: 120_000 });
    assert((await mainModule(page, 'mode')) === 'server-images', `the mode is ${await mainModule(page, 'mode')}`);
    const disabled = await page.locator('#display-modes button').evaluateAll((bs) => bs.filter((b) => b.disabled).map((b) => b.dataset.mode));
    assert(JSON.stringify(disabled.sort()) === JSON.stringify(['client-mesh', 'client-raymarch', 'server-mesh']), `disabled modes: ${disabled}`);
    assert(await page.locator('#act-export').isDisabled(), 'a pictures-only model offers exports');
    assert(!requests.some((r) => /\/api\/(mesh|convert|export)$/.test(r.url)), 'geometry or code was asked for');
    assert(!leaks(requests, secretBall).length, 'a request carried the source');
    assert((await page.evaluate(() => localStorage.getItem('wrmr.override'))) === 'server-mesh', 'the forced mode replaced the pinned choice');
    return page;
  }],

  ['accounts: a viewer of a partial model asks for the part facing the camera as it moves', async ({ browser, url }) => {
    const id = await saveOnServer(url, 'partial ball', secretBall);
    let requests;
    const page = await openPage(browser, url, {
      hash: `#model=${id}`,
      async beforeGoto(context, p) {
        await playAuth(context, viewerState);
        requests = await playViewer(context, p, { id, source: secretBall, protection: 'partial' });
      },
    });
    await waitForMesh(page, 160); // the finest mesh of the first view, asked for once idle
    const views = () => requests.filter((r) => r.url.endsWith('/api/mesh')).map((r) => JSON.parse(r.body).view);
    assert(views().length >= 3 && views().every((v) => v && v.eye.length === 3 && v.target.length === 3 && v.fov > 0 && v.aspect > 0), `mesh views: ${JSON.stringify(views())}`);
    const before = views().length;
    const moved = page.waitForRequest((r) => r.url().endsWith('/api/mesh'), { timeout: 30_000 });
    const box = await page.locator('#viewer canvas').boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 200, box.y + box.height / 2, { steps: 8 });
    await page.mouse.up();
    await moved;
    const after = views();
    assert(after.length > before, 'a camera move asked for no new mesh');
    assert(JSON.stringify(after.at(-1).eye) !== JSON.stringify(after[0].eye), 'the new mesh names the old camera');
    const disabled = await page.locator('#display-modes button').evaluateAll((bs) => bs.filter((b) => b.disabled).map((b) => b.dataset.mode));
    assert(JSON.stringify(disabled.sort()) === JSON.stringify(['client-mesh', 'client-raymarch']), `disabled modes: ${disabled}`);
    return page;
  }],

  ['accounts: the owner shares a model, reads its activity and manages tokens', async ({ browser, url }) => {
    const id = await saveOnServer(url, 'shared ball', secretBall);
    const access = { visibility: 'private', protection: 'shapes', exports: ['obj'], grants: [{ user: 'carol', role: 'editor' }] };
    const puts = [];
    const tokens = [{ id: 4, name: 'ci', created: '2026-12-01T10:00:00.000Z' }];
    const revoked = [];
    const page = await openPage(browser, url, {
      hash: `#model=${id}`,
      async beforeGoto(context) {
        await playAuth(context, { mode: 'accounts', user: { name: 'alice', admin: false }, csrf: 'csrf-of-alice' });
        await play(context, `**/api/models/${id}`, async (route) => {
          if (route.request().method() !== 'GET') return route.continue();
          const model = await (await route.fetch()).json();
          await json(route, { ...model, role: 'owner', owner: 'alice', protection: 'shapes', visibility: 'private' });
        });
        await play(context, `**/api/models/${id}/access`, async (route) => {
          if (route.request().method() === 'GET') return json(route, access);
          puts.push({ body: route.request().postDataJSON(), token: route.request().headers()['x-csrf-token'] });
          return json(route, route.request().postDataJSON());
        });
        await play(context, '**/api/auth/tokens', async (route) => {
          if (route.request().method() === 'GET') return json(route, { tokens });
          tokens.push({ id: 5, name: route.request().postDataJSON().name, created: '2026-12-22T04:00:00.000Z' });
          return json(route, { id: 5, token: 'wrmr_tok_shown_once', name: route.request().postDataJSON().name }, 201);
        });
        await play(context, '**/api/auth/tokens/*', async (route) => {
          revoked.push({ id: route.request().url().split('/').at(-1), method: route.request().method() });
          tokens.splice(tokens.findIndex((t) => String(t.id) === route.request().url().split('/').at(-1)), 1);
          await route.fulfill({ status: 204 });
        });
      },
    });
    await waitForMesh(page, 32);
    assert(await page.locator('.editor-pane').isVisible(), 'the owner has no editor');
    await page.locator('#act-file').click();
    const activity = await page.locator('#act-activity').getAttribute('href');
    assert(activity === `activity.html?model=${id}`, `the activity link is ${activity}`);
    await page.locator('#act-share').click();
    await page.locator('#share-dialog[open]').waitFor();
    assert((await page.locator('#share-grants li[data-user="carol"] select').inputValue()) === 'editor', 'the grant of carol is not shown');
    assert(await page.locator('#share-link').isHidden(), 'a private model shows a link');
    await page.locator('#share-visibility').selectOption('unlisted');
    assert((await page.locator('#share-url').innerText()).endsWith(`/#model=${id}`), 'an unlisted model shows no link');
    await page.locator('#share-protection').selectOption('pictures');
    await page.locator('.exports input[value="stl"]').check();
    await page.locator('#share-user').fill('bob');
    await page.locator('#share-add').click();
    await page.locator('#share-grants li[data-user="carol"] .grant-remove').click();
    await page.locator('#share-save').click();
    await page.locator('#share-dialog').evaluate((d) => new Promise((resolve) => (d.open ? d.addEventListener('close', resolve, { once: true }) : resolve())));
    const expected = { visibility: 'unlisted', protection: 'pictures', exports: ['obj', 'stl'], grants: [{ user: 'bob', role: 'viewer' }] };
    assert(JSON.stringify(puts.map((p) => p.body)) === JSON.stringify([expected]), `PUT ${JSON.stringify(puts.map((p) => p.body))}`);
    assert(puts[0].token === 'csrf-of-alice', 'the PUT sent no CSRF token');

    // API tokens: listed, made (shown once), revoked.
    await page.locator('#act-user').click();
    await page.locator('#act-tokens').click();
    await page.locator('#token-list li[data-token="4"]').waitFor();
    await page.locator('#token-name').fill('my script');
    await page.locator('#token-create').click();
    await page.locator('#token-value', { hasText: 'wrmr_tok_shown_once' }).waitFor();
    await page.locator('#token-list li[data-token="5"]', { hasText: 'my script' }).waitFor();
    await page.locator('#token-list li[data-token="4"] button').click();
    await page.locator('#token-list li[data-token="4"]').waitFor({ state: 'detached' });
    assert(JSON.stringify(revoked) === JSON.stringify([{ id: '4', method: 'DELETE' }]), `revoked ${JSON.stringify(revoked)}`);
    await page.locator('#tokens-close').click();
    assert(await page.locator('#token-value').evaluate((e) => e.textContent === ''), 'the token stays on the page');
    return page;
  }],

  ['accounts end to end: share view-only, the viewer sees it drawn without its source; sign out; CSRF', async ({ browser }) => {
    const work = fs.mkdtempSync(path.join(os.tmpdir(), 'wrmr-accounts-'));
    const data = path.join(work, 'data');
    fs.mkdirSync(data);
    const server = await startServer({ port: await freePort(), data });
    try {
      // Alice turns accounts on from the page (the server is on loopback with no accounts).
      const alice = await openPage(browser, server.url, { hash: '#new' });
      await alice.locator('#act-setup').click();
      await alice.locator('#setup-user').fill('alice');
      await alice.locator('#setup-password').fill('alice has a long password');
      await alice.locator('#setup-password2').fill('alice has a long password');
      await Promise.all([alice.waitForEvent('load'), alice.locator('#setup-submit').click()]);
      await alice.locator('#account-name', { hasText: 'alice' }).waitFor();
      await wrmr(['user', 'add', 'bob', '--password-stdin', '--data', data], 'bob has a long password\n');

      await waitForMesh(alice, 32);
      await setSource(alice, secretBall);
      await alice.locator('#act-save').click();
      await alice.locator('#dialog-input').fill('shared ball');
      await alice.keyboard.press('Enter');
      await alice.locator('#doc-version', { hasText: 'v1' }).waitFor();
      await alice.locator('#act-file').click();
      await alice.locator('#act-share').click();
      await alice.locator('#share-dialog[open]').waitFor();
      await alice.locator('#share-protection').selectOption('shapes');
      await alice.locator('#share-user').fill('bob');
      await alice.locator('#share-role').selectOption('viewer');
      await alice.locator('#share-add').click();
      await alice.locator('#share-save').click();
      await alice.locator('#st-message', { hasText: 'Sharing of “shared ball” saved' }).waitFor();

      // A state-changing request by cookie without the CSRF token is refused.
      const forged = await alice.evaluate(() => fetch('/api/models', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ name: 'forged', source: 'my_model(x[3], a[1]) { my_model = 1; }' }) }).then((r) => r.status));
      assert(forged === 403, `a POST without the CSRF token answered ${forged}`);

      // Bob, in a browser context of his own, every byte he receives recorded.
      const received = [];
      const reads = [];
      const bob = await openPage(browser, server.url, {
        beforeGoto(context, page) {
          context.on('response', (response) => reads.push(response.body().then((body) => received.push({ url: response.url(), body }), () => {})));
          page.on('websocket', (ws) => ws.on('framereceived', ({ payload }) => received.push({ url: ws.url(), body: Buffer.from(payload) })));
        },
      });
      await bob.locator('#signin-dialog[open]').waitFor();
      await bob.locator('#signin-user').fill('bob');
      await bob.locator('#signin-password').fill('bob has a long password');
      await Promise.all([bob.waitForEvent('load'), bob.locator('#signin-submit').click()]);
      await bob.locator('#account-name', { hasText: 'bob' }).waitFor();
      const item = bob.locator('#models li[data-model]', { hasText: 'shared ball' });
      await item.waitFor();
      assert((await item.getAttribute('data-role')) === 'viewer', `bob's role: ${await item.getAttribute('data-role')}`);
      if (!(await bob.locator('.workspace').evaluate((w) => w.classList.contains('library-open')))) await bob.locator('#library-toggle').click();
      const viewed = bob.waitForResponse((r) => r.url().endsWith('/api/mesh') && r.request().postDataJSON()?.model !== undefined && r.request().postDataJSON().resolution >= 96, { timeout: 120_000 });
      await item.locator('.item-main').click();
      await bob.locator('#view-only', { hasText: 'View only: shared by alice (protection: shapes)' }).waitFor();
      await viewed;
      await waitForMesh(bob, 96);
      assert(await bob.locator('.editor-pane').isHidden(), 'the viewer sees the editor');
      const coverage = centreCoverage(await canvasPixels(bob));
      assert(coverage > 0.1, `the viewer's model is not drawn: ${(coverage * 100).toFixed(0)}% of the centre`);
      await Promise.all(reads);
      const leaked = received.filter(({ body }) => body.includes(MARKER) || body.includes(SECRET_LINE));
      assert(!leaked.length, `responses to the viewer with the source: ${leaked.map((r) => r.url)}`);
      assert(received.some((r) => r.url.endsWith('/api/mesh')), 'no mesh was received');

      // Sign out: a visitor again, whom the server no longer knows as bob.
      await bob.locator('#act-user').click();
      await Promise.all([bob.waitForEvent('load'), bob.locator('#act-signout').click()]);
      await bob.locator('#signin-dialog[open]').waitFor();
      const me = await bob.evaluate(() => fetch('/api/auth/me').then((r) => r.json()));
      assert(me.mode === 'accounts' && me.user === null, `after sign out: ${JSON.stringify(me)}`);
      return bob;
    } finally {
      await server.stop();
      fs.rmSync(work, { recursive: true, force: true });
    }
  }],
];

/** Runs the wrmr CLI (WRMR_BIN, else cargo run) with `input` on its stdin; rejects on a failure. */
function wrmr(args, input) {
  const [command, commandArgs] = process.env.WRMR_BIN
    ? [process.env.WRMR_BIN, args]
    : ['cargo', ['run', '--quiet', '-p', 'wrmr', '--', ...args]];
  return new Promise((resolve, reject) => {
    const child = spawn(command, commandArgs, { cwd: repoRoot, stdio: ['pipe', 'pipe', 'pipe'] });
    let output = '';
    child.stdout.on('data', (d) => { output += d; });
    child.stderr.on('data', (d) => { output += d; });
    child.on('exit', (code) => (code === 0 ? resolve(output) : reject(new Error(`wrmr ${args.join(' ')} failed (${code}): ${output}`))));
    child.stdin.end(input);
  });
}
