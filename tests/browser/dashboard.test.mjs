// The dashboard, driven with a real server: readings posted through the API move an object's
// RFID fix between two reference points and its marker follows over the WebSocket; the
// connection indicator recovers when the server comes back; the floor plan's walls, zones and
// landmarks are drawn; a camera card shows the latest frame at once; and the page fits a phone
// and a dark screen without clipping.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import zlib from 'node:zlib';
import { createLabSite, eventually, launchBrowser, routeNotServed, routeServed, screenshot, startServer } from './helpers.mjs';
import { lookAtCamera, scenePng } from './scene.mjs';

const OBJECT_EPC = 'E28011606000020AFEEDBEEF';
// Fingerprints far apart in signal space, so a live vector equal to one of them is an exact
// match and WKNN returns that point as is (docs/ARCHITECTURE.md).
const REFERENCE_POINTS = [
  { x: 0.8, y: 0.8, rssi: { A: -45, B: -72, C: -66 } },
  { x: 4.0, y: 1.6, rssi: { A: -74, B: -47, C: -58 } },
  { x: 2.4, y: 0.4, rssi: { A: -60, B: -61, C: -71 } },
  { x: 2.4, y: 2.0, rssi: { A: -63, B: -62, C: -48 } },
];
const POSITION_TOLERANCE_M = 0.05;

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

async function setUpSite(name) {
  const { site, readers } = await createLabSite(server.api, { name });
  for (const point of REFERENCE_POINTS) {
    await server.api.post(`/api/v1/sites/${site.id}/fingerprints`, point);
  }
  const object = await server.api.post(`/api/v1/sites/${site.id}/objects`, {
    name: 'guitar',
    tags: [OBJECT_EPC],
    width_m: 0.4,
    height_m: 1.0,
  });
  return { site, readers, object };
}

/** Creates through the API; null (and the test skipped, saying why) if the route is not served yet. */
async function createIfServed(t, what, urlPath, body) {
  try {
    return await server.api.post(urlPath, body);
  } catch (error) {
    if (!routeNotServed(error)) throw error;
    t.skip(`the server does not serve ${what} yet (${error.status} on POST ${urlPath})`);
    return null;
  }
}

/** A Kinect 1.5 m high behind the floor's near edge, looking at its middle. */
const kinect = () => lookAtCamera('kinect', { eye: [2.4, -1.0, 1.5], target: [2.4, 1.4, 0] });

/** Posts `count` readings per reader, 100 ms apart from `startMs`, with the given RSSI. */
async function postReadings(siteId, rssi, startMs, count = 5) {
  const readings = [];
  for (let i = 0; i < count; i += 1) {
    const timestamp = new Date(startMs + i * 100).toISOString();
    for (const [reader, rssiDbm] of Object.entries(rssi)) {
      readings.push({ epc: OBJECT_EPC, reader, rssi_dbm: rssiDbm, timestamp });
    }
  }
  const answer = await server.api.post(`/api/v1/sites/${siteId}/readings`, { readings });
  assert.equal(answer.accepted, readings.length);
}

async function markerAt(page, objectId, point) {
  const marker = page.locator(`#dashboard-plan .object[data-object="${objectId}"]`);
  return eventually(
    async () => {
      if ((await marker.count()) !== 1) return false;
      const x = Number(await marker.getAttribute('data-x'));
      const y = Number(await marker.getAttribute('data-y'));
      return Math.hypot(x - point.x, y - point.y) <= POSITION_TOLERANCE_M ? { x, y } : false;
    },
    { what: `marker of object ${objectId} at (${point.x}, ${point.y})` },
  );
}

const connectionState = (page) => page.locator('#connection').getAttribute('data-state');

