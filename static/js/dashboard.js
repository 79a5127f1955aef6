// The dashboard (GET /): the site's floor plan (walls, zones, landmarks) with readers, reference
// points and camera views, objects moving live over the WebSocket, each camera's latest frame,
// and device status.

import { api } from './api.js';
import { CameraView } from './camera-view.js';
import { FloorPlan, planFeatures, svg } from './floorplan.js';
import { ago, counted, deltaOf, html } from './format.js';
import { cameraCentre, floorFootprint } from './geometry.js';
import { siteChooser } from './sites.js';
import { LiveStream } from './stream.js';

const $ = (id) => document.getElementById(id);
/** Fixes kept per object for its trail. */
const TRAIL_LENGTH = 20;
const DEVICE_POLL_MS = 5000;
const SOURCE_NAMES = { rfid: 'RFID', depth: 'depth', rgb: 'camera (RGB)' };

const state = {
  site: null,
  readers: [],
  points: [],
  cameras: [],
  features: planFeatures(null),
  objects: new Map(), // id (string) -> {id, name, location, trail}
  cameraViews: new Map(),
  stream: null,
  devicesTimer: null,
  generation: 0,
};

const plan = new FloorPlan($('dashboard-plan'), { label: 'Floor plan' });

// Fixed things are labelled first, so their names keep their places and moving ones give way.
plan.onDraw(() => {
  plan.drawReaders(state.readers);
  drawCameras();
  plan.drawFeatures(state.features);
  drawReferencePoints();
  drawObjects();
  describePlan();
});

function drawReferencePoints() {
  for (const point of state.points) {
    const [sx, sy] = plan.pt(point.x, point.y);
    svg('circle', { class: 'ref-point', cx: sx, cy: sy, r: 3 * plan.px }, plan.layers.points);
  }
}

function drawCameras() {
  const px = plan.px;
  for (const camera of state.cameras) {
    const footprint = floorFootprint(camera, state.site.width_m, state.site.length_m);
    if (footprint.length) {
      const polygon = svg('polygon', { class: 'footprint', points: plan.points(footprint), 'data-camera': camera.id }, plan.layers.footprints);
      svg('title', {}, polygon, `Floor seen by ${camera.name}`);
    }
    const [cx, cy] = cameraCentre(camera);
    const axis = camera.world_to_camera.rotation[2]; // optical axis in world = third row of R
    const heading = Math.atan2(-axis[1], axis[0]); // SVG y runs down
    const [sx, sy] = plan.pt(clamp(cx, 0, state.site.width_m), clamp(cy, 0, state.site.length_m));
    const s = 11 * px;
    const group = svg('g', { class: 'camera', transform: `translate(${sx} ${sy}) rotate(${(heading * 180) / Math.PI})` }, plan.layers.footprints);
    svg('title', {}, group, `Camera ${camera.name} at x ${cx.toFixed(2)} m, y ${cy.toFixed(2)} m, height ${cameraHeight(camera).toFixed(2)} m`);
    svg('path', { class: 'camera-mark', d: `M${s} 0L${-s * 0.8} ${s * 0.8}L${-s * 0.8} ${-s * 0.8}Z` }, group);
    plan.label(plan.layers.footprints, camera.name, sx, sy, s + 4 * px, { class: 'label' });
  }
}

function cameraHeight(camera) {
  return cameraCentre(camera)[2];
}

