// Accessibility checks on the pages with real content: every control has a name, pictures
// have text alternatives, the survey grid is a single tab stop, nothing depends on a mouse,
// and axe-core finds no violations on /find, / and /survey in light and dark mode.

import assert from 'node:assert/strict';
import { createRequire } from 'node:module';
import { after, before, test } from 'node:test';
import zlib from 'node:zlib';
import { createLabSite, eventually, launchBrowser, routeNotServed, startServer } from './helpers.mjs';
import { lookAtCamera, scenePng } from './scene.mjs';

const AXE_SCRIPT = createRequire(import.meta.url).resolve('axe-core/axe.min.js');
const EPC = 'E2000000000000000000AC01';

let server;
let browser;
let site;
let cameras = 0;
let camera = null;

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  ({ site } = await createLabSite(server.api, { name: 'Accessible lab' }));
  await server.api.post(`/api/v1/sites/${site.id}/fingerprints`, { x: 0.4, y: 0.4, rssi: { A: -50, B: -70, C: null } });
  await server.api.post(`/api/v1/sites/${site.id}/fingerprints`, { x: 2.0, y: 1.2, rssi: { A: -62, B: -58, C: -55 } });
  await server.api.post(`/api/v1/sites/${site.id}/objects`, { name: 'keys', tags: [EPC], width_m: 0.1, height_m: 0.05 });
  await server.api.post(`/api/v1/sites/${site.id}/objects`, { name: 'guitar', tags: ['E2000000000000000000AC02'], width_m: 0.4, height_m: 1 });
  await server.api.put(`/api/v1/sites/${site.id}/floorplan`, {
    type: 'FeatureCollection',
    features: [
      { type: 'Feature', properties: { name: 'hall' }, geometry: { type: 'Polygon', coordinates: [[[0, 0], [2.4, 0], [2.4, 2.4], [0, 2.4], [0, 0]]] } },
      { type: 'Feature', properties: {}, geometry: { type: 'LineString', coordinates: [[2.4, 0], [2.4, 1.6]] } },
      { type: 'Feature', properties: { name: 'desk' }, geometry: { type: 'Point', coordinates: [1.2, 1.2] } },
    ],
  });
  // The keys are located, so the dashboard shows a fix and /find an answer.
  const readings = ['A', 'B', 'C'].map((reader, i) => ({ epc: EPC, reader, rssi_dbm: [-50, -70, -90][i] }));
  await server.api.post(`/api/v1/sites/${site.id}/readings`, { readings });
  await server.api.post(`/api/v1/sites/${site.id}/devices`, { name: 'hall reader', kind: 'llrp', host: '127.0.0.1', antennas: { 1: 'A' }, enabled: false });
  try {
    camera = await server.api.post(`/api/v1/sites/${site.id}/cameras`, lookAtCamera('kinect', { eye: [2.4, -1.0, 1.5], target: [2.4, 1.4, 0] }));
    cameras = 1;
    const form = new FormData();
    form.append('rgb', new Blob([scenePng(zlib, 640, 480)], { type: 'image/png' }), 'frame.png');
    await server.api.post(`/api/v1/cameras/${camera.id}/frames?wait=true`, form);
  } catch (error) {
    // Until the server serves cameras the dashboard is checked without one.
    if (!routeNotServed(error)) throw error;
  }
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

/** Problems found in the page's DOM, as readable strings. */
function audit() {
  const problems = [];
  const describe = (element) => `${element.tagName.toLowerCase()}${element.id ? `#${element.id}` : ''}`;
  const named = (element) =>
    (element.getAttribute('aria-label') || '').trim() ||
    (element.getAttribute('aria-labelledby') || '').trim() ||
    (element.labels && [...element.labels].some((label) => label.textContent.trim())) ||
    (element.textContent || '').trim();
  if (!document.documentElement.lang) problems.push('html has no lang');
  if (document.querySelectorAll('h1').length !== 1) problems.push('not exactly one h1');
  for (const control of document.querySelectorAll('input, select, textarea')) {
    if (control.type === 'hidden') continue;
    const labelled = (control.labels && control.labels.length > 0) || control.getAttribute('aria-label');
    if (!labelled) problems.push(`${describe(control)} has no label`);
  }
  for (const button of document.querySelectorAll('button, [role="button"]')) {
    if (!named(button)) problems.push(`${describe(button)} has no name`);
  }
  for (const picture of document.querySelectorAll('svg.floorplan, canvas')) {
    if (!picture.getAttribute('aria-label')) problems.push(`${describe(picture)} has no text alternative`);
    if (!picture.getAttribute('role')) problems.push(`${describe(picture)} has no role`);
  }
  const ids = new Map();
  for (const element of document.querySelectorAll('[id]')) ids.set(element.id, (ids.get(element.id) || 0) + 1);
  for (const [id, count] of ids) if (count > 1) problems.push(`id ${id} used ${count} times`);
  for (const label of document.querySelectorAll('label[for]')) {
    if (!document.getElementById(label.htmlFor)) problems.push(`label for missing #${label.htmlFor}`);
  }
  return problems;
}

