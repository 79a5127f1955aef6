// Two views of the survey so far: a per-reader RSSI heatmap and the leave-one-out error map.
// Values are written on the map too, so nothing depends on telling colours apart.

import { svg } from './floorplan.js';
import { html, inkOnViridis, viridis } from './format.js';

/** Smallest colour-scale span, dB, so that a flat survey is not stretched into noise. */
const MIN_RSSI_SPAN_DB = 10;

function legend(container, low, high, lowLabel, highLabel) {
  const stops = Array.from({ length: 9 }, (_, i) => `${viridis(i / 8)} ${(i / 8) * 100}%`).join(', ');
  container.replaceChildren(
    html('span', {}, lowLabel ?? low),
    html('span', { class: 'ramp', style: `background: linear-gradient(to right, ${stops})`, 'aria-hidden': 'true' }),
    html('span', {}, highLabel ?? high),
  );
}

export class HeatMap {
  constructor(plan, legendElement) {
    this.plan = plan;
    this.legendElement = legendElement;
    this.readers = [];
    this.fingerprints = [];
    this.readerName = null;
    this.cellM = 0.4;
    plan.onDraw(() => this.draw());
  }

  update({ readers, fingerprints, readerName, cellM }) {
    if (readers) this.readers = readers;
    if (fingerprints) this.fingerprints = fingerprints;
    if (readerName !== undefined) this.readerName = readerName;
    if (cellM !== undefined) this.cellM = cellM;
    this.plan.redraw();
  }

  draw() {
    const plan = this.plan;
    if (!plan.site) return;
    const name = this.readerName;
    const values = this.fingerprints.map((fp) => (fp.rssi ? fp.rssi[name] : null)).filter(Number.isFinite);
    let low = Math.min(...values);
    let high = Math.max(...values);
    if (!values.length) {
      low = -90;
      high = -30;
    }
    if (high - low < MIN_RSSI_SPAN_DB) {
      const middle = (high + low) / 2;
      low = middle - MIN_RSSI_SPAN_DB / 2;
      high = middle + MIN_RSSI_SPAN_DB / 2;
    }
    legend(this.legendElement, low, high, `${low.toFixed(0)} dBm`, `${high.toFixed(0)} dBm`);
    const defs = svg('defs', {}, plan.layers.heat);
    const pattern = svg('pattern', { id: `unheard-hatch-${plan.root.id || 'heat'}`, patternUnits: 'userSpaceOnUse', width: 10 * plan.px, height: 10 * plan.px, patternTransform: 'rotate(45)' }, defs);
    svg('rect', { width: 10 * plan.px, height: 10 * plan.px, fill: 'var(--floor)' }, pattern);
    svg('line', { x1: 0, y1: 0, x2: 0, y2: 10 * plan.px, stroke: 'var(--soft-line)', 'stroke-width': 4 * plan.px }, pattern);
    const size = plan.len(this.cellM);
    const showValues = size / plan.px >= 26;
    for (const fp of this.fingerprints) {
      const value = fp.rssi ? fp.rssi[name] : null;
      const heard = Number.isFinite(value);
      const t = heard ? (value - low) / (high - low) : 0;
      const [sx, sy] = plan.pt(fp.x, fp.y);
      const cell = svg(
        'rect',
        {
          class: `heat-cell${heard ? '' : ' unheard'}`,
          x: sx - size / 2,
          y: sy - size / 2,
          width: size,
          height: size,
          fill: heard ? viridis(t) : `url(#${pattern.id})`,
          'data-rssi': heard ? value : '',
        },
        plan.layers.heat,
      );
      svg('title', {}, cell, `x ${fp.x} m, y ${fp.y} m: ${heard ? `${value.toFixed(1)} dBm` : 'not heard'}`);
      if (showValues) {
        svg(
          'text',
          { class: 'heat-value', x: sx, y: sy + 4 * plan.px, 'text-anchor': 'middle', style: `fill: ${heard ? inkOnViridis(t) : 'var(--fg)'}` },
          plan.layers.heat,
          heard ? value.toFixed(0) : '–',
        );
      }
    }
    plan.drawReaders(this.readers.filter((reader) => reader.name === name));
  }
}

/** How many of the worst-located points keep their line to the estimate drawn. */
export const WORST_LINES = 5;

export class ErrorMap {
  constructor(plan, legendElement) {
    this.plan = plan;
    this.legendElement = legendElement;
    this.evaluation = null;
    this.readers = [];
    plan.onDraw(() => this.draw());
  }

  update({ evaluation, readers }) {
    if (evaluation !== undefined) this.evaluation = evaluation;
    if (readers) this.readers = readers;
    this.plan.redraw();
  }

  draw() {
    const plan = this.plan;
    if (!plan.site) return;
    plan.drawReaders(this.readers);
    const points = (this.evaluation && this.evaluation.points) || [];
    if (points.length === 0) {
      this.legendElement.replaceChildren();
      return;
    }
    const worst = Math.max(0.01, ...points.map((point) => point.error_m));
    // Lines for every point cross each other into a tangle on a large survey: draw the worst
    // few, and the rest only under the pointer.
    const drawn = new Set([...points].sort((a, b) => b.error_m - a.error_m).slice(0, WORST_LINES));
    legend(this.legendElement, 0, worst, '0 m', `${worst.toFixed(2)} m error`);
    const px = plan.px;
    for (const point of points) {
      const [sx, sy] = plan.pt(point.x, point.y);
      const [ex, ey] = plan.pt(point.est_x, point.est_y);
      const t = point.error_m / worst;
      const group = svg('g', { class: 'error', 'data-error': point.error_m }, plan.layers.points);
      svg('title', {}, group, `Fingerprint at x ${point.x} m, y ${point.y} m located at x ${point.est_x.toFixed(2)} m, y ${point.est_y.toFixed(2)} m: error ${point.error_m.toFixed(2)} m`);
      const lineClass = drawn.has(point) ? 'error-line' : 'error-line on-hover';
      svg('line', { class: lineClass, x1: sx, y1: sy, x2: ex, y2: ey }, group);
      svg('circle', { class: 'error-estimate', cx: ex, cy: ey, r: 3.5 * px }, group);
      svg('circle', { class: 'error-point', cx: sx, cy: sy, r: 8 * px, fill: viridis(t) }, group);
    }
  }
}
