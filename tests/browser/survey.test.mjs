// The survey page, driven as the person walking the grid would: capture points through the
// form while the tag's readings arrive, retry a failed capture, and fall back to manual entry
// and CSV import; every result is checked through the API.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { createLabSite, eventually, launchBrowser, screenshot, startServer } from './helpers.mjs';

const EPC = 'E28011606000020A1B2C3D4E';
const FINGERPRINT_AT_POINT = { A: -52, B: -67, C: -61 };

let server;
let browser;

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

/** Posts one reading per reader for the tag every 100 ms until `stop()` returns true. */
async function feedReadings(siteId, rssi, stop, { timeoutMs = 15_000 } = {}) {
  const deadline = Date.now() + timeoutMs;
  let posted = 0;
  while (!(await stop())) {
    if (Date.now() > deadline) throw new Error(`capture did not finish within ${timeoutMs} ms`);
    const readings = Object.entries(rssi).map(([reader, rssiDbm]) => ({ epc: EPC, reader, rssi_dbm: rssiDbm }));
    await server.api.post(`/api/v1/sites/${siteId}/readings`, { readings });
    posted += readings.length;
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
  return posted;
}

const panelStatus = (page) => page.locator('#capture-panel').getAttribute('data-status');

test('a site and its readers are created through the form', { timeout: 30_000 }, async () => {
  const { page } = browser;
  await page.goto(`${server.url}/survey`);
  // With no site yet the page opens the form for one.
  await eventually(async () => (await page.locator('#new-site').getAttribute('open')) !== null, { what: 'site form open' });
  assert.match(await page.locator('#site-summary').textContent(), /No site yet/);
  await page.getByLabel('Name', { exact: true }).first().fill('Hall');
  await page.getByLabel('Width (m)').fill('6');
  await page.getByLabel('Length (m)').fill('3.2');
  await page.getByRole('button', { name: 'Create site' }).click();
  await eventually(async () => /Created site “Hall”/.test(await page.locator('#site-message').textContent()), { what: 'site created' });
  const sites = await server.api.get('/api/v1/sites');
  const hall = sites.find((site) => site.name === 'Hall');
  assert.equal(hall.width_m, 6);
  assert.equal(hall.length_m, 3.2);
  assert.equal(await page.locator('#site-select').inputValue(), String(hall.id));
  // The address now names the site, so a reload or a shared link opens it.
  assert.equal(new URL(page.url()).searchParams.get('site'), String(hall.id));

  // Focus moved to the reader form; add one reader.
  assert.equal(await page.evaluate(() => document.activeElement.id), 'reader-name');
  await page.keyboard.type('R1');
  await page.locator('#reader-x').fill('0');
  await page.locator('#reader-y').fill('3.2');
  await page.getByRole('button', { name: 'Add reader' }).click();
  await eventually(async () => (await page.locator('#survey-plan .reader').count()) === 1, { what: 'reader drawn' });
  const readers = await server.api.get(`/api/v1/sites/${hall.id}/readers`);
  assert.deepEqual(readers.map((r) => [r.name, r.x, r.y, r.z]), [['R1', 0, 3.2, 1]]);

  // A duplicate name is refused and the server's explanation is shown.
  await page.locator('#reader-name').fill('R1');
  await page.locator('#reader-x').fill('1');
  await page.locator('#reader-y').fill('1');
  await page.getByRole('button', { name: 'Add reader' }).click();
  await eventually(async () => (await page.locator('#site-message').getAttribute('class')).includes('error'), { what: 'duplicate refused' });
  assert.notEqual((await page.locator('#site-message').textContent()).trim(), '');
  // 6 m x 3.2 m at 0.4 m: 14 x 7 grid nodes inside the walls.
  assert.equal(await page.locator('.survey-point').count(), 98);
  assert.deepEqual(browser.errors, []);
});

test('a survey point captured through the form becomes a fingerprint', { timeout: 60_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Survey lab' });
  const { page } = browser;
  await page.goto(`${server.url}/survey?site=${site.id}`);
  await page.locator('.survey-point').first().waitFor();

  // 4.8 m x 2.4 m with a 0.4 m cell: 11 x 5 grid nodes inside the walls.
  assert.equal(await page.locator('.survey-point').count(), 55);
  assert.equal(await page.locator('#survey-plan .reader').count(), 3);
  assert.match(await page.locator('#grid-summary').textContent(), /0 of 55 points done/);

  // Choosing a point without an EPC explains what is missing instead of recording.
  await page.locator('[data-focus-key="0.400,0.400"]').click();
  assert.match(await page.locator('#capture-error').textContent(), /EPC/);

  await page.getByLabel('Survey tag EPC').fill(EPC);
  await page.getByLabel('Capture time (ms)').fill('1500');
  await page.getByLabel('Capture time (ms)').dispatchEvent('change');
  await page.locator('[data-focus-key="0.800,0.400"]').click();
  await eventually(async () => (await panelStatus(page)) === 'recording', { what: 'recording state' });
  assert.equal(await page.locator('[data-focus-key="0.800,0.400"]').getAttribute('data-status'), 'recording');
  await screenshot(page, 'survey-recording');

  const posted = await feedReadings(site.id, FINGERPRINT_AT_POINT, async () => (await panelStatus(page)) !== 'recording');
  assert.ok(posted > 0);
  assert.equal(await panelStatus(page), 'done', await page.locator('#capture-error').textContent());
  assert.match(await page.locator('#capture-status').textContent(), /Done at x 0.8 m, y 0.4 m/);
  // The averaged fingerprint is shown: each reader's mean is the constant value it was fed.
  assert.equal(await page.locator('#capture-result td[data-reader="A"]').textContent(), '-52.0 dBm');
  await eventually(
    async () => (await page.locator('[data-focus-key="0.800,0.400"]').getAttribute('data-status')) === 'done',
    { what: 'point marked done' },
  );
  assert.match(await page.locator('#grid-summary').textContent(), /1 of 55 points done/);

  const fingerprints = await server.api.get(`/api/v1/sites/${site.id}/fingerprints?survey=default`);
  assert.equal(fingerprints.length, 1);
  const [fingerprint] = fingerprints;
  assert.equal(fingerprint.x, 0.8);
  assert.equal(fingerprint.y, 0.4);
  for (const [reader, value] of Object.entries(FINGERPRINT_AT_POINT)) {
    assert.ok(Math.abs(fingerprint.rssi[reader] - value) < 1e-9, `reader ${reader}: ${fingerprint.rssi[reader]}`);
  }
  await screenshot(page, 'survey-captured');
  assert.deepEqual(browser.errors, []);
});

test('a capture that hears nothing fails and can be retried from the keyboard', { timeout: 60_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Retry lab' });
  const { page } = browser;
  await page.goto(`${server.url}/survey?site=${site.id}`);
  await page.locator('.survey-point').first().waitFor();
  await page.getByLabel('Survey tag EPC').fill(EPC);
  await page.getByLabel('Capture time (ms)').fill('500');

  // Keyboard only: the first point takes the focus, arrows move, Enter captures.
  await page.locator('.survey-point[tabindex="0"]').focus();
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowUp');
  const focused = await page.evaluate(() => document.activeElement.getAttribute('data-focus-key'));
  assert.equal(focused, '0.800,0.800');
  await page.keyboard.press('Enter');

  await eventually(async () => (await panelStatus(page)) === 'failed', { timeoutMs: 15_000, what: 'failed capture' });
  assert.notEqual((await page.locator('#capture-error').textContent()).trim(), '');
  assert.equal(await page.locator('#capture-retry').isVisible(), true);
  assert.equal(await page.locator('[data-focus-key="0.800,0.800"]').getAttribute('data-status'), 'failed');
  await screenshot(page, 'survey-failed');

  await page.locator('#capture-retry').focus();
  await page.keyboard.press('Enter');
  await eventually(async () => (await panelStatus(page)) === 'recording', { what: 'recording again' });
  await feedReadings(site.id, FINGERPRINT_AT_POINT, async () => (await panelStatus(page)) !== 'recording');
  assert.equal(await panelStatus(page), 'done', await page.locator('#capture-error').textContent());

  const fingerprints = await server.api.get(`/api/v1/sites/${site.id}/fingerprints`);
  assert.deepEqual(
    fingerprints.map((fp) => [fp.x, fp.y]),
    [[0.8, 0.8]],
  );
  assert.deepEqual(browser.errors, []);
});

test('manual entry and CSV import add fingerprints; the maps show them', { timeout: 60_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Fallback lab' });
  const { page } = browser;
  await page.goto(`${server.url}/survey?site=${site.id}`);
  await page.locator('.survey-point').first().waitFor();

  await page.locator('#manual-box summary').click();
  await page.locator('#manual-x').fill('1.2');
  await page.locator('#manual-y').fill('0.4');
  await page.locator('#manual-rssi input[data-reader="A"]').fill('-48');
  await page.locator('#manual-rssi input[data-reader="B"]').fill('-70');
  // Reader C left empty: not heard.
  await page.getByRole('button', { name: 'Save fingerprint' }).click();
  await eventually(async () => /Saved/.test(await page.locator('#manual-message').textContent()), { what: 'manual save' });

  // An invalid CSV is refused whole, and the server's explanation is shown.
  await page.locator('#import-box summary').click();
  await page.locator('#import-text').fill('x,y,z,survey,A,B,C\n2.0,0.4,0,default,-50,-60,-70\n2.4,0.4,0,default,-50,999,-70\n');
  await page.getByRole('button', { name: 'Import', exact: true }).click();
  await eventually(async () => (await page.locator('#import-message').getAttribute('class')).includes('error'), { what: 'import refused' });
  assert.notEqual((await page.locator('#import-message').textContent()).trim(), '');
  assert.equal((await server.api.get(`/api/v1/sites/${site.id}/fingerprints`)).length, 1);

  await page.locator('#import-text').fill('x,y,z,survey,A,B,C\n2.0,0.4,0,default,-55,-62,-71\n2.4,0.8,0,default,-58,-60,\n3.2,1.2,0,default,-66,-52,-58\n');
  await page.getByRole('button', { name: 'Import', exact: true }).click();
  await eventually(async () => /Imported 3 fingerprints/.test(await page.locator('#import-message').textContent()), { what: 'import' });

  const fingerprints = await server.api.get(`/api/v1/sites/${site.id}/fingerprints`);
  assert.equal(fingerprints.length, 4);
  const manual = fingerprints.find((fp) => fp.x === 1.2 && fp.y === 0.4);
  assert.equal(manual.rssi.A, -48);
  assert.equal(manual.rssi.C ?? null, null);

  await eventually(async () => (await page.locator('.survey-point[data-status="done"]').count()) === 4, { what: 'four points done' });
  // The heatmap has a cell per fingerprint; reader C did not hear the manual point nor (2.4, 0.8).
  await page.getByLabel('Reader', { exact: true }).selectOption('C');
  await eventually(async () => (await page.locator('#heat-plan .heat-cell').count()) === 4, { what: 'heat cells' });
  assert.equal(await page.locator('#heat-plan .heat-cell.unheard').count(), 2);
  // The leave-one-out evaluation is drawn for every fingerprint, and delta is shown.
  await eventually(async () => (await page.locator('#eval-plan .error').count()) === 4, { what: 'error map' });
  assert.match(await page.locator('#eval-stats').textContent(), /RMSE\s*\d+\.\d\d m/);
  assert.match(await page.locator('[data-stat="Delta (RoS size)"]').textContent(), /\d+\.\d\d m/);
  await screenshot(page, 'survey-maps');
  assert.deepEqual(browser.errors, []);
});

test('the survey page fits a phone screen', { timeout: 30_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Phone lab' });
  const page = await browser.context.newPage();
  try {
    await page.setViewportSize({ width: 390, height: 844 });
    await page.goto(`${server.url}/survey?site=${site.id}`);
    await page.locator('.survey-point').first().waitFor();
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - document.documentElement.clientWidth);
    assert.ok(overflow <= 0, `page scrolls sideways by ${overflow} px`);
    // Each grid point is a touch target at least 24 px wide (WCAG 2.2 target size minimum).
    const box = await page.locator('.survey-point .hit').first().boundingBox();
    assert.ok(box.width >= 24, `grid point target is ${box.width} px wide`);
    await screenshot(page, 'survey-phone');
  } finally {
    await page.close();
  }
  assert.deepEqual(browser.errors, []);
});

