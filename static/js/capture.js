// Recording one reference point: starts a capture on the server, follows it until the server
// has averaged the tag's readings into a fingerprint, and reports progress in the page and to
// screen readers (a live region announced at coarse steps, so it does not chatter).

import { api } from './api.js';
import { dbm, html } from './format.js';

const POLL_INTERVAL_MS = 200;
/** How long past the capture window to wait for the server to finish before giving up. */
const FINISH_GRACE_MS = 10_000;
/** The live region speaks at these fractions of the window. */
const ANNOUNCE_STEPS = [0.25, 0.5, 0.75];

export class CaptureController {
  constructor(elements, { onFinished }) {
    this.el = elements;
    this.onFinished = onFinished;
    this.running = null;
    this.lastRequest = null;
    elements.retry.addEventListener('click', () => {
      if (this.lastRequest) this.start(this.lastRequest.siteId, this.lastRequest.point, this.lastRequest.fields);
    });
  }

  get busy() {
    return this.running !== null;
  }

  /** Shows a problem that stops a capture from starting (e.g. no EPC given). */
  refuse(text) {
    this.el.panel.hidden = false;
    this.el.title.textContent = 'Capture';
    this.el.status.textContent = '';
    this.el.error.textContent = text;
    this.el.retry.hidden = true;
  }

  async start(siteId, point, fields) {
    if (this.running) return;
    this.lastRequest = { siteId, point, fields };
    const { el } = this;
    const run = { point, cancelled: false };
    this.running = run;
    el.panel.hidden = false;
    el.panel.dataset.status = 'recording';
    // On a phone the panel sits below the plan: bring it into view without moving focus.
    el.panel.scrollIntoView({ block: 'nearest', behavior: 'smooth' });
    el.title.textContent = `Capture at x ${point.x} m, y ${point.y} m`;
    el.error.textContent = '';
    el.result.replaceChildren();
    el.retry.hidden = true;
    el.progress.value = 0;
    el.progress.removeAttribute('aria-valuetext');
    el.status.textContent = `Recording for ${fields.duration_ms / 1000} s: hold the tag still at the point.`;
    this.onFinished(point, 'recording');

    let capture;
    try {
      capture = await api.startCapture(siteId, { ...fields, x: point.x, y: point.y });
    } catch (error) {
      this.fail(run, error.message);
      return;
    }
    run.id = capture.id;
    const startedAt = performance.now();
    const announced = new Set();
    while (!run.cancelled) {
      const elapsed = performance.now() - startedAt;
      const fraction = Math.min(1, elapsed / fields.duration_ms);
      if (capture.status === 'recording') {
        el.progress.value = Math.round(fraction * 100);
        const reads = capture.reads ?? 0;
        el.progress.setAttribute('aria-valuetext', `${Math.round(fraction * 100)} percent, ${reads} reads`);
        const step = ANNOUNCE_STEPS.filter((s) => fraction >= s && !announced.has(s)).pop();
        if (step !== undefined) {
          for (const s of ANNOUNCE_STEPS) if (s <= step) announced.add(s);
          el.status.textContent = `Recording: ${Math.round(step * 100)} percent, ${reads} ${reads === 1 ? 'read' : 'reads'} so far.`;
        } else if (fraction >= 1) {
          el.status.textContent = `Window over, ${reads} ${reads === 1 ? 'read' : 'reads'}: averaging…`;
        }
        if (elapsed > fields.duration_ms + FINISH_GRACE_MS) {
          this.fail(run, 'The server did not finish the capture in time.');
          return;
        }
      } else if (capture.status === 'done') {
        this.succeed(run, capture);
        return;
      } else if (capture.status === 'failed') {
        this.fail(run, failureReason(capture));
        return;
      }
      await sleep(POLL_INTERVAL_MS);
      try {
        capture = await api.capture(siteId, run.id);
      } catch (error) {
        this.fail(run, error.message);
        return;
      }
    }
  }

  succeed(run, capture) {
    const { el } = this;
    this.running = null;
    el.panel.dataset.status = 'done';
    el.progress.value = 100;
    el.progress.setAttribute('aria-valuetext', 'done');
    const reads = capture.reads ?? 0;
    el.status.textContent = `Done at x ${run.point.x} m, y ${run.point.y} m: ${reads} ${reads === 1 ? 'read' : 'reads'} averaged.`;
    if (capture.fingerprint) el.result.replaceChildren(fingerprintTable(capture.fingerprint));
    this.onFinished(run.point, 'done', capture);
  }

  fail(run, reason) {
    const { el } = this;
    this.running = null;
    el.panel.dataset.status = 'failed';
    el.progress.value = 0;
    el.progress.setAttribute('aria-valuetext', 'failed');
    el.status.textContent = `Capture at x ${run.point.x} m, y ${run.point.y} m failed.`;
    el.error.textContent = `${reason} Press “Retry this point” or choose the point again.`;
    el.retry.hidden = false;
    this.onFinished(run.point, 'failed');
  }
}

function failureReason(capture) {
  const reason = capture.error || capture.detail || capture.reason;
  if (reason) return String(reason).replace(/\.?$/, '.');
  if (!capture.reads) return 'No reading of this tag arrived during the window: is the EPC right and a reader on?';
  return 'The server could not make a fingerprint from the readings.';
}

/** A table of a fingerprint's mean RSSI per reader. */
export function fingerprintTable(fingerprint) {
  const names = Object.keys(fingerprint.rssi || {}).sort();
  const std = fingerprint.rssi_std || {};
  return html(
    'div',
    { class: 'table-wrap' },
    html(
      'table',
      { class: 'fingerprint' },
      html('caption', {}, `Fingerprint ${fingerprint.id ?? ''} at x ${fingerprint.x} m, y ${fingerprint.y} m`),
      html(
        'thead',
        {},
        html('tr', {}, html('th', { scope: 'col' }, 'Reader'), html('th', { scope: 'col', class: 'num' }, 'Mean RSSI'), html('th', { scope: 'col', class: 'num' }, 'Spread')),
      ),
      html(
        'tbody',
        {},
        names.map((name) =>
          html(
            'tr',
            {},
            html('th', { scope: 'row' }, name),
            html('td', { class: 'num', 'data-reader': name }, dbm(fingerprint.rssi[name])),
            html('td', { class: 'num' }, Number.isFinite(std[name]) ? `± ${std[name].toFixed(1)} dB` : '—'),
          ),
        ),
      ),
    ),
  );
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
