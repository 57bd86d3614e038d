// The activity log page (activity.html): a table of the log's entries (GET /api/activity,
// docs/API.md "Activity log"), newest first, filtered by model, user and day; "Older entries"
// reads the next page. `activity.html?model=ID&user=NAME&since=YYYY-MM-DD` opens with those
// filters. Administrators read everything; a model's owner reads that model's log, so for
// others the page asks for a model. Every value is shown as text: user agents and details come
// from clients and are never read as HTML.

const $ = (id) => document.getElementById(id);
const ACTIONS = {
  login: 'Signed in', login_failed: 'Sign-in failed', logout: 'Signed out', token_created: 'Token created',
  token_revoked: 'Token revoked', create: 'Created', read: 'Read', save: 'Saved', restore: 'Restored',
  delete: 'Deleted', share: 'Shared', export: 'Exported', view: 'Viewed', events_lost: 'Entries lost',
};
const PAGE = 100;

document.documentElement.dataset.theme = localStorage.getItem('wrmr.theme')
  || (matchMedia('(prefers-color-scheme: light)').matches ? 'light' : 'dark');

const filters = { model: $('log-model'), user: $('log-user'), since: $('log-since') };
const modelNames = new Map();
let next = null; // the `before` of the next page, when there is one
let loading = null; // the read in flight, aborted by a newer one

function say(text, kind = '') {
  $('log-status').textContent = text;
  $('log-status').className = `st ${kind}`.trim();
}

/** The filters as the URL and the API take them. */
function filterParams() {
  const params = new URLSearchParams();
  if (filters.model.value) params.set('model', filters.model.value);
  if (filters.user.value.trim()) params.set('user', filters.user.value.trim());
  if (filters.since.value) params.set('since', filters.since.value);
  return params;
}

function cell(row, text, className = '') {
  const td = row.insertCell();
  td.textContent = text;
  if (className) td.className = className;
  return td;
}

function addRow(event) {
  const row = $('log-rows').insertRow();
  row.dataset.id = event.id;
  const time = cell(row, new Date(event.time).toLocaleString(), 'time');
  time.title = event.time;
  time.dataset.time = event.time;
  cell(row, event.user ?? 'anonymous', event.user === null ? 'user anonymous' : 'user');
  cell(row, event.address ?? '', 'address');
  const action = row.insertCell();
  action.className = 'action';
  const label = action.appendChild(document.createElement('span'));
  label.dataset.action = event.action;
  label.textContent = ACTIONS[event.action] ?? event.action;
  const model = cell(row, event.model === null ? '' : (modelNames.get(event.model) ?? `#${event.model}`), 'model');
  if (event.model !== null) model.dataset.model = event.model;
  cell(row, event.version ?? '', 'number');
  cell(row, event.detail ?? '', 'detail');
  cell(row, event.agent, 'agent').title = event.agent;
}

/** Reads a page of entries: the first for the filters (the table emptied), or the next one. */
async function load({ more = false } = {}) {
  loading?.abort();
  const controller = new AbortController();
  loading = controller;
  const params = filterParams();
  params.set('limit', PAGE);
  if (more && next !== null) params.set('before', next);
  document.body.dataset.loaded = 'false';
  say('Reading the log…', 'busy');
  let body;
  try {
    const response = await fetch(`/api/activity?${params}`, { signal: controller.signal, headers: { Accept: 'application/json' } });
    body = await response.json().catch(() => ({}));
    if (!response.ok) throw Object.assign(new Error(body.error ?? `${response.status} ${response.statusText}`), { status: response.status });
  } catch (error) {
    if (error.name === 'AbortError') return;
    if (!more) $('log-rows').replaceChildren();
    $('log-empty').hidden = true;
    $('log-more').hidden = true;
    say(refusal(error), 'error');
    document.body.dataset.loaded = 'error';
    return;
  }
  if (!more) $('log-rows').replaceChildren();
  for (const event of body.events) addRow(event);
  next = body.next ?? null;
  const shown = $('log-rows').rows.length;
  $('log-empty').hidden = shown > 0;
  $('log-more').hidden = next === null;
  say(`${shown.toLocaleString('en')} ${shown === 1 ? 'entry' : 'entries'}${next === null ? '' : ', older ones on request'}`, 'ok');
  document.body.dataset.loaded = 'true';
}

function refusal(error) {
  if (error.status === 403 && !filters.model.value) return 'Only an administrator reads the whole log: choose a model you own.';
  if (error.status === 403) return 'Only the owner of this model reads its log.';
  if (error.status === 404) return 'There is no such model, or you may not see it.';
  if (error.status === undefined) return 'The server cannot be reached.';
  return `The log cannot be read: ${error.message}`;
}

/** The models the caller may see, for the model filter, with `selected` among them. */
async function listModels(selected) {
  try {
    const response = await fetch('/api/models');
    if (response.ok) {
      for (const model of (await response.json()).models) {
        modelNames.set(model.id, model.name);
        filters.model.add(new Option(`${model.name} (#${model.id})`, String(model.id)));
      }
    }
  } catch { /* the filter still takes the model of the URL */ }
  if (selected && !modelNames.has(Number(selected))) filters.model.add(new Option(`#${selected}`, selected));
  filters.model.value = selected ?? '';
}

$('log-filters').addEventListener('submit', (e) => {
  e.preventDefault();
  const params = filterParams();
  history.replaceState(null, '', params.size ? `?${params}` : location.pathname);
  load();
});
filters.model.addEventListener('change', () => $('log-filters').requestSubmit());
$('log-more').addEventListener('click', () => load({ more: true }));
$('theme-toggle').addEventListener('click', () => {
  const theme = document.documentElement.dataset.theme === 'dark' ? 'light' : 'dark';
  document.documentElement.dataset.theme = theme;
  localStorage.setItem('wrmr.theme', theme);
});

const start = new URLSearchParams(location.search);
filters.user.value = start.get('user') ?? '';
filters.since.value = start.get('since') ?? '';
await listModels(start.get('model'));
await load();
