// Teaching the detectors from live frames. On a camera card, "Draw a box" holds the latest frame
// and lets the operator draw a box on it with the mouse (or the keyboard: arrow keys move it,
// Shift + arrow keys resize it, Enter sends it, Escape stops), pick the object and the label,
// and store the box as a sample. Below the cameras, the crops the server proposed around
// confident RFID fixes are shown as thumbnails with Accept and Reject buttons.
//
// It keeps to itself: it reads the chosen site from the page's site selector, finds the camera
// cards the dashboard renders, and follows the site's frames on a stream of its own.

import { ApiError, api, authHeaders, request } from './api.js';
import { ago, html } from './format.js';
import { LiveStream } from './stream.js';

const LABELS = ['frontal', 'side', 'negative'];
const STEP_PX = 4;
const MIN_SIDE_PX = 4;
const PROPOSAL_REFRESH_MS = 3000;
const BOX_STYLE = { colour: '#ff2bd6', dash: [8, 4], width: 3 };

const state = {
  siteId: null,
  generation: 0,
  cameras: new Map(),
  latestFrame: new Map(),
  objects: [],
  tools: new Map(),
  stream: null,
  thumbnails: new Map(),
  refreshing: false,
};

const $ = (id) => document.getElementById(id);
const objectPath = (objectId) => `/api/v1/objects/${encodeURIComponent(objectId)}`;

function objectName(objectId) {
  const object = state.objects.find((candidate) => String(candidate.id) === String(objectId));
  return object ? object.name : `object ${objectId}`;
}

function countsText(counts) {
  const fromFrames = counts.from_frames
    ? counts.from_frames.drawn + counts.from_frames.proposal + counts.from_frames.heard_elsewhere
    : 0;
  return `${counts.frontal} frontal, ${counts.side} side, ${counts.negative} negative (${fromFrames} from frames)`;
}

/** Loads an image blob the way the dashboard does: an <img src> could not send the token. */
async function imageFrom(path) {
  const response = await fetch(path, { headers: authHeaders() });
  if (!response.ok) throw new ApiError(response.status, response.statusText, `no image at ${path}`);
  const url = URL.createObjectURL(await response.blob());
  const image = new Image();
  await new Promise((resolve, reject) => {
    image.onload = resolve;
    image.onerror = () => reject(new ApiError(0, 'Bad image', `the image at ${path} does not decode`));
    image.src = url;
  });
  return { image, url };
}

// --- drawing a box on a camera card ----------------------------------------------------------

class TeachTool {
  constructor(card, camera) {
    this.card = card;
    this.camera = camera;
    this.frameId = null;
    this.image = null;
    this.box = null;
    this.dragFrom = null;
    const id = `teach-${camera.id}`;
    this.overlay = html('canvas', {
      class: 'teach-overlay',
      width: camera.width,
      height: camera.height,
      tabindex: 0,
      role: 'img',
      'aria-label': `Frame of ${camera.name} for teaching`,
      hidden: true,
      'data-teach-overlay': camera.id,
      'aria-describedby': `${id}-help`,
    });
    this.toggle = html('button', { type: 'button', class: 'secondary', 'aria-pressed': 'false', 'data-teach-toggle': camera.id }, 'Draw a box');
    this.objectSelect = html('select', { id: `${id}-object`, 'data-teach-object': camera.id });
    this.labelSelect = html(
      'select',
      { id: `${id}-label`, 'data-teach-label': camera.id },
      ...LABELS.map((label) => html('option', { value: label }, label)),
    );
    this.send = html('button', { type: 'button', disabled: true, 'data-teach-send': camera.id }, 'Add sample');
    this.help = html(
      'p',
      { class: 'hint', id: `${id}-help`, hidden: true },
      'Drag on the frame to draw a box, or use the arrow keys to move it and Shift with the arrow keys to resize it; Enter adds the sample, Escape stops.',
    );
    this.status = html('p', { class: 'message', role: 'status', 'data-teach-status': camera.id });
    this.retry = html('button', { type: 'button', class: 'secondary', hidden: true }, 'Use the latest frame');
    this.element = html(
      'div',
      { class: 'teach-tools' },
      this.toggle,
      html('div', { class: 'field' }, html('label', { for: `${id}-object` }, 'Object'), this.objectSelect),
      html('div', { class: 'field' }, html('label', { for: `${id}-label` }, 'Label'), this.labelSelect),
      this.send,
      this.retry,
    );
    this.toggle.addEventListener('click', () => (this.frameId === null ? this.hold() : this.stop()));
    this.send.addEventListener('click', () => this.submit());
    this.retry.addEventListener('click', () => this.hold({ keepBox: true }));
    this.overlay.addEventListener('pointerdown', (event) => this.pointerDown(event));
    this.overlay.addEventListener('pointermove', (event) => this.pointerMove(event));
    this.overlay.addEventListener('pointerup', (event) => this.pointerUp(event));
    this.overlay.addEventListener('keydown', (event) => this.keyDown(event));
    this.attach();
    this.fillObjects();
  }