test('an object moves between two survey points on the dashboard', { timeout: 60_000 }, async () => {
  const { site, object } = await setUpSite('Dashboard lab');
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  await eventually(async () => (await connectionState(page)) === 'open', { what: 'live connection' });

  assert.equal(await page.locator('#dashboard-plan .reader').count(), 3);
  assert.equal(await page.locator('#dashboard-plan .ref-point').count(), REFERENCE_POINTS.length);
  // Never located yet: listed, but without a marker.
  assert.match(await page.locator(`#object-rows tr[data-object="${object.id}"]`).textContent(), /guitar.*not seen/);
  assert.equal(await page.locator('#dashboard-plan .object').count(), 0);

  // Both batches lie in the past: readings dated beyond the server's clock are refused.
  const start = Date.now() - 10_000;
  const [first, second] = REFERENCE_POINTS;
  await postReadings(site.id, first.rssi, start);
  await markerAt(page, object.id, first);
  assert.equal(await page.locator(`#dashboard-plan .object[data-object="${object.id}"]`).getAttribute('data-source'), 'rfid');
  await screenshot(page, 'dashboard-first-fix');

  // Five seconds later by the readings' own clock, so the window holds only the new position.
  await postReadings(site.id, second.rssi, start + 5000);
  await markerAt(page, object.id, second);
  await eventually(async () => (await page.locator('#dashboard-plan .trail').count()) === 1, { what: 'trail' });
  const row = await page.locator(`#object-rows tr[data-object="${object.id}"]`).textContent();
  // The tracker smooths a move, so the row shows the fix to within the marker's tolerance.
  const [, rowX, rowY] = row.match(/guitar\s*(\d+\.\d\d)\s*(\d+\.\d\d)/);
  assert.ok(Math.hypot(Number(rowX) - second.x, Number(rowY) - second.y) <= POSITION_TOLERANCE_M, row);
  await screenshot(page, 'dashboard-moved');

  // The API agrees with what the page shows.
  const location = await server.api.get(`/api/v1/objects/${object.id}/location`);
  assert.ok(Math.hypot(location.x - second.x, location.y - second.y) <= POSITION_TOLERANCE_M);
  assert.deepEqual(browser.errors, []);
});

test("a camera's view of the floor is drawn to scale, with a card for its frames", { timeout: 30_000 }, async (t) => {
  const { site } = await createLabSite(server.api, { name: 'Camera lab' });
  const camera = await createIfServed(t, 'cameras', `/api/v1/sites/${site.id}/cameras`, kinect());
  if (!camera) return;
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  const footprint = page.locator(`#dashboard-plan .footprint[data-camera="${camera.id}"]`);
  await footprint.waitFor();
  // SVG user units are centimetres with y flipped (static/js/floorplan.js).
  const corners = (await footprint.getAttribute('points'))
    .trim()
    .split(/\s+/)
    .map((pair) => pair.split(',').map(Number))
    .map(([sx, sy]) => [sx / 100, 2.4 - sy / 100]);
  assert.ok(corners.length >= 3);
  for (const [x, y] of corners) assert.ok(x > -1e-3 && x < 4.8 + 1e-3 && y > -1e-3 && y < 2.4 + 1e-3, `(${x}, ${y})`);
  // By hand: the camera is 1.5 m up at y = -1 m, pitched down atan(1.5 / 2.4); the bottom image
  // row looks a further atan((480 - cy) / fy) down, so it meets the floor at
  // y = -1 + 1.5 / tan(atan(1.5 / 2.4) + atan(212.519 / 525.564)). Without roll that row is a
  // line of constant y, the near edge of the view; the far edge is the far wall.
  const nearY = -1 + 1.5 / Math.tan(Math.atan(1.5 / 2.4) + Math.atan(212.519 / 525.564));
  const ys = corners.map(([, y]) => y);
  assert.ok(Math.abs(Math.min(...ys) - nearY) < 0.01, `near edge ${Math.min(...ys)} vs ${nearY}`);
  assert.ok(Math.abs(Math.max(...ys) - 2.4) < 0.01, `far edge ${Math.max(...ys)}`);
  const canvas = page.locator(`.camera-card[data-camera="${camera.id}"] canvas`);
  assert.equal(await canvas.getAttribute('width'), '640');
  assert.equal(await canvas.getAttribute('height'), '480');
  assert.deepEqual(browser.errors, []);
});

