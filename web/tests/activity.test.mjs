// Browser tests of the activity log page (activity.html): against the real server's log in
// local mode (the page shows what GET /api/activity answers), and against answers this test
// serves itself (page.route), to check the filters it sends, the paging, that a hostile user
// agent stays text, and what it says when the log is refused.
import { openPage, assert } from './harness.mjs';

const HOSTILE = '<img src=x onerror="window.pwned = true">';

function event(id, fields = {}) {
  return {
    id, time: `2026-12-0${id}T10:00:00.000Z`, user: 'ann', address: '192.0.2.1', agent: 'Firefox',
    action: 'save', model: null, version: null, detail: null, ...fields,
  };
}

async function createModel(url, name) {
  const response = await fetch(`${url}/api/models`, {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ name, source: '-- a log test\n' }),
  });
  assert(response.status === 201, `creating a model answered ${response.status}`);
  return (await response.json()).id;
}

const rowCount = (page) => page.locator('#log-rows tr').count();

export const tests = [
  ['the activity page shows the real log in local mode', async ({ browser, url }) => {
    await createModel(url, 'log page model');
    const expected = await (await fetch(`${url}/api/activity?limit=100`)).json();
    const page = await openPage(browser, url, { hash: 'activity.html' });
    await page.waitForFunction(() => document.body.dataset.loaded === 'true');
    assert(await rowCount(page) === expected.events.length, `${await rowCount(page)} rows for ${expected.events.length} entries`);
    const status = await page.locator('#log-status').innerText();
    assert(status.startsWith(`${expected.events.length} `), `status: ${status}`);
    assert((await page.locator('#log-model option', { hasText: 'log page model' }).count()) === 1, 'the model is not offered as a filter');
    return page;
  }],

  ['the activity page filters, pages, keeps agents as text and says why it is refused', async ({ browser, url }) => {
    const id = await createModel(url, 'filtered model');
    // The page opens on something else first, so every request of the log page is answered here.
    const page = await openPage(browser, url, { hash: 'api/health' });
    const asked = [];
    await page.route('**/api/activity?**', (route) => {
      const query = new URL(route.request().url()).searchParams;
      asked.push(query.toString());
      if (!query.has('model')) return route.fulfill({ status: 403, json: { error: 'only an administrator reads the whole activity log' } });
      const body = query.get('before') === '2'
        ? { events: [event(1, { action: 'create', model: id, version: 1 })], next: null }
        : { events: [event(3, { model: id, version: 2, agent: HOSTILE, detail: HOSTILE }), event(2, { user: null, action: 'view', model: id })], next: 2 };
      return route.fulfill({ json: body });
    });
    await page.goto(`${url}/activity.html?model=${id}&user=ann`);
    await page.waitForFunction(() => document.body.dataset.loaded === 'true');
    assert(asked[0] === `model=${id}&user=ann&limit=100`, `first request: ${asked[0]}`);
    assert(await page.locator('#log-model').inputValue() === String(id), 'the model of the URL is not selected');
    assert(await page.locator('#log-user').inputValue() === 'ann', 'the user of the URL is not in the filter');
    assert(await rowCount(page) === 2, `${await rowCount(page)} rows on the first page`);
    const first = page.locator('#log-rows tr').first();
    assert(await first.locator('td.agent').innerText() === HOSTILE, 'the user agent is not shown as it was sent');
    assert(await first.locator('td.detail').innerText() === HOSTILE, 'the detail is not shown as it was sent');
    assert(await first.locator('td.model').innerText() === 'filtered model', 'the model is not named');
    assert(await first.locator('td.time').getAttribute('data-time') === '2026-12-03T10:00:00.000Z', 'the time is not kept');
    assert(await page.locator('#log-rows img').count() === 0, 'markup in an entry became HTML');
    assert(await page.evaluate(() => window.pwned) === undefined, 'a script in an entry ran');
    assert(await page.locator('#log-rows tr').nth(1).locator('td.user').innerText() === 'anonymous', 'an anonymous visitor is not said so');

    await page.locator('#log-more').click();
    await page.waitForFunction(() => document.querySelectorAll('#log-rows tr').length === 3);
    assert(asked[1] === `model=${id}&user=ann&limit=100&before=2`, `second request: ${asked[1]}`);
    await page.waitForFunction(() => document.getElementById('log-more').hidden);

    await page.locator('#log-user').fill('');
    await page.locator('#log-since').fill('2026-12-01');
    await page.locator('#log-model').selectOption('');
    await page.waitForFunction(() => document.body.dataset.loaded === 'error');
    assert(asked[2] === 'since=2026-12-01&limit=100', `third request: ${asked[2]}`);
    assert(await rowCount(page) === 0, 'the rows of another filter are still shown');
    const status = await page.locator('#log-status').innerText();
    assert(status.includes('Only an administrator reads the whole log'), `status: ${status}`);
    assert(new URL(page.url()).search === '?since=2026-12-01', `the address is ${page.url()}`);
    return page;
  }],
];
