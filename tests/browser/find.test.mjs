// /find, driven with a real server: a located guitar, a floor plan with a zone and a landmark,
// and the page's answer observed where a blind user meets it: the speech it starts (through a
// hook on speechSynthesis) and the ARIA live region.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { createLabSite, eventually, launchBrowser, screenshot, startServer } from './helpers.mjs';

const EPC = 'E2000000000000000000F1D1';
let server;
let browser;

before(async () => {
  server = await startServer();
  browser = await launchBrowser({ viewport: { width: 390, height: 844 } });
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
});

test('the find page speaks where the guitar is, from the landmark I am at', { timeout: 60_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Home' });
  for (const [x, y, rssi] of [
    [0.4, 0.4, { A: -45, B: -80, C: -75 }],
    [4.4, 0.4, { A: -80, B: -45, C: -75 }],
    [2.4, 2.0, { A: -70, B: -70, C: -45 }],
  ]) {
    await server.api.post(`/api/v1/sites/${site.id}/fingerprints`, { x, y, rssi });
  }
  await server.api.post(`/api/v1/sites/${site.id}/objects`, { name: 'guitar', tags: [EPC], width_m: 0.4, height_m: 1 });
  await server.api.put(`/api/v1/sites/${site.id}/floorplan`, {
    type: 'FeatureCollection',
    features: [
      { type: 'Feature', properties: { name: 'living room' }, geometry: { type: 'Polygon', coordinates: [[[1.5, 1.0], [3.5, 1.0], [3.5, 2.4], [1.5, 2.4], [1.5, 1.0]]] } },
      { type: 'Feature', properties: { name: 'sofa' }, geometry: { type: 'Point', coordinates: [2.4, 2.2] } },
      { type: 'Feature', properties: { name: 'door' }, geometry: { type: 'Point', coordinates: [2.4, 0.0] } },
    ],
  });
  const readings = ['A', 'B', 'C'].map((reader, i) => ({ epc: EPC, reader, rssi_dbm: [-70, -70, -45][i] }));
  await server.api.post(`/api/v1/sites/${site.id}/readings`, { readings });

  const { page } = browser;
  // The hook: record each utterance instead of (or as well as) speaking it.
  await page.addInitScript(() => {
    window.__spoken = [];
    if (!('speechSynthesis' in window)) return;
    window.speechSynthesis.speak = (utterance) => window.__spoken.push(utterance.text);
  });
  await page.goto(`${server.url}/find`);
  const button = page.getByRole('button', { name: 'guitar' });
  await button.waitFor();
  await page.getByLabel('I am at').selectOption({ label: 'door' });

  // With the keyboard: focus the object's button and press Enter.
  await button.focus();
  await page.keyboard.press('Enter');
  const spoken = await eventually(async () => {
    const said = await page.evaluate(() => window.__spoken);
    return said.length > 0 ? said : false;
  }, { what: 'speech' });
  // From the door at (2.4, 0) facing +y the guitar at (2.4, 2.0) is 2 m straight ahead.
  assert.match(spoken[0], /^guitar: in the living room, (at|near) the sofa, 2 metres at 12 o'clock, within about /);
  assert.equal(await page.locator('#answer').textContent(), spoken[0]);
  assert.equal(await page.locator('#answer').getAttribute('aria-live'), 'assertive');

  await page.getByRole('button', { name: 'Say it again' }).click();
  assert.deepEqual(await page.evaluate(() => window.__spoken), [spoken[0], spoken[0]]);
  assert.deepEqual(browser.errors, []);
  await screenshot(page, 'find-phone');

  const manifest = await (await fetch(`${server.url}/manifest.webmanifest`)).json();
  assert.equal(manifest.start_url, '/find');
  assert.equal((await fetch(`${server.url}/sw.js`)).status, 200);
});