  /**
   * Puts the tools under the card's frame (again, if re-rendered), and the overlay over the
   * frame only while a frame is held: the card's own canvas stays its only picture otherwise.
   */
  attach() {
    const view = this.card.querySelector('.frame-view');
    if (view && this.frameId !== null && this.overlay.parentElement !== view) view.append(this.overlay);
    if (!this.element.isConnected) {
      const after = view ?? this.card.lastElementChild;
      after.after(this.element, this.help, this.status);
    }
  }

  fillObjects() {
    const previous = this.objectSelect.value;
    this.objectSelect.replaceChildren(
      ...(state.objects.length === 0
        ? [html('option', { value: '' }, 'No objects')]
        : state.objects.map((object) => html('option', { value: String(object.id) }, object.name))),
    );
    if (state.objects.some((object) => String(object.id) === previous)) this.objectSelect.value = previous;
    this.updateSend();
  }

  say(text, kind = '') {
    this.status.className = `message ${kind}`.trim();
    this.status.textContent = text;
  }

  /** Holds the camera's latest frame and shows it for drawing. */
  async hold({ keepBox = false } = {}) {
    const frameId = state.latestFrame.get(String(this.camera.id));
    this.retry.hidden = true;
    if (frameId === undefined) {
      this.say('No frame from this camera yet: wait for one.', 'error');
      return;
    }
    try {
      const { image, url } = await imageFrom(
        `/api/v1/cameras/${encodeURIComponent(this.camera.id)}/frames/${encodeURIComponent(frameId)}/rgb`,
      );
      URL.revokeObjectURL(url);
      this.image = image;
    } catch (error) {
      this.say(`Frame ${frameId}: ${error.message}`, 'error');
      return;
    }
    this.frameId = frameId;
    if (!keepBox) this.box = null;
    this.attach();
    this.overlay.hidden = false;
    this.help.hidden = false;
    this.overlay.dataset.frame = String(frameId);
    this.toggle.textContent = 'Stop drawing';
    this.toggle.setAttribute('aria-pressed', 'true');
    this.say(`Frame ${frameId} held: draw a box on it.`);
    this.paint();
    this.overlay.focus();
  }

  stop() {
    this.frameId = null;
    this.image = null;
    this.box = null;
    this.dragFrom = null;
    this.overlay.hidden = true;
    this.overlay.remove();
    this.help.hidden = true;
    this.retry.hidden = true;
    this.toggle.textContent = 'Draw a box';
    this.toggle.setAttribute('aria-pressed', 'false');
    this.updateSend();
    this.toggle.focus();
  }

  /** The pointer's position in the camera's pixels. */
  pixel(event) {
    const rect = this.overlay.getBoundingClientRect();
    const x = ((event.clientX - rect.left) * this.camera.width) / rect.width;
    const y = ((event.clientY - rect.top) * this.camera.height) / rect.height;
    return { x: clamp(Math.round(x), 0, this.camera.width), y: clamp(Math.round(y), 0, this.camera.height) };
  }

  pointerDown(event) {
    if (this.frameId === null || event.button !== 0) return;
    event.preventDefault();
    this.overlay.focus();
    this.overlay.setPointerCapture(event.pointerId);
    this.dragFrom = this.pixel(event);
    this.box = { x: this.dragFrom.x, y: this.dragFrom.y, width: 0, height: 0 };
    this.paint();
  }

  pointerMove(event) {
    if (!this.dragFrom) return;
    const to = this.pixel(event);
    this.box = {
      x: Math.min(this.dragFrom.x, to.x),
      y: Math.min(this.dragFrom.y, to.y),
      width: Math.abs(to.x - this.dragFrom.x),
      height: Math.abs(to.y - this.dragFrom.y),
    };
    this.paint();
  }

  pointerUp(event) {
    if (!this.dragFrom) return;
    this.pointerMove(event);
    this.dragFrom = null;
    if (this.box.width < MIN_SIDE_PX || this.box.height < MIN_SIDE_PX) this.box = null;
    this.paint();
  }

