// The survey grid on the floor plan: one focusable button per reference point, marked done or
// missing, operated by pointer or keyboard (arrow keys move, Enter or Space captures).

import { svg } from './floorplan.js';
import { gridPoints } from './geometry.js';

export const pointKey = (x, y) => `${x.toFixed(3)},${y.toFixed(3)}`;

/** Fingerprints within this fraction of a cell of a grid point count as that point. */
const MATCH_FRACTION = 0.25;

export class SurveyGrid {
  /**
   * `plan` is a FloorPlan with role "group"; `onActivate(point)` runs when a point is chosen.
   */
  constructor(plan, { onActivate }) {
    this.plan = plan;
    this.onActivate = onActivate;
    this.points = [];
    this.fingerprints = [];
    this.readers = [];
    this.cellM = 0.4;
    this.activeKey = null;
    this.transient = new Map(); // point key -> "recording" | "failed"
    plan.onDraw(() => this.draw());
    plan.root.addEventListener('keydown', (event) => this.keydown(event));
    plan.root.addEventListener('click', (event) => {
      const element = event.target.closest('.survey-point');
      if (!element) return;
      const point = this.byKey(element.getAttribute('data-focus-key'));
      if (point) this.activate(point);
    });
  }

  update({ site, readers, fingerprints, cellM }) {
    if (site) {
      this.site = site;
    }
    if (readers) this.readers = readers;
    if (fingerprints) this.fingerprints = fingerprints;
    if (cellM !== undefined) this.cellM = cellM;
    if (!this.site) return;
    this.points = gridPoints(this.site.width_m, this.site.length_m, this.cellM).map((point) => ({
      ...point,
      key: pointKey(point.x, point.y),
    }));
    const tolerance = this.cellM * MATCH_FRACTION;
    const claimed = new Set();
    for (const point of this.points) {
      point.fingerprint = this.fingerprints.find(
        (fp) => Math.abs(fp.x - point.x) <= tolerance && Math.abs(fp.y - point.y) <= tolerance,
      );
      if (point.fingerprint) claimed.add(point.fingerprint);
    }
    this.offGrid = this.fingerprints.filter((fp) => !claimed.has(fp));
    if (!this.byKey(this.activeKey)) this.activeKey = this.points[0] ? this.points[0].key : null;
    this.plan.redraw();
  }

  byKey(key) {
    return this.points.find((point) => point.key === key);
  }

  status(point) {
    const transient = this.transient.get(point.key);
    if (transient === 'recording') return 'recording';
    if (point.fingerprint) return 'done';
    return transient === 'failed' ? 'failed' : 'missing';
  }

  setTransient(point, state) {
    if (state) this.transient.set(point.key, state);
    else this.transient.delete(point.key);
    this.plan.redraw();
  }

  counts() {
    const done = this.points.filter((point) => point.fingerprint).length;
    return { done, total: this.points.length, offGrid: this.offGrid ? this.offGrid.length : 0 };
  }

  /** The first missing point after the active one (wrapping), or null when all are done. */
  nextMissing() {
    const start = Math.max(0, this.points.findIndex((point) => point.key === this.activeKey));
    for (let i = 0; i < this.points.length; i += 1) {
      const point = this.points[(start + i) % this.points.length];
      if (!point.fingerprint && this.transient.get(point.key) !== 'recording') return point;
    }
    return null;
  }

  activate(point) {
    this.activeKey = point.key;
    this.plan.redraw();
    this.onActivate(point);
  }

  focusPoint(point) {
    this.activeKey = point.key;
    this.plan.redraw();
    const element = this.plan.root.querySelector(`[data-focus-key="${CSS.escape(point.key)}"]`);
    if (element) element.focus();
  }

  keydown(event) {
    const element = event.target.closest && event.target.closest('.survey-point');
    if (!element) return;
    const point = this.byKey(element.getAttribute('data-focus-key'));
    if (!point) return;
    if (event.key === 'Enter' || event.key === ' ') {
      event.preventDefault();
      this.activate(point);
      return;
    }
    const row = this.points.filter((p) => p.row === point.row);
    const moves = {
      ArrowRight: () => this.points.find((p) => p.row === point.row && p.column === point.column + 1),
      ArrowLeft: () => this.points.find((p) => p.row === point.row && p.column === point.column - 1),
      // World y runs up the screen, and rows count along y.
      ArrowUp: () => this.points.find((p) => p.column === point.column && p.row === point.row + 1),
      ArrowDown: () => this.points.find((p) => p.column === point.column && p.row === point.row - 1),
      Home: () => row[0],
      End: () => row[row.length - 1],
    };
    const move = moves[event.key];
    if (!move) return;
    event.preventDefault();
    const target = move();
    if (target) this.focusPoint(target);
  }

  draw() {
    const plan = this.plan;
    if (!plan.site) return;
    plan.drawGridLines(this.cellM);
    plan.drawReaders(this.readers);
    const px = plan.px;
    const cellPx = plan.len(this.cellM) / px;
    const markRadius = Math.max(4, Math.min(8, cellPx * 0.3)) * px;
    const hitSize = plan.len(this.cellM);
    for (const point of this.points) {
      const [sx, sy] = plan.pt(point.x, point.y);
      const status = this.status(point);
      const active = point.key === this.activeKey;
      const label = `Point x ${point.x} m, y ${point.y} m: ${describe(status, point)}`;
      const group = svg(
        'g',
        {
          class: `survey-point ${status}${active ? ' selected' : ''}`,
          role: 'button',
          tabindex: active ? 0 : -1,
          'aria-label': label,
          'data-focus-key': point.key,
          'data-x': point.x,
          'data-y': point.y,
          'data-status': status,
        },
        plan.layers.points,
      );
      svg('rect', { class: 'hit', x: sx - hitSize / 2, y: sy - hitSize / 2, width: hitSize, height: hitSize }, group);
      svg('circle', { class: 'ring-outer', cx: sx, cy: sy, r: markRadius + 7 * px }, group);
      svg('circle', { class: 'ring', cx: sx, cy: sy, r: markRadius + 4 * px }, group);
      svg('circle', { class: 'mark', cx: sx, cy: sy, r: status === 'done' ? markRadius + px : markRadius }, group);
      if (status === 'done') {
        const s = markRadius * 0.55;
        svg('path', { class: 'tick', d: `M${sx - s} ${sy}l${s * 0.7} ${s * 0.7} ${s * 1.3} ${-s * 1.4}` }, group);
      }
    }
    for (const fp of this.offGrid || []) {
      const [sx, sy] = plan.pt(fp.x, fp.y);
      const s = 7 * px;
      const diamond = svg(
        'path',
        { class: 'off-grid', d: `M${sx} ${sy - s}L${sx + s} ${sy}L${sx} ${sy + s}L${sx - s} ${sy}Z` },
        plan.layers.points,
      );
      svg('title', {}, diamond, `Fingerprint ${fp.id} at x ${fp.x} m, y ${fp.y} m (off the grid)`);
    }
  }
}

function describe(status, point) {
  switch (status) {
    case 'done':
      return 'done';
    case 'recording':
      return 'recording';
    case 'failed':
      return 'capture failed, press to retry';
    default:
      return point.fingerprint ? 'done' : 'missing';
  }
}