test('the latest frame of a camera is shown with its boxes and timings', { timeout: 60_000 }, async (t) => {
  const { site, object } = await setUpSite('Frame lab');
  const camera = await createIfServed(t, 'cameras', `/api/v1/sites/${site.id}/cameras`, kinect());
  if (!camera) return;
  if (!(await routeServed(server.url, `/api/v1/cameras/${camera.id}/frames/1`))) {
    t.skip('the server does not serve frames yet');
    return;
  }
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  await eventually(async () => (await connectionState(page)) === 'open', { what: 'live connection' });
  // Locate the object in view, then send the camera a frame: its event reaches the card.
  await postReadings(site.id, REFERENCE_POINTS[2].rssi, Date.now());
  await markerAt(page, object.id, REFERENCE_POINTS[2]);
  const form = new FormData();
  form.append('rgb', new Blob([scenePng(zlib, 640, 480)], { type: 'image/png' }), 'frame.png');
  const result = await server.api.post(`/api/v1/cameras/${camera.id}/frames?wait=true`, form);
  const card = page.locator(`.camera-card[data-camera="${camera.id}"]`);
  await eventually(async () => new RegExp(`Frame ${result.frame_id}:`).test(await card.textContent()), { what: 'frame event on the card' });
  assert.match(await card.locator('[data-stage="total"]').textContent(), /^\d+\.\d+ ms$/);
  assert.equal(await card.locator('.detections li').count(), result.detections.length);
  await screenshot(page, 'dashboard-frame');
  assert.deepEqual(browser.errors, []);
});

test('device status is listed', { timeout: 30_000 }, async (t) => {
  const { site } = await createLabSite(server.api, { name: 'Device lab' });
  const device = await createIfServed(t, 'devices', `/api/v1/sites/${site.id}/devices`, {
    name: 'dock door',
    kind: 'llrp',
    host: '127.0.0.1',
    antennas: { 1: 'A', 2: 'B' },
    enabled: false,
  });
  if (!device) return;
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  const row = page.locator(`#device-rows tr[data-device="${device.id}"]`);
  await row.waitFor();
  assert.match(await row.textContent(), /dock door/);
  assert.match(await row.locator('.badge').textContent(), /disabled/);
  assert.deepEqual(browser.errors, []);
});

test('the connection indicator reconnects by itself when the server returns', { timeout: 60_000 }, async () => {
  const { site, object } = await setUpSite('Reconnect lab');
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  await eventually(async () => (await connectionState(page)) === 'open', { what: 'live connection' });

  const { port, dataDir } = server;
  await server.stop({ keepData: true });
  await eventually(async () => (await connectionState(page)) !== 'open', { what: 'disconnected indicator' });
  assert.match(await page.locator('#connection-text').textContent(), /Disconnected|Connecting/);
  await screenshot(page, 'dashboard-disconnected');

  server = await startServer({ port, dataDir, ownsDataDir: true });
  await eventually(async () => (await connectionState(page)) === 'open', { timeoutMs: 20_000, what: 'reconnected' });
  // The new connection carries events again.
  const point = REFERENCE_POINTS[2];
  await postReadings(site.id, point.rssi, Date.now());
  await markerAt(page, object.id, point);
  assert.deepEqual(browser.errors, []);
});

/** A plan with a zone, a wall and landmarks on the floor's edges, where names meet the ticks. */
const HOME_PLAN = {
  type: 'FeatureCollection',
  features: [
    { type: 'Feature', properties: { name: 'living room' }, geometry: { type: 'Polygon', coordinates: [[[0, 0], [3, 0], [3, 2.4], [0, 2.4], [0, 0]]] } },
    { type: 'Feature', properties: { name: 'kitchen' }, geometry: { type: 'Polygon', coordinates: [[[3, 0], [4.8, 0], [4.8, 2.4], [3, 2.4], [3, 0]]] } },
    { type: 'Feature', properties: {}, geometry: { type: 'LineString', coordinates: [[3, 0], [3, 1.6]] } },
    { type: 'Feature', properties: { name: 'front door' }, geometry: { type: 'Point', coordinates: [0, 1.2] } },
    { type: 'Feature', properties: { name: 'sofa' }, geometry: { type: 'Point', coordinates: [1.6, 0] } },
  ],
};

test("the floor plan's walls, zones and landmarks are drawn and described", { timeout: 30_000 }, async () => {
  const { site } = await createLabSite(server.api, { name: 'Plan lab' });
  await server.api.put(`/api/v1/sites/${site.id}/floorplan`, HOME_PLAN);
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  const livingRoom = page.locator('#dashboard-plan .zone[data-zone="living room"]');
  await livingRoom.waitFor();
  assert.equal(await page.locator('#dashboard-plan .zone').count(), 2);
  assert.equal(await page.locator('#dashboard-plan .wall').count(), 1);
  assert.equal(await page.locator('#dashboard-plan .landmark').count(), 2);
  // The zone's outline is the polygon, in SVG centimetres with y flipped (floorplan.js).
  assert.equal(await livingRoom.locator('.zone-area').getAttribute('d'), 'M0.0,240.0L300.0,240.0L300.0,0.0L0.0,0.0L0.0,240.0Z');
  assert.equal(await page.locator('#dashboard-plan .wall').getAttribute('points'), '300.0,240.0 300.0,80.0');
  assert.equal(await page.locator('#dashboard-plan .landmark[data-landmark="sofa"] text').textContent(), 'sofa');
  assert.match(
    await page.locator('#dashboard-plan svg').getAttribute('aria-label'),
    /2 zones \(living room, kitchen\), 2 landmarks \(front door, sofa\), 3 readers, 0 reference points, 0 cameras/,
  );
  assert.deepEqual(browser.errors, []);
});