function drawObjects() {
  const px = plan.px;
  for (const object of state.objects.values()) {
    if (object.trail.length > 1) {
      svg('polyline', { class: 'trail', points: plan.points(object.trail.map((fix) => [fix.x, fix.y])) }, plan.layers.trails);
      for (const fix of object.trail.slice(0, -1)) {
        const [sx, sy] = plan.pt(fix.x, fix.y);
        svg('circle', { class: 'trail-fix', cx: sx, cy: sy, r: 2.5 * px }, plan.layers.trails);
      }
    }
    const location = object.location;
    if (!location) continue;
    const [sx, sy] = plan.pt(location.x, location.y);
    const source = location.source || 'rfid';
    const group = svg(
      'g',
      {
        class: `object source-${source}`,
        'data-object': object.id,
        'data-x': location.x,
        'data-y': location.y,
        'data-source': source,
      },
      plan.layers.objects,
    );
    svg('title', {}, group, `${object.name}: x ${location.x.toFixed(2)} m, y ${location.y.toFixed(2)} m, ± ${location.error_m.toFixed(2)} m, from ${SOURCE_NAMES[source] ?? source}`);
    if (Number.isFinite(location.error_m) && location.error_m > 0) {
      svg('circle', { class: 'uncertainty', cx: sx, cy: sy, r: plan.len(location.error_m) }, group);
    }
    const s = 7 * px;
    if (source === 'depth') {
      svg('rect', { class: 'marker', x: sx - s, y: sy - s, width: 2 * s, height: 2 * s }, group);
    } else if (source === 'rgb') {
      svg('path', { class: 'marker', d: `M${sx} ${sy - s * 1.35}L${sx + s * 1.35} ${sy}L${sx} ${sy + s * 1.35}L${sx - s * 1.35} ${sy}Z` }, group);
    } else {
      svg('circle', { class: 'marker', cx: sx, cy: sy, r: s }, group);
    }
    plan.label(group, object.name, sx, sy, s * 1.35 + 3 * px, { class: 'name' });
  }
}

/** The plan is a picture: its accessible name sums up what it shows; the tables hold the data. */
function describePlan() {
  if (!state.site) return;
  const located = [...state.objects.values()].filter((object) => object.location);
  const { zones, landmarks } = state.features;
  const named = (things, noun) => (things.length ? `${counted(things.length, noun)} (${things.map((thing) => thing.name).join(', ')}), ` : '');
  plan.root.setAttribute(
    'aria-label',
    `Floor plan of ${state.site.name}, ${state.site.width_m} by ${state.site.length_m} metres: ` +
      named(zones, 'zone') +
      named(landmarks, 'landmark') +
      `${counted(state.readers.length, 'reader')}, ${counted(state.points.length, 'reference point')}, ${counted(state.cameras.length, 'camera')}, ` +
      `${counted(located.length, 'located object')}. The objects table lists their positions.`,
  );
}

let redrawPending = false;
function scheduleRedraw() {
  if (redrawPending) return;
  redrawPending = true;
  requestAnimationFrame(() => {
    redrawPending = false;
    plan.redraw();
    renderObjects();
  });
}

// --- objects -----------------------------------------------------------------------------

function applyLocation(objectId, name, location) {
  const key = String(objectId);
  let object = state.objects.get(key);
  if (!object) {
    object = { id: objectId, name: name ?? `Object ${objectId}`, location: null, trail: [] };
    state.objects.set(key, object);
  }
  if (name) object.name = name;
  if (!location) return;
  const last = object.trail[object.trail.length - 1];
  if (!last || last.x !== location.x || last.y !== location.y || last.timestamp !== location.timestamp) {
    object.trail.push({ x: location.x, y: location.y, source: location.source, timestamp: location.timestamp });
    if (object.trail.length > TRAIL_LENGTH) object.trail.shift();
  }
  object.location = location;
}

async function loadObjects(generation) {
  try {
    const objects = await api.objects(state.site.id);
    if (generation !== state.generation) return;
    const seen = new Set();
    for (const object of objects) {
      seen.add(String(object.id));
      applyLocation(object.id, object.name, object.location);
    }
    for (const key of [...state.objects.keys()]) if (!seen.has(key)) state.objects.delete(key);
    $('objects-message').textContent = '';
    scheduleRedraw();
  } catch (error) {
    $('objects-message').className = 'message error';
    $('objects-message').textContent = error.message;
  }
}

