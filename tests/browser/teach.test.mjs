// Teaching from live frames on the dashboard, with a real server: a frame of an object standing
// at its tag's confident RFID fix gives a proposal; the operator draws a box on the camera card
// with the mouse, nudges it with the keyboard, sends it with Enter, and accepts the proposal
// with one click.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import zlib from 'node:zlib';
import { createLabSite, eventually, launchBrowser, screenshot, startServer } from './helpers.mjs';
import { depthPng, lookAtCamera, scenePng } from './scene.mjs';

const OBJECT_EPC = 'E28011606000020AFEEDC0DE';
const GRID_M = 0.3;
const READERS = { A: [0, 0], B: [4.8, 0], C: [2.4, 2.4] };
const GUITAR_AT = { x: 2.4, y: 1.2 };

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

/** What each reader hears from a tag at (x, y): a smooth log-distance fall-off. */
function rssiAt(x, y) {
  const rssi = {};
  for (const [name, [rx, ry]] of Object.entries(READERS)) {
    const d = Math.hypot(x - rx, y - ry, 0.5);
    rssi[name] = Math.round((-40 - 25 * Math.log10(d)) * 100) / 100;
  }
  return rssi;
}

/** A dense survey, so a still tag's fix is sure to within a few decimetres. */
async function survey(siteId) {
  const rows = [];
  for (let i = 0; i * GRID_M <= 4.8 + 1e-9; i += 1) {
    for (let j = 0; j * GRID_M <= 2.4 + 1e-9; j += 1) {
      const [x, y] = [Math.round(i * GRID_M * 10) / 10, Math.round(j * GRID_M * 10) / 10];
      rows.push({ x, y, rssi: rssiAt(x, y) });
    }
  }
  await server.api.post(`/api/v1/sites/${siteId}/fingerprints/import`, rows);
}

async function postReadings(siteId, startMs) {
  const readings = [];
  for (let i = 0; i < 10; i += 1) {
    const timestamp = new Date(startMs + i * 100).toISOString();
    for (const [reader, rssiDbm] of Object.entries(rssiAt(GUITAR_AT.x, GUITAR_AT.y))) {
      readings.push({ epc: OBJECT_EPC, reader, rssi_dbm: rssiDbm, timestamp });
    }
  }
  await server.api.post(`/api/v1/sites/${siteId}/readings`, { readings });
}

function box(dataBox) {
  const [x, y, width, height] = dataBox.split(',').map(Number);
  return { x, y, width, height };
}

test('an operator draws a sample on a frame and accepts a proposal', { timeout: 90_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Teaching lab' });
  await survey(site.id);
  const object = await server.api.post(`/api/v1/sites/${site.id}/objects`, {
    name: 'guitar',
    tags: [OBJECT_EPC],
    width_m: 0.4,
    height_m: 1.0,
  });
  const camera = await server.api.post(
    `/api/v1/sites/${site.id}/cameras`,
    lookAtCamera('kinect', { eye: [2.4, -1.0, 1.5], target: [2.4, 1.4, 0] }),
  );
  const start = Date.now() - 20_000;
  await postReadings(site.id, start);
  const fix = await server.api.get(`/api/v1/objects/${object.id}/location`);
  assert.ok(fix.error_m < 1.2, `the RFID fix must be confident: ${JSON.stringify(fix)}`);

  const { page, errors } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  await eventually(async () => (await page.locator('#connection').getAttribute('data-state')) === 'open', { what: 'live connection' });
  const toggle = page.locator(`[data-teach-toggle="${camera.id}"]`);
  await toggle.waitFor();

  // A frame of the guitar (a 0.4 m x 0.1 m x 1 m box) standing where its tag is heard.
  const guitar = { min: [GUITAR_AT.x - 0.2, GUITAR_AT.y - 0.05, 0], max: [GUITAR_AT.x + 0.2, GUITAR_AT.y + 0.05, 1.0] };
  const form = new FormData();
  form.append('rgb', new Blob([scenePng(zlib, 640, 480)], { type: 'image/png' }), 'rgb.png');
  form.append('depth', new Blob([depthPng(zlib, camera, [guitar])], { type: 'image/png' }), 'depth.png');
  form.append('timestamp', new Date(start + 1500).toISOString());
  const frame = await server.api.post(`/api/v1/cameras/${camera.id}/frames?wait=true`, form);
  assert.equal(frame.status, 'done');
  const proposals = await server.api.get(`/api/v1/objects/${object.id}/proposals`);
  assert.equal(proposals.length, 1, JSON.stringify(proposals));

  // Hold the latest frame and drag a box on it.
  const overlay = page.locator(`[data-teach-overlay="${camera.id}"]`);
  await eventually(
    async () => {
      if ((await toggle.getAttribute('aria-pressed')) !== 'true') await toggle.click();
      return overlay.isVisible();
    },
    { what: 'the held frame' },
  );
  assert.equal(await overlay.getAttribute('data-frame'), String(frame.frame_id));
  const area = await overlay.boundingBox();
  const screen = (x, y) => [area.x + (x * area.width) / 640, area.y + (y * area.height) / 480];
  await page.mouse.move(...screen(200, 100));
  await page.mouse.down();
  await page.mouse.move(...screen(260, 260), { steps: 5 });
  await page.mouse.up();
  const drawn = box(await overlay.getAttribute('data-box'));
  for (const [key, want] of Object.entries({ x: 200, y: 100, width: 60, height: 160 })) {
    assert.ok(Math.abs(drawn[key] - want) <= 2, `${key}: ${JSON.stringify(drawn)}`);
  }

  // The keyboard moves it right by two steps and makes it one step taller.
  await page.locator(`[data-teach-label="${camera.id}"]`).selectOption('frontal');
  await overlay.focus();
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('Shift+ArrowDown');
  const nudged = box(await overlay.getAttribute('data-box'));
  assert.deepEqual(nudged, { x: drawn.x + 8, y: drawn.y, width: drawn.width, height: drawn.height + 4 });
  await screenshot(page, 'teach-box-drawn');
  await page.keyboard.press('Enter');
  const status = page.locator(`[data-teach-status="${camera.id}"]`);
  await eventually(async () => /Added a frontal sample of guitar: 1 frontal, 0 side, 0 negative \(1 from frames\)/.test(await status.textContent()), {
    what: 'the sample stored',
  });

  // The proposal shows as a thumbnail; one click accepts it.
  const accept = page.locator(`#teach-panel [data-accept="${proposals[0].id}"]`);
  await accept.waitFor();
  const thumbnail = page.locator(`#teach-panel [data-proposal="${proposals[0].id}"] img`);
  await eventually(async () => thumbnail.evaluate((img) => img.complete && img.naturalWidth > 0), { what: 'the thumbnail' });
  assert.equal(await thumbnail.evaluate((img) => img.naturalWidth), proposals[0].box.width);
  await screenshot(page, 'teach-proposal');
  await accept.click();
  await eventually(async () => /Accepted as a frontal sample of guitar: 2 frontal/.test(await page.locator('#proposals-message').textContent()), {
    what: 'the proposal accepted',
  });
  await eventually(async () => (await page.locator('#teach-panel [data-proposal]').count()) === 0, { what: 'the proposal gone' });
  assert.deepEqual(await server.api.get(`/api/v1/objects/${object.id}/proposals`), []);
  assert.deepEqual(errors, []);
});