test('the page opens on a survey that exists, draws the worst lines only, and tunes the site', { timeout: 60_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Named surveys' });
  // Twelve points in two surveys named as the demo names them; none is called "default".
  const rows = [];
  for (let i = 0; i < 6; i += 1) {
    for (let j = 0; j < 2; j += 1) {
      const [x, y] = [0.4 + 0.8 * i, 0.4 + 1.2 * j];
      const rssi = {
        A: -40 - 9 * Math.hypot(x, y),
        B: -40 - 9 * Math.hypot(x - 4.8, y),
        // C hears only the near half, so the default penalty leaves points unlocated.
        ...(x <= 2.4 ? { C: -40 - 9 * Math.hypot(x - 2.4, y - 2.4) } : {}),
      };
      rows.push({ x, y, rssi, survey: i < 4 ? 'north' : 'south' });
    }
  }
  await server.api.post(`/api/v1/sites/${site.id}/fingerprints/import`, rows);
  const page = await browser.context.newPage();
  try {
    await page.evaluate(() => localStorage.clear()).catch(() => {});
    await page.goto(`${server.url}/survey?site=${site.id}`);
    await eventually(async () => (await page.locator('#survey-name').inputValue()) === 'north', { what: 'the largest survey selected' });
    await eventually(async () => /8 of \d+ points done in survey “north”/.test(await page.locator('#grid-summary').textContent()), { what: 'grid summary' });
    await eventually(async () => (await page.locator('#heat-plan .heat-cell').count()) === 8, { what: 'heat map of the selected survey' });
    await eventually(async () => (await page.locator('#eval-plan .error').count()) > 5, { what: 'error map' });
    const always = await page.locator('#eval-plan .error-line:not(.on-hover)').count();
    assert.equal(always, 5, 'only the five worst points keep a line');

    await page.getByRole('button', { name: 'Tune matching' }).click();
    await eventually(async () => /Mean error \d+\.\d\d m → \d+\.\d\d m/.test(await page.locator('#tune-message').textContent()), { what: 'tune result', timeoutMs: 20_000 });
    const tuned = await server.api.get(`/api/v1/sites/${site.id}`);
    assert.match(await page.locator('#tune-message').textContent(), new RegExp(`k = ${tuned.k}`));
    await screenshot(page, 'survey-tuned');
  } finally {
    await page.close();
  }
  assert.deepEqual(browser.errors, []);
});