test('the survey page names every control and keeps the grid one tab stop', { timeout: 30_000 }, async () => {
  const { page } = browser;
  await page.goto(`${server.url}/survey?site=${site.id}`);
  await page.locator('.survey-point').first().waitFor();
  await page.locator('#heat-plan .heat-cell').first().waitFor();
  assert.deepEqual(await page.evaluate(audit), []);
  assert.equal(await page.locator('.survey-point[tabindex="0"]').count(), 1);
  assert.equal(await page.locator('.survey-point[tabindex="-1"]').count(), 54);
  // Points say where they are and whether they are done.
  assert.equal(
    await page.locator('[data-focus-key="0.400,0.400"]').getAttribute('aria-label'),
    'Point x 0.4 m, y 0.4 m: done',
  );
  assert.equal(
    await page.locator('[data-focus-key="0.800,0.400"]').getAttribute('aria-label'),
    'Point x 0.8 m, y 0.4 m: missing',
  );
  // Progress is announced politely.
  assert.equal(await page.locator('#capture-live').getAttribute('aria-live'), 'polite');

  // Tab from the page top reaches the grid: the skip link, then controls, then one grid point.
  await page.locator('body').focus();
  let reachedGrid = false;
  for (let i = 0; i < 40 && !reachedGrid; i += 1) {
    await page.keyboard.press('Tab');
    reachedGrid = await page.evaluate(() => document.activeElement.classList.contains('survey-point'));
  }
  assert.ok(reachedGrid, 'the grid cannot be reached with Tab');
  assert.deepEqual(browser.errors, []);
});

test('the dashboard names every control and describes its pictures', { timeout: 30_000 }, async () => {
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  if (cameras) await page.locator('.camera-card canvas').waitFor();
  await page.locator('#dashboard-plan .reader').first().waitFor();
  assert.deepEqual(await page.evaluate(audit), []);
  assert.match(
    await page.locator('#dashboard-plan svg').getAttribute('aria-label'),
    new RegExp(`3 readers, 2 reference points, ${cameras} camera${cameras === 1 ? '' : 's'}`),
  );
  // The connection state is a status message, so changes are announced.
  assert.equal(await page.locator('#connection-text').getAttribute('role'), 'status');
  assert.deepEqual(browser.errors, []);
});

/** axe-core's violations on the page as it is, one readable line per failing element. */
async function axeViolations(page) {
  await page.addScriptTag({ path: AXE_SCRIPT });
  const violations = await page.evaluate(async () => {
    const result = await window.axe.run(document, { resultTypes: ['violations'] });
    return result.violations.map((violation) => ({
      id: violation.id,
      help: violation.help,
      nodes: violation.nodes.map((node) => `${node.target.join(' ')}: ${node.failureSummary.replace(/\s+/g, ' ')}`),
    }));
  });
  return violations.flatMap((violation) => violation.nodes.map((node) => `${violation.id} (${violation.help}) ${node}`));
}

/** Opens `path` in each colour scheme, waits for its real content, and runs axe-core on it. */
async function checkWithAxe(path, ready) {
  for (const colorScheme of ['light', 'dark']) {
    const page = await browser.context.newPage();
    try {
      await page.emulateMedia({ colorScheme });
      await page.goto(`${server.url}${path}`);
      await ready(page);
      assert.deepEqual(await axeViolations(page), [], `${path} in ${colorScheme} mode`);
    } finally {
      await page.close();
    }
  }
  assert.deepEqual(browser.errors, []);
}

test('axe-core finds no violations on the dashboard', { timeout: 60_000 }, async () => {
  await checkWithAxe(`/?site=${site.id}`, async (page) => {
    await page.locator('#dashboard-plan .zone').first().waitFor();
    await page.locator('#dashboard-plan .object').first().waitFor();
    await page.locator('#device-rows tr[data-device]').waitFor();
    if (camera) await eventually(async () => /Frame \d+:/.test(await page.locator('.camera-card').textContent()), { what: 'frame on the card' });
    await eventually(async () => (await page.locator('#connection').getAttribute('data-state')) === 'open', { what: 'live connection' });
  });
});

test('axe-core finds no violations on the survey page', { timeout: 60_000 }, async () => {
  await checkWithAxe(`/survey?site=${site.id}`, async (page) => {
    await page.locator('.survey-point').first().waitFor();
    await page.locator('#survey-plan .zone').first().waitFor();
    await page.locator('#heat-plan .heat-cell').first().waitFor();
    await page.locator('#eval-plan .error').first().waitFor();
    // Open every section, so what they hold is checked too.
    await page.evaluate(() => document.querySelectorAll('details').forEach((details) => { details.open = true; }));
  });
});

test('axe-core finds no violations on /find, before and after an answer', { timeout: 60_000 }, async () => {
  await checkWithAxe('/find', async (page) => {
    await page.getByRole('button', { name: 'keys' }).waitFor();
    await page.getByLabel('I am at').selectOption({ label: 'desk' });
    await page.evaluate(() => { window.speechSynthesis.speak = () => {}; });
    await page.getByRole('button', { name: 'keys' }).click();
    await eventually(async () => /^keys: /.test(await page.locator('#answer').textContent()), { what: 'the answer' });
  });
});