test('a camera card shows the latest frame as soon as the page opens', { timeout: 60_000 }, async (t) => {
  const { site } = await createLabSite(server.api, { name: 'Fresh load lab' });
  const camera = await createIfServed(t, 'cameras', `/api/v1/sites/${site.id}/cameras`, kinect());
  if (!camera) return;
  const form = new FormData();
  form.append('rgb', new Blob([scenePng(zlib, 640, 480)], { type: 'image/png' }), 'frame.png');
  const result = await server.api.post(`/api/v1/cameras/${camera.id}/frames?wait=true`, form);
  // No frame follows: the stream only carries frames made after the page connected.
  const { page } = browser;
  await page.goto(`${server.url}/?site=${site.id}`);
  const card = page.locator(`.camera-card[data-camera="${camera.id}"]`);
  await eventually(async () => new RegExp(`Frame ${result.frame_id}:`).test(await card.textContent()), { what: 'the latest frame on the card' });
  assert.equal(await card.locator('.detections li').count(), result.detections.length);
  assert.match(await card.locator('[data-stage="total"]').textContent(), /^\d+\.\d+ ms$/);
  assert.deepEqual(browser.errors, []);
});

/**
 * What does not fit, measured in the page: sideways scrolling of the page or of a table,
 * table cells and badges cut off by their table's scroll box or their own width, plan text
 * outside the picture, and plan labels drawn over each other or over the axes' ticks.
 */
function layoutProblems() {
  const problems = [];
  const root = document.documentElement;
  if (root.scrollWidth > root.clientWidth) problems.push(`the page scrolls sideways by ${root.scrollWidth - root.clientWidth} px`);
  for (const wrap of document.querySelectorAll('.table-wrap')) {
    const name = wrap.querySelector('caption')?.textContent.trim() ?? 'a table';
    if (wrap.scrollWidth > wrap.clientWidth) problems.push(`${name} scrolls sideways by ${wrap.scrollWidth - wrap.clientWidth} px`);
    const edge = wrap.getBoundingClientRect();
    for (const cell of wrap.querySelectorAll('th, td, .badge, .hint')) {
      if (cell.closest('caption')) continue;
      const box = cell.getBoundingClientRect();
      const text = cell.textContent.trim();
      if (box.right > edge.right + 0.5 || box.left < edge.left - 0.5) problems.push(`"${text}" (${name}) is cut off by the table's edge`);
      if (cell.scrollWidth > cell.clientWidth + 0.5) problems.push(`"${text}" (${name}) overflows its ${cell.tagName.toLowerCase()} by ${cell.scrollWidth - cell.clientWidth} px`);
    }
  }
  for (const svg of document.querySelectorAll('svg.floorplan')) {
    const frame = svg.getBoundingClientRect();
    const texts = [...svg.querySelectorAll('text')].map((element) => ({ text: element.textContent, box: element.getBoundingClientRect(), axis: !!element.closest('.axis') }));
    for (const { text, box } of texts) {
      if (box.left < frame.left - 0.5 || box.right > frame.right + 0.5 || box.top < frame.top - 0.5 || box.bottom > frame.bottom + 0.5) {
        problems.push(`plan text "${text}" is clipped by the picture's edge`);
      }
    }
    const overlap = (a, b) => Math.min(a.right, b.right) - Math.max(a.left, b.left) > 1 && Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top) > 1;
    for (let i = 0; i < texts.length; i += 1) {
      for (let j = i + 1; j < texts.length; j += 1) {
        if (texts[i].axis && texts[j].axis) continue;
        if (overlap(texts[i].box, texts[j].box)) problems.push(`plan labels "${texts[i].text}" and "${texts[j].text}" overlap`);
      }
    }
  }
  return problems;
}