function renderObjects() {
  const now = Date.now();
  const objects = [...state.objects.values()].sort((a, b) => a.name.localeCompare(b.name));
  $('object-rows').replaceChildren(
    ...(objects.length === 0
      ? [html('tr', {}, html('td', { colspan: 6, class: 'empty' }, 'No objects in this site.'))]
      : objects.map((object) => {
          const l = object.location;
          return html(
            'tr',
            { 'data-object': object.id },
            html('th', { scope: 'row' }, object.name),
            html('td', { class: 'num' }, l ? l.x.toFixed(2) : '—'),
            html('td', { class: 'num' }, l ? l.y.toFixed(2) : '—'),
            html('td', { class: 'num' }, l && Number.isFinite(l.error_m) ? l.error_m.toFixed(2) : '—'),
            html('td', {}, l ? html('span', { class: `badge source-${l.source}` }, SOURCE_NAMES[l.source] ?? l.source) : 'not seen'),
            html('td', {}, l ? ago(l.timestamp, now) : '—'),
          );
        })),
  );
}

// --- cameras -----------------------------------------------------------------------------

function renderCameras() {
  state.cameraViews.clear();
  const cards = state.cameras.map((camera) => {
    const view = new CameraView(camera);
    state.cameraViews.set(String(camera.id), view);
    return view.element;
  });
  $('camera-cards').replaceChildren(
    ...(cards.length ? cards : [html('p', { class: 'empty' }, 'No cameras in this site.')]),
  );
}

/**
 * Shows each camera's newest processed frame at once: the stream only carries frames made after
 * the page connected, so a camera between frames would otherwise say "No frame yet".
 */
async function loadLatestFrames(generation) {
  await Promise.all(
    state.cameras.map(async (camera) => {
      let frame;
      try {
        frame = await api.latestFrame(camera.id);
      } catch {
        return; // the card keeps waiting for the stream
      }
      const view = state.cameraViews.get(String(camera.id));
      if (!frame || !view || generation !== state.generation) return;
      // A frame event may have overtaken the answer.
      if (!view.frame || view.frame.frame_id < frame.frame_id) view.showFrame(frame, objectNames());
    }),
  );
}

function objectNames() {
  return new Map([...state.objects.values()].map((object) => [String(object.id), object.name]));
}

// --- devices -----------------------------------------------------------------------------

async function loadDevices(generation) {
  if (!state.site) return;
  try {
    const devices = await api.devices(state.site.id);
    if (generation !== state.generation) return;
    const now = Date.now();
    $('device-rows').replaceChildren(
      ...(devices.length === 0
        ? [html('tr', {}, html('td', { colspan: 5, class: 'empty' }, 'No devices: readings arrive through the API.'))]
        : devices.flatMap((device) => [
            html(
              'tr',
              { 'data-device': device.id },
              html('th', { scope: 'row' }, device.name, html('span', { class: 'hint' }, device.kind)),
              html('td', {}, html('span', { class: `badge status-${device.status}` }, device.status)),
              html('td', { class: 'num' }, Number.isFinite(device.reads_per_s) ? device.reads_per_s.toFixed(1) : '—'),
              html('td', { class: 'num' }, device.reads_total ?? '—'),
              html('td', {}, ago(device.last_report_at, now)),
            ),
            // The error is a sentence: a row of its own gives it the table's width, where a
            // column would squeeze it and push the last columns off a phone's screen.
            device.last_error
              ? html('tr', { class: 'device-error', 'data-device-error': device.id }, html('td', { colspan: 5, class: 'hint' }, `${device.name}: ${device.last_error}`))
              : null,
          ].filter(Boolean))),
    );
    $('devices-message').textContent = '';
  } catch (error) {
    $('devices-message').className = 'message error';
    $('devices-message').textContent = error.message;
  }
}

// --- live stream -------------------------------------------------------------------------

let countdownTimer = null;

function showConnection({ state: connection, retryInMs }) {
  const indicator = $('connection');
  indicator.dataset.state = connection;
  clearInterval(countdownTimer);
  $('reconnect').hidden = connection !== 'closed';
  if (connection === 'open') {
    $('connection-text').textContent = 'Live';
  } else if (connection === 'connecting') {
    $('connection-text').textContent = 'Connecting…';
  } else {
    const until = Date.now() + retryInMs;
    const tell = () => {
      const seconds = Math.max(0, Math.ceil((until - Date.now()) / 1000));
      $('connection-text').textContent = `Disconnected: retrying in ${seconds} s`;
    };
    tell();
    countdownTimer = setInterval(tell, 1000);
  }
}