  keyDown(event) {
    if (this.frameId === null) return;
    const moves = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
    if (event.key === 'Enter') {
      event.preventDefault();
      this.submit();
    } else if (event.key === 'Escape') {
      event.preventDefault();
      this.stop();
    } else if (moves[event.key]) {
      event.preventDefault();
      const [dx, dy] = moves[event.key];
      const { width, height } = this.camera;
      if (!this.box) {
        // A box of the detector's usual 2:5 shape in the middle, to move and resize from.
        const h = Math.round(height / 3);
        const w = Math.round(h * 0.4);
        this.box = { x: Math.round((width - w) / 2), y: Math.round((height - h) / 2), width: w, height: h };
      } else if (event.shiftKey) {
        this.box.width = clamp(this.box.width + dx * STEP_PX, MIN_SIDE_PX, width - this.box.x);
        this.box.height = clamp(this.box.height + dy * STEP_PX, MIN_SIDE_PX, height - this.box.y);
      } else {
        this.box.x = clamp(this.box.x + dx * STEP_PX, 0, width - this.box.width);
        this.box.y = clamp(this.box.y + dy * STEP_PX, 0, height - this.box.height);
      }
      this.paint();
    }
  }

  updateSend() {
    this.send.disabled = this.frameId === null || !this.box || !this.objectSelect.value;
  }

  paint() {
    const context = this.overlay.getContext('2d');
    const { width, height } = this.camera;
    context.fillStyle = '#000';
    context.fillRect(0, 0, width, height);
    if (this.image) context.drawImage(this.image, 0, 0, width, height);
    if (this.box) {
      const { x, y, width: w, height: h } = this.box;
      const scale = Math.max(1, width / 640);
      context.setLineDash([]);
      context.strokeStyle = '#000';
      context.lineWidth = (BOX_STYLE.width + 3) * scale;
      context.strokeRect(x, y, w, h);
      context.setLineDash(BOX_STYLE.dash.map((d) => d * scale));
      context.strokeStyle = BOX_STYLE.colour;
      context.lineWidth = BOX_STYLE.width * scale;
      context.strokeRect(x, y, w, h);
      context.setLineDash([]);
    }
    const where = this.box
      ? `a box ${this.box.width} by ${this.box.height} pixels at ${this.box.x}, ${this.box.y}`
      : 'no box yet';
    this.overlay.setAttribute('aria-label', `Frame ${this.frameId ?? ''} of ${this.camera.name} for teaching, ${where}`);
    this.overlay.dataset.box = this.box ? `${this.box.x},${this.box.y},${this.box.width},${this.box.height}` : '';
    this.updateSend();
  }

  async submit() {
    if (this.frameId === null || !this.box) {
      this.say('Draw a box first.', 'error');
      return;
    }
    const objectId = this.objectSelect.value;
    if (!objectId) {
      this.say('Choose the object the box shows.', 'error');
      return;
    }
    const label = this.labelSelect.value;
    const path = `/api/v1/cameras/${encodeURIComponent(this.camera.id)}/frames/${encodeURIComponent(this.frameId)}/samples`;
    this.send.disabled = true;
    try {
      const counts = await request(path, { method: 'POST', json: { object: Number(objectId), label, box: this.box } });
      this.say(`Added a ${label} sample of ${objectName(objectId)}: ${countsText(counts)}.`, 'ok');
      this.box = null;
      this.paint();
    } catch (error) {
      this.say(error.message, 'error');
      // The server keeps only a camera's latest images: offer the same box on a newer frame.
      if (error.status === 422 && /^frame:/.test(error.message)) this.retry.hidden = false;
    } finally {
      this.updateSend();
    }
  }
}

// --- proposals -------------------------------------------------------------------------------

function panel() {
  return $('teach-panel');
}

function buildPanel() {
  const section = panel();
  if (!section || section.childElementCount) return;
  section.append(
    html('h2', { id: 'teach-heading' }, 'Proposed samples'),
    html(
      'p',
      { class: 'hint' },
      'When an object’s tag is heard clearly and the camera’s depth shows exactly one thing of its size there, its crop is proposed here. Accept it as a training sample, or reject it.',
    ),
    html('div', { id: 'proposal-groups' }),
    html('p', { id: 'proposals-message', class: 'message', role: 'status' }),
  );
}

async function thumbnail(proposal) {
  const cached = state.thumbnails.get(proposal.id);
  if (cached) return cached;
  const { url } = await imageFrom(proposal.image_url);
  state.thumbnails.set(proposal.id, url);
  return url;
}

function forgetThumbnails(keep) {
  for (const [id, url] of state.thumbnails) {
    if (!keep.has(id)) {
      URL.revokeObjectURL(url);
      state.thumbnails.delete(id);
    }
  }
}

async function decide(proposal, accept, button) {
  const path = `${objectPath(proposal.object_id)}/proposals/${encodeURIComponent(proposal.id)}`;
  button.disabled = true;
  const message = $('proposals-message');
  try {
    if (accept) {
      const counts = await request(`${path}/accept`, { method: 'POST' });
      message.className = 'message ok';
      message.textContent = `Accepted as a ${proposal.view} sample of ${objectName(proposal.object_id)}: ${countsText(counts)}.`;
    } else {
      await request(path, { method: 'DELETE' });
      message.className = 'message ok';
      message.textContent = `Rejected the proposal of ${objectName(proposal.object_id)}.`;
    }
  } catch (error) {
    message.className = 'message error';
    message.textContent = error.message;
  }
  await refreshProposals();
}

