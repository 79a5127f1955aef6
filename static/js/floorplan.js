// A site's floor drawn to scale in SVG. World x runs right and world y runs up (DESIGN section 2:
// origin at a floor corner, x along width_m, y along length_m). One user unit is one centimetre;
// symbols and text are sized in screen pixels so they stay legible on any screen.

const SVG_NS = 'http://www.w3.org/2000/svg';
const UNITS_PER_M = 100;
/** Room around the floor for the axes and the scale bar, in screen pixels. */
const MARGIN_PX = { left: 34, right: 12, top: 30, bottom: 62 };
/** The plan never takes more of the window's height than this. */
const MAX_HEIGHT_FRACTION = 0.75;
const LAYERS = ['base', 'heat', 'footprints', 'grid', 'points', 'readers', 'trails', 'objects', 'overlay'];

export function svg(tag, attributes = {}, parent = null, text = null) {
  const element = document.createElementNS(SVG_NS, tag);
  for (const [name, value] of Object.entries(attributes)) {
    if (value !== undefined && value !== null) element.setAttribute(name, String(value));
  }
  if (text !== null) element.textContent = text;
  if (parent) parent.append(element);
  return element;
}

/** Tick spacing in metres giving about `target` ticks over `span` metres. */
function tickStep(span, target = 6) {
  const raw = span / target;
  const magnitude = 10 ** Math.floor(Math.log10(raw));
  for (const factor of [1, 2, 5, 10]) {
    if (raw <= factor * magnitude) return factor * magnitude;
  }
  return 10 * magnitude;
}

export class FloorPlan {
  /** `role` is "img" for a picture described elsewhere, "group" when it holds controls. */
  constructor(container, { label, role = 'img' } = {}) {
    this.container = container;
    this.root = svg('svg', { class: 'floorplan', role, 'aria-label': label, focusable: 'false' });
    this.layers = {};
    for (const name of LAYERS) this.layers[name] = svg('g', { class: `layer-${name}` }, this.root);
    this.painters = [];
    this.site = null;
    this.px = 1;
    container.replaceChildren(this.root);
    this.resizeObserver = new ResizeObserver(() => this.measure());
    this.resizeObserver.observe(container);
  }

  /** Registers a function (plan) => void that redraws one part of the plan. */
  onDraw(painter) {
    this.painters.push(painter);
  }

  setSite(site) {
    this.site = site;
    this.measure(true);
  }

  /**
   * Fits the floor to the element: the margins for axis labels are fixed in screen pixels, so
   * the scale (user units per pixel) follows from the element's width and the window height.
   */
  measure(force = false) {
    if (!this.site) return;
    const style = getComputedStyle(this.container);
    const width = this.container.clientWidth - parseFloat(style.paddingLeft) - parseFloat(style.paddingRight);
    if (width <= 0 && !force) return;
    const w = this.site.width_m * UNITS_PER_M;
    const h = this.site.length_m * UNITS_PER_M;
    const usableWidth = Math.max(120, (width || 640) - MARGIN_PX.left - MARGIN_PX.right);
    const usableHeight = Math.max(160, window.innerHeight * MAX_HEIGHT_FRACTION - MARGIN_PX.top - MARGIN_PX.bottom);
    const px = Math.max(w / usableWidth, h / usableHeight);
    if (!force && Math.abs(px - this.px) < 1e-3 * px && this.lastWidth === width) return;
    this.px = px;
    this.lastWidth = width;
    this.viewBox = [
      -MARGIN_PX.left * px,
      -MARGIN_PX.top * px,
      w + (MARGIN_PX.left + MARGIN_PX.right) * px,
      h + (MARGIN_PX.top + MARGIN_PX.bottom) * px,
    ];
    this.root.setAttribute('viewBox', this.viewBox.map((v) => v.toFixed(2)).join(' '));
    this.root.style.fontSize = `${(15 * px).toFixed(3)}px`;
    this.root.style.maxWidth = `${(this.viewBox[2] / px).toFixed(0)}px`;
    this.redraw();
  }

  /** World metres -> SVG user units. */
  pt(x, y) {
    return [x * UNITS_PER_M, (this.site.length_m - y) * UNITS_PER_M];
  }

  /** A length in metres -> SVG user units. */
  len(metres) {
    return metres * UNITS_PER_M;
  }

  /** SVG user units -> world metres. */
  toWorld(sx, sy) {
    return [sx / UNITS_PER_M, this.site.length_m - sy / UNITS_PER_M];
  }