function onEvent(event) {
  if (event.type === 'location') {
    applyLocation(event.object_id, event.name, {
      x: event.x,
      y: event.y,
      z: event.z,
      error_m: event.error_m,
      source: event.source,
      timestamp: event.timestamp,
      frame_id: event.frame_id,
    });
    scheduleRedraw();
  } else if (event.type === 'frame') {
    const view = state.cameraViews.get(String(event.camera_id));
    if (view) view.showFrame(event, objectNames());
  }
}

function startStream() {
  if (state.stream) state.stream.stop();
  const generation = state.generation;
  state.stream = new LiveStream(api.streamUrl(state.site.id), {
    onEvent: (event) => {
      if (generation === state.generation) onEvent(event);
    },
    onState: (connection) => {
      if (generation !== state.generation) return;
      showConnection(connection);
      // Anything sent while we were away is only in the server's state: reload it.
      if (connection.state === 'open') {
        loadObjects(generation);
        loadDevices(generation);
      }
    },
  });
}

$('reconnect').addEventListener('click', () => {
  if (state.site) startStream();
});

// --- site --------------------------------------------------------------------------------

async function selectSite(site) {
  state.generation += 1;
  const generation = state.generation;
  if (state.stream) state.stream.stop();
  state.stream = null;
  clearInterval(state.devicesTimer);
  state.site = site;
  state.objects.clear();
  state.readers = [];
  state.points = [];
  state.cameras = [];
  state.features = planFeatures(null);
  if (!site) {
    $('site-summary').innerHTML = '';
    $('site-summary').append('No sites yet. ', html('a', { href: '/survey' }, 'Create one on the survey page.'));
    showConnection({ state: 'closed', retryInMs: 0 });
    $('connection-text').textContent = 'No site';
    $('reconnect').hidden = true;
    return;
  }
  plan.setSite(site);
  const [readers, fingerprints, cameras, floorplan] = await Promise.allSettled([
    api.readers(site.id),
    api.fingerprints(site.id),
    api.cameras(site.id),
    api.floorplan(site.id),
  ]);
  if (generation !== state.generation) return;
  const problems = [];
  if (readers.status === 'fulfilled') state.readers = readers.value;
  else problems.push(`Readers: ${readers.reason.message}`);
  if (fingerprints.status === 'fulfilled') {
    const unique = new Map();
    for (const fp of fingerprints.value) unique.set(`${fp.x},${fp.y}`, { x: fp.x, y: fp.y });
    state.points = [...unique.values()];
  } else {
    problems.push(`Reference points: ${fingerprints.reason.message}`);
  }
  if (floorplan.status === 'fulfilled') state.features = planFeatures(floorplan.value);
  else problems.push(`Floor plan: ${floorplan.reason.message}`);
  $('site-message').textContent = problems.join(' ');
  if (cameras.status === 'fulfilled') {
    state.cameras = cameras.value;
    renderCameras();
    // Names for the detections first, then the frames.
    loadObjects(generation).then(() => loadLatestFrames(generation));
  } else {
    $('camera-cards').replaceChildren(html('p', { class: 'message error' }, `Cameras: ${cameras.reason.message}`));
  }
  $('site-summary').textContent =
    `${site.width_m} m × ${site.length_m} m, ${counted(state.readers.length, 'reader')}, ` +
    `${counted(state.points.length, 'reference point')}, ${counted(state.cameras.length, 'camera')}, delta ${deltaOf(site).text}.`;
  scheduleRedraw();
  startStream();
  loadDevices(generation);
  state.devicesTimer = setInterval(() => {
    if (!document.hidden) loadDevices(generation);
  }, DEVICE_POLL_MS);
}

const clamp = (value, low, high) => Math.min(high, Math.max(low, value));

// Ages in the objects table stay current between events.
setInterval(() => {
  if (state.objects.size) renderObjects();
}, 5000);

siteChooser($('site-select'), (site) => selectSite(site))().catch((error) => {
  $('site-message').textContent = error.message;
});