/** A site with everything the dashboard shows: plan, readers, points, a located guitar, a camera with a frame, a failing device. */
async function setUpFullSite(t, name) {
  const { site, object } = await setUpSite(name);
  await server.api.put(`/api/v1/sites/${site.id}/floorplan`, HOME_PLAN);
  const camera = await createIfServed(t, 'cameras', `/api/v1/sites/${site.id}/cameras`, kinect());
  if (!camera) return null;
  // Nothing listens on port 1, so the device reports why it cannot connect.
  await server.api.post(`/api/v1/sites/${site.id}/devices`, { name: 'hall reader', kind: 'llrp', host: '127.0.0.1', port: 1, antennas: { 1: 'A', 2: 'B' } });
  await postReadings(site.id, REFERENCE_POINTS[2].rssi, Date.now() - 2000);
  const form = new FormData();
  form.append('rgb', new Blob([scenePng(zlib, 640, 480)], { type: 'image/png' }), 'frame.png');
  await server.api.post(`/api/v1/cameras/${camera.id}/frames?wait=true`, form);
  return { site, object, camera };
}

/** Opens the dashboard and waits for the guitar's row, the camera's frame and the device's row. */
async function openFull(page, { site, object, camera }) {
  await page.goto(`${server.url}/?site=${site.id}`);
  await page.locator(`#dashboard-plan .object[data-object="${object.id}"]`).waitFor();
  await page.locator(`#object-rows tr[data-object="${object.id}"] .badge`).waitFor();
  await eventually(async () => /Frame \d+:/.test(await page.locator(`.camera-card[data-camera="${camera.id}"]`).textContent()), { what: 'frame on the card' });
  await page.locator('#device-rows tr[data-device]').waitFor();
  await page.locator('#dashboard-plan .zone').first().waitFor();
}

test('the dashboard fits a phone screen: no column, name or device text is cut off', { timeout: 60_000 }, async (t) => {
  const full = await setUpFullSite(t, 'Phone dashboard');
  if (!full) return;
  const page = await browser.context.newPage();
  try {
    await page.setViewportSize({ width: 390, height: 844 });
    await openFull(page, full);
    await screenshot(page, 'dashboard-phone');
    assert.deepEqual(await page.evaluate(layoutProblems), []);
    // The Seen column is there and readable, and the name whole.
    const row = page.locator(`#object-rows tr[data-object="${full.object.id}"]`);
    assert.equal(await row.locator('th').textContent(), 'guitar');
    assert.match(await row.locator('td').last().textContent(), /\d+ s ago/);
    assert.ok(await page.getByRole('columnheader', { name: 'Seen' }).isVisible());
    // One camera, three readers: each counted in the right number.
    const summary = await page.locator('#site-summary').textContent();
    assert.match(summary, /3 readers, 4 reference points, 1 camera, delta/);
    assert.match(await page.locator('#dashboard-plan svg').getAttribute('aria-label'), /1 camera, 1 located object\./);
  } finally {
    await page.close();
  }
  assert.deepEqual(browser.errors, []);
});

test('the dashboard in dark mode keeps the widest source label inside its table', { timeout: 60_000 }, async (t) => {
  const full = await setUpFullSite(t, 'Dark dashboard');
  if (!full) return;
  const page = await browser.context.newPage();
  try {
    await page.emulateMedia({ colorScheme: 'dark' });
    await page.setViewportSize({ width: 1280, height: 900 });
    // An RGB fix needs a trained detector, a minute of training; the layout needs only its
    // label, the widest of the sources, so the server's own answer is shown with that source.
    await page.route(`**/api/v1/sites/${full.site.id}/objects`, async (route) => {
      const response = await route.fetch();
      const objects = await response.json();
      for (const object of objects) if (object.location) object.location.source = 'rgb';
      await route.fulfill({ response, json: objects });
    });
    await openFull(page, full);
    assert.equal(await page.evaluate(() => matchMedia('(prefers-color-scheme: dark)').matches), true);
    assert.equal(await page.evaluate(() => getComputedStyle(document.body).backgroundColor), 'rgb(0, 0, 0)');
    assert.equal(await page.locator(`#object-rows tr[data-object="${full.object.id}"] .badge`).textContent(), 'camera (RGB)');
    await screenshot(page, 'dashboard-dark');
    assert.deepEqual(await page.evaluate(layoutProblems), []);
  } finally {
    await page.close();
  }
  assert.deepEqual(browser.errors, []);
});
