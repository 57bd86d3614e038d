// Browser test of storage through the page: a model saved twice is listed with both versions
// after the server restarts on the same data folder and the page reloads.
import { openPage, waitForMesh, setSource, assert } from './harness.mjs';
import { ball } from './client.test.mjs';

export const tests = [
  ['a save survives a server restart, with its versions', async ({ browser, url, restartServer }) => {
    const page = await openPage(browser, url, { hash: '#new' });
    await waitForMesh(page, 32);
    await setSource(page, ball(3));
    await page.locator('#act-save').click();
    await page.locator('#dialog-input').fill('restart test');
    await page.keyboard.press('Enter');
    await page.locator('#models li[data-model]', { hasText: 'restart test' }).waitFor();
    assert((await page.locator('#doc-version').innerText()) === 'v1', 'the first save is not version 1');
    await setSource(page, ball(5));
    await page.keyboard.press('ControlOrMeta+s');
    await page.locator('#doc-version', { hasText: 'v2' }).waitFor();

    await restartServer();
    await page.evaluate(() => localStorage.clear()); // no draft: what is listed comes from the server
    await page.reload();
    const item = page.locator('#models li[data-model]', { hasText: 'restart test' });
    await item.waitFor();
    assert((await item.locator('.badge').innerText()) === 'v2', `listed as ${await item.locator('.badge').innerText()}`);
    if (!(await page.locator('.workspace').evaluate((w) => w.classList.contains('library-open')))) await page.locator('#library-toggle').click();
    await item.locator('.item-main').click();
    await page.locator('#doc-name', { hasText: 'restart test' }).waitFor();
    const versions = item.locator('.versions li');
    await versions.nth(1).waitFor();
    assert((await versions.count()) === 2, `${await versions.count()} versions listed`);
    const text = await page.locator('.cm-content').innerText();
    assert(text.includes('radius 2..9 = 5'), 'the editor does not hold the latest version');
    // an older version opens too, with the banner that offers to restore it
    if (!(await page.locator('.workspace').evaluate((w) => w.classList.contains('library-open')))) await page.locator('#library-toggle').click();
    await item.locator('.versions li[data-version="1"] .v-open').click();
    await page.locator('#version-banner').waitFor();
    await page.waitForFunction(() => document.querySelector('.cm-content').innerText.includes('radius 2..9 = 3'));
    return page;
  }],
];
