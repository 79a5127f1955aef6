// One camera's latest frame: the image (when the server has it) under a canvas of the camera's
// pixel size, with RoS1, RoS2 and detection boxes drawn in image coordinates, the per-stage
// timings, and a text list of the detections for screen readers.

import { api } from './api.js';
import { html, millis } from './format.js';

// Bright strokes over a black outline read on any image; dashes tell the boxes apart without colour.
const BOXES = {
  ros1: { colour: '#ffd400', dash: [10, 6], width: 3, label: 'RoS1' },
  ros2: { colour: '#00e5ff', dash: [3, 5], width: 3, label: 'RoS2' },
  detection: { colour: '#39ff14', dash: [], width: 5, label: '' },
};
const STAGES = ['decode', 'rfid', 'depth', 'hog', 'total'];

export class CameraView {
  constructor(camera) {
    this.camera = camera;
    this.frame = null;
    this.image = null;
    this.loading = false;
    this.wantedFrameId = null;
    this.canvas = html('canvas', { width: camera.width, height: camera.height, role: 'img', 'aria-label': `Latest frame of ${camera.name}` });
    this.caption = html('p', { class: 'hint', 'aria-live': 'off' }, 'No frame yet.');
    this.timings = html('dl', { class: 'stats' });
    this.detections = html('ul', { class: 'detections' });
    this.element = html(
      'article',
      { class: 'camera-card', 'data-camera': camera.id },
      html('h3', {}, camera.name),
      html('div', { class: 'frame-view' }, this.canvas),
      this.caption,
      this.timings,
      this.detections,
    );
    this.paint();
  }

  /** Shows a "frame" event; `names` maps object id -> name. */
  showFrame(event, names) {
    this.frame = event;
    this.names = names;
    this.image = null;
    this.caption.textContent = `Frame ${event.frame_id}: ${event.detections.length} ${event.detections.length === 1 ? 'detection' : 'detections'}.`;
    this.timings.replaceChildren(
      ...STAGES.map((stage) =>
        html('div', {}, html('dt', {}, stage), html('dd', { 'data-stage': stage }, millis(event.timings_ms ? event.timings_ms[stage] : NaN))),
      ),
    );
    this.detections.replaceChildren(
      ...event.detections.map((d) =>
        html(
          'li',
          {},
          `${names.get(String(d.object_id)) ?? `Object ${d.object_id}`}: x ${fixed(d.x)} m, y ${fixed(d.y)} m, z ${fixed(d.z)} m from ${d.source}, score ${fixed(d.score)}`,
        ),
      ),
    );
    this.paint();
    this.loadImage(event.frame_id);
  }

  /** Fetches the frame's image; while one is loading only the newest frame is fetched next. */
  loadImage(frameId) {
    this.wantedFrameId = frameId;
    if (this.loading) return;
    this.loading = true;
    const image = new Image();
    image.decoding = 'async';
    const done = () => {
      this.loading = false;
      if (this.wantedFrameId !== frameId) this.loadImage(this.wantedFrameId);
    };
    image.onload = () => {
      if (this.frame && this.frame.frame_id === frameId) {
        this.image = image;
        this.paint();
      }
      done();
    };
    image.onerror = () => done();
    api.frameImage(this.camera.id, frameId).then(
      (blob) => {
        const url = URL.createObjectURL(blob);
        const release = () => URL.revokeObjectURL(url);
        image.addEventListener('load', release, { once: true });
        image.addEventListener('error', release, { once: true });
        image.src = url;
      },
      () => done(),
    );
  }

  paint() {
    const { width, height } = this.camera;
    const context = this.canvas.getContext('2d');
    context.save();
    context.fillStyle = '#1a1a1a';
    context.fillRect(0, 0, width, height);
    if (this.image) {
      context.drawImage(this.image, 0, 0, width, height);
    } else {
      context.fillStyle = '#bdbdbd';
      context.font = `${Math.round(height / 20)}px system-ui, sans-serif`;
      context.textAlign = 'center';
      context.fillText(this.frame ? 'no image for this frame' : 'waiting for a frame', width / 2, height / 2);
    }
    if (this.frame) {
      const scale = Math.max(1, width / 640);
      for (const detection of this.frame.detections) {
        if (detection.ros1) drawBox(context, detection.ros1, BOXES.ros1, scale);
        if (detection.ros2) drawBox(context, detection.ros2, BOXES.ros2, scale);
      }
      for (const detection of this.frame.detections) {
        if (!detection.bbox) continue;
        drawBox(context, detection.bbox, BOXES.detection, scale);
        const name = this.names.get(String(detection.object_id)) ?? `object ${detection.object_id}`;
        label(context, detection.bbox, `${name} ${fixed(detection.score)}`, scale);
      }
    }
    context.restore();
  }
}

function drawBox(context, box, style, scale) {
  context.lineJoin = 'miter';
  context.setLineDash([]);
  context.strokeStyle = '#000';
  context.lineWidth = (style.width + 3) * scale;
  context.strokeRect(box.x, box.y, box.w, box.h);
  context.setLineDash(style.dash.map((d) => d * scale));
  context.strokeStyle = style.colour;
  context.lineWidth = style.width * scale;
  context.strokeRect(box.x, box.y, box.w, box.h);
  context.setLineDash([]);
}

function label(context, box, text, scale) {
  const size = 16 * scale;
  context.font = `700 ${size}px system-ui, sans-serif`;
  context.textAlign = 'left';
  const width = context.measureText(text).width + 8 * scale;
  const top = box.y - size - 6 * scale >= 0 ? box.y - size - 6 * scale : box.y + box.h;
  context.fillStyle = '#000';
  context.fillRect(box.x, top, width, size + 6 * scale);
  context.fillStyle = '#39ff14';
  context.fillText(text, box.x + 4 * scale, top + size);
}

const fixed = (value) => (Number.isFinite(value) ? value.toFixed(2) : '—');