test('a GeoJSON floor plan is imported from a file and drawn under the survey; a bad one says why', { timeout: 30_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Plan import lab' });
  const page = await browser.context.newPage();
  try {
    await page.goto(`${server.url}/survey?site=${site.id}`);
    await page.locator('.survey-point').first().waitFor();
    assert.equal(await page.locator('#floorplan-count').textContent(), 'none');
    await page.locator('#floorplan-box > summary').click();
    const file = (name, plan) => ({ name, mimeType: 'application/geo+json', buffer: Buffer.from(typeof plan === 'string' ? plan : JSON.stringify(plan)) });
    const plan = {
      type: 'FeatureCollection',
      features: [
        { type: 'Feature', properties: { name: 'studio' }, geometry: { type: 'Polygon', coordinates: [[[0, 0], [2.4, 0], [2.4, 2.4], [0, 2.4], [0, 0]]] } },
        { type: 'Feature', properties: {}, geometry: { type: 'LineString', coordinates: [[2.4, 0], [2.4, 1.8]] } },
        { type: 'Feature', properties: { name: 'desk' }, geometry: { type: 'Point', coordinates: [1.2, 2.0] } },
      ],
    };
    await page.getByLabel('GeoJSON file').setInputFiles(file('home.geojson', plan));
    await page.getByRole('button', { name: 'Import the plan' }).click();
    const message = page.locator('#floorplan-message');
    await eventually(async () => /Imported the plan from home\.geojson: 1 zone, 1 landmark, 1 wall/.test(await message.textContent()), { what: 'import message' });
    assert.equal(await page.locator('#survey-plan .zone[data-zone="studio"]').count(), 1);
    assert.equal(await page.locator('#survey-plan .wall').count(), 1);
    assert.equal(await page.locator('#survey-plan .landmark[data-landmark="desk"]').count(), 1);
    // The grid stays on top of the plan and usable.
    assert.equal(await page.locator('.survey-point[tabindex="0"]').count(), 1);
    assert.deepEqual(await server.api.get(`/api/v1/sites/${site.id}/floorplan`), plan);

    // A ring that is not closed: the server's 422 detail is shown, and the stored plan stays.
    const open = structuredClone(plan);
    open.features[0].geometry.coordinates[0].pop();
    await page.getByLabel('GeoJSON file').setInputFiles(file('open.geojson', open));
    await page.getByRole('button', { name: 'Import the plan' }).click();
    let detail = '';
    try {
      await server.api.put(`/api/v1/sites/${site.id}/floorplan`, open);
    } catch (error) {
      assert.equal(error.status, 422);
      detail = error.message.replace(/^.*-> 422: /, '');
    }
    assert.ok(detail, 'the open ring is refused');
    await eventually(async () => (await message.textContent()) === `open.geojson was not imported: ${detail}`, { what: 'the 422 detail' });
    assert.match(await message.getAttribute('class'), /error/);
    assert.equal(await page.locator('#survey-plan .zone').count(), 1);
    assert.deepEqual(await server.api.get(`/api/v1/sites/${site.id}/floorplan`), plan);

    // Not JSON at all is caught before it is sent.
    await page.getByLabel('GeoJSON file').setInputFiles(file('notes.txt', 'walls: 3'));
    await page.getByRole('button', { name: 'Import the plan' }).click();
    await eventually(async () => /^notes\.txt is not JSON: /.test(await message.textContent()), { what: 'the JSON error' });
    await screenshot(page, 'survey-floorplan');
  } finally {
    await page.close();
  }
  assert.deepEqual(browser.errors, []);
});
