// Browser test of the image slider (web/js/slides.js) against the real server: a two-coloured
// ball shows its red side from longitude 0 and its blue side half way round; the arrow keys,
// a drag and the speed control turn it; only the views near the one in sight are fetched.
import { assert } from './harness.mjs';

/** Red for x > 0, blue for x < 0. */
const TWO_COLOURS = 'm(x[3], a[1], s[3]) { if (x[1] > 0) then s = [1, 0, 0]; else s = [0, 0, 1]; endif; m = 30 - x[1]*x[1] - x[2]*x[2] - x[3]*x[3]; }';

/** The colour in the middle of the slide in sight, once `view` is the one shown. */
async function centre(page, lon) {
  await page.waitForFunction((l) => window.slider.image.dataset.slide?.startsWith(`${l},`) && window.slider.image.complete, lon);
  return page.evaluate(() => {
    const { image } = window.slider;
    const canvas = document.createElement('canvas');
    [canvas.width, canvas.height] = [image.naturalWidth, image.naturalHeight];
    const g = canvas.getContext('2d');
    g.drawImage(image, 0, 0);
    return [...g.getImageData(canvas.width >> 1, canvas.height >> 1, 1, 1).data.slice(0, 3)];
  });
}

export const tests = [
  ['the slider turns a model by keys, drag and speed, fetching only what is near', async ({ browser, url }) => {
    const context = await browser.newContext({ viewport: { width: 800, height: 600 } });
    const page = await context.newPage();
    page.errors = [];
    page.on('pageerror', (error) => page.errors.push(error.message));
    await page.goto(`${url}/api/health`); // any page of the server's origin
    await page.evaluate(async (source) => {
      const { createSlides } = await import('/js/slides.js');
      document.body.innerHTML = '';
      window.slider = createSlides(document.body);
      await window.slider.show({ source, grid: [22, 22], size: [96, 72] });
    }, TWO_COLOURS);
    let [r, , b] = await centre(page, 0);
    assert(r > 100 && b < 60, `longitude 0 shows the red side: ${[r, b]}`);

    await page.locator('.slides').focus();
    for (let i = 0; i < 11; i++) await page.keyboard.press('ArrowRight');
    [r, , b] = await centre(page, 11);
    assert(b > 100 && r < 60, `half way round shows the blue side: ${[r, b]}`);
    await page.keyboard.press('ArrowUp');
    const up = await page.evaluate(() => window.slider.view);
    assert(up.lon === 11 && up.lat === 12, `ArrowUp raises the view: ${JSON.stringify(up)}`);

    // Dragging left by five steps turns on five views of longitude.
    const box = await page.locator('.slides img').boundingBox();
    await page.mouse.move(box.x + 60, box.y + 30);
    await page.mouse.down();
    await page.mouse.move(box.x + 60 - 5 * 12 - 3, box.y + 30, { steps: 6 });
    await page.mouse.up();
    const dragged = await page.evaluate(() => window.slider.view);
    assert(dragged.lon === 16, `a drag turns the view: ${JSON.stringify(dragged)}`);

    // The speed control turns it by itself; 0 stops it.
    await page.locator('.slides-speed').fill('20');
    await page.waitForFunction(() => window.slider.view.lon !== 16, null, { timeout: 10_000 });
    await page.evaluate(() => window.slider.setSpeed(0));
    const stopped = await page.evaluate(() => window.slider.view.lon);
    await page.waitForTimeout(500);
    assert((await page.evaluate(() => window.slider.view.lon)) === stopped, 'speed 0 stops the turning');

    const { fetched, buffered } = await page.evaluate(() => ({ fetched: window.slider.fetched, buffered: window.slider.buffered }));
    assert(buffered <= 24, `${buffered} slides buffered`);
    assert(fetched < 22 * 22 / 2, `${fetched} of ${22 * 22} slides fetched`);
    return page;
  }],
];