function proposalItem(proposal, url) {
  const name = objectName(proposal.object_id);
  const camera = state.cameras.get(String(proposal.camera_id));
  const accept = html('button', { type: 'button', 'data-accept': proposal.id }, `Accept as ${proposal.view}`);
  const reject = html('button', { type: 'button', class: 'secondary', 'data-reject': proposal.id }, 'Reject');
  accept.addEventListener('click', () => decide(proposal, true, accept));
  reject.addEventListener('click', () => decide(proposal, false, reject));
  return html(
    'li',
    { 'data-proposal': proposal.id },
    html('img', { src: url, alt: `Proposed ${proposal.view} view of ${name}, ${proposal.box.width} by ${proposal.box.height} pixels` }),
    html('p', { class: 'hint' }, `${camera ? camera.name : `camera ${proposal.camera_id}`}, frame ${proposal.frame_id}, ${ago(proposal.captured_at)}`),
    html('div', { class: 'actions' }, accept, reject),
  );
}

async function refreshProposals() {
  const generation = state.generation;
  if (!panel() || state.siteId === null || state.refreshing) return;
  state.refreshing = true;
  try {
    // Objects made since the site was loaded can be taught too.
    const objects = await api.objects(state.siteId);
    if (generation !== state.generation) return;
    state.objects = objects;
    for (const tool of state.tools.values()) tool.fillObjects();
    const groups = [];
    const seen = new Set();
    for (const object of state.objects) {
      const proposals = await request(`${objectPath(object.id)}/proposals`);
      if (generation !== state.generation) return;
      if (proposals.length === 0) continue;
      const items = [];
      for (const proposal of proposals) {
        seen.add(proposal.id);
        try {
          items.push(proposalItem(proposal, await thumbnail(proposal)));
        } catch {
          // Accepted or rejected elsewhere in the meantime: the next refresh drops it.
        }
      }
      groups.push(
        html(
          'section',
          { class: 'proposal-group', 'data-object': object.id },
          html('h3', {}, `${object.name}: ${proposals.length} pending`),
          html('ul', { class: 'proposal-list' }, items),
        ),
      );
    }
    if (generation !== state.generation) return;
    forgetThumbnails(seen);
    $('proposal-groups').replaceChildren(
      ...(groups.length ? groups : [html('p', { class: 'empty' }, 'No proposals pending.')]),
    );
  } catch (error) {
    $('proposals-message').className = 'message error';
    $('proposals-message').textContent = error.message;
  } finally {
    state.refreshing = false;
  }
}

// --- the site and its cameras ----------------------------------------------------------------

async function loadSite(siteId) {
  state.generation += 1;
  const generation = state.generation;
  state.siteId = siteId;
  state.cameras.clear();
  state.latestFrame.clear();
  state.tools.clear();
  state.objects = [];
  if (state.stream) state.stream.stop();
  state.stream = null;
  if (!siteId) return;
  const [cameras, objects] = await Promise.all([api.cameras(siteId), api.objects(siteId)]);
  if (generation !== state.generation) return;
  for (const camera of cameras) state.cameras.set(String(camera.id), camera);
  state.objects = objects;
  state.stream = new LiveStream(api.streamUrl(siteId), {
    onEvent: (event) => {
      if (generation === state.generation && event.type === 'frame') {
        state.latestFrame.set(String(event.camera_id), event.frame_id);
      }
    },
    onState: () => {},
  });
  attachTools();
  refreshProposals();
}

/** Gives every camera card of the current site its tools, once. */
function attachTools() {
  for (const card of document.querySelectorAll('#camera-cards .camera-card[data-camera]')) {
    const camera = state.cameras.get(card.dataset.camera);
    if (!camera) continue;
    const existing = state.tools.get(card.dataset.camera);
    if (existing && existing.card === card) {
      existing.attach();
      continue;
    }
    state.tools.set(card.dataset.camera, new TeachTool(card, camera));
  }
}

/** The dashboard re-renders the cards when a site is chosen: follow it. */
function follow() {
  const select = $('site-select');
  const siteId = select && select.value ? select.value : null;
  if (siteId !== state.siteId) {
    loadSite(siteId).catch((error) => {
      const message = $('proposals-message');
      if (message) {
        message.className = 'message error';
        message.textContent = error.message;
      }
    });
  } else {
    attachTools();
  }
}

const clamp = (value, low, high) => Math.min(high, Math.max(low, value));

buildPanel();
const cards = $('camera-cards');
if (cards) new MutationObserver(follow).observe(cards, { childList: true });
follow();
setInterval(() => {
  if (!document.hidden) refreshProposals();
}, PROPOSAL_REFRESH_MS);