  points(polygon) {
    return polygon.map(([x, y]) => this.pt(x, y).map((v) => v.toFixed(1)).join(',')).join(' ');
  }

  redraw() {
    if (!this.site) return;
    // Keep keyboard focus on the same control across a redraw (controls carry data-focus-key).
    const focused = this.root.contains(document.activeElement) ? document.activeElement : null;
    const focusKey = focused && focused.getAttribute('data-focus-key');
    for (const layer of Object.values(this.layers)) layer.replaceChildren();
    this.drawBase();
    for (const painter of this.painters) painter(this);
    if (focusKey) {
      const again = this.root.querySelector(`[data-focus-key="${CSS.escape(focusKey)}"]`);
      if (again) again.focus({ preventScroll: true });
    }
  }

  drawBase() {
    const { width_m: w, length_m: l } = this.site;
    const base = this.layers.base;
    const px = this.px;
    const [x0, y0] = this.pt(0, l);
    svg('rect', { class: 'floor', x: x0, y: y0, width: this.len(w), height: this.len(l) }, base);
    const step = tickStep(Math.max(w, l));
    const tick = 6 * px;
    const axis = svg('g', { class: 'axis', 'aria-hidden': 'true' }, base);
    for (let x = 0; x <= w + 1e-9; x += step) {
      const [sx, sy] = this.pt(x, 0);
      svg('line', { x1: sx, y1: sy, x2: sx, y2: sy + tick }, axis);
      svg('text', { x: sx, y: sy + tick + 15 * px, 'text-anchor': 'middle' }, axis, formatTick(x));
    }
    for (let y = 0; y <= l + 1e-9; y += step) {
      const [sx, sy] = this.pt(0, y);
      svg('line', { x1: sx - tick, y1: sy, x2: sx, y2: sy }, axis);
      svg('text', { x: sx - tick - 3 * px, y: sy + 5 * px, 'text-anchor': 'end' }, axis, formatTick(y));
    }
    const [ex, ey] = this.pt(w, 0);
    svg('text', { x: ex, y: ey + tick + 34 * px, 'text-anchor': 'end', class: 'axis-title' }, axis, 'x (m)');
    const [, ty] = this.pt(0, l);
    svg('text', { x: x0, y: ty - 10 * px, 'text-anchor': 'start', class: 'axis-title' }, axis, 'y (m)');
    // Scale bar: one metre, drawn under the floor on the left.
    const [bx, by] = this.pt(0, 0);
    const barY = by + tick + 34 * px;
    const bar = svg('g', { class: 'scale-bar' }, axis);
    svg('line', { x1: bx, y1: barY, x2: bx + this.len(1), y2: barY }, bar);
    svg('line', { x1: bx, y1: barY - 5 * px, x2: bx, y2: barY + 5 * px }, bar);
    svg('line', { x1: bx + this.len(1), y1: barY - 5 * px, x2: bx + this.len(1), y2: barY + 5 * px }, bar);
    svg('text', { x: bx + this.len(1) + 6 * px, y: barY + 5 * px }, bar, '1 m');
  }

  /** Light lines every `cellM` metres across the floor. */
  drawGridLines(cellM) {
    if (!(cellM > 0)) return;
    const { width_m: w, length_m: l } = this.site;
    const group = svg('g', { class: 'grid-lines', 'aria-hidden': 'true' }, this.layers.grid);
    for (let x = cellM; x < w - 1e-9; x += cellM) {
      const [sx, top] = this.pt(x, l);
      const [, bottom] = this.pt(x, 0);
      svg('line', { x1: sx, y1: top, x2: sx, y2: bottom }, group);
    }
    for (let y = cellM; y < l - 1e-9; y += cellM) {
      const [left, sy] = this.pt(0, y);
      const [right] = this.pt(w, y);
      svg('line', { x1: left, y1: sy, x2: right, y2: sy }, group);
    }
  }

  drawReaders(readers) {
    const px = this.px;
    const size = 14 * px;
    for (const reader of readers) {
      const [sx, sy] = this.pt(reader.x, reader.y);
      const group = svg('g', { class: 'reader', 'data-reader': reader.name }, this.layers.readers);
      svg('title', {}, group, `Reader ${reader.name} at x ${reader.x} m, y ${reader.y} m, height ${reader.z} m`);
      svg('rect', { x: sx - size / 2, y: sy - size / 2, width: size, height: size }, group);
      svg('text', { x: sx, y: sy - size / 2 - 5 * px, 'text-anchor': 'middle', class: 'label' }, group, reader.name);
    }
  }
}

function formatTick(value) {
  return Number(value.toFixed(2)).toString();
}
