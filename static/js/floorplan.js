// A site's floor drawn to scale in SVG. World x runs right and world y runs up (DESIGN section 2:
// origin at a floor corner, x along width_m, y along length_m). One user unit is one centimetre;
// symbols and text are sized in screen pixels so they stay legible on any screen.

const SVG_NS = 'http://www.w3.org/2000/svg';
const UNITS_PER_M = 100;
/** Room around the floor for the axes and the scale bar, in screen pixels. */
const MARGIN_PX = { left: 34, right: 12, top: 30, bottom: 62 };
/** The plan never takes more of the window's height than this. */
const MAX_HEIGHT_FRACTION = 0.75;
const LAYERS = ['base', 'heat', 'plan', 'footprints', 'grid', 'points', 'readers', 'trails', 'objects', 'overlay'];
/** Labels keep this far (screen pixels) from other labels and the axes' text. */
const LABEL_GAP_PX = 2;
/** The plan's text size in screen pixels. */
const FONT_PX = 15;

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
    this.taken = []; // boxes of the text drawn so far, in user units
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
    this.root.style.fontSize = `${(FONT_PX * px).toFixed(3)}px`;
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
    this.taken = [];
    this.drawBase();
    for (const text of this.layers.base.querySelectorAll('text')) this.reserve(text);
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
      this.label(group, reader.name, sx, sy, size / 2 + 4 * px, { class: 'label' });
    }
  }

  /** Marks a drawn element's box as taken, so later labels keep clear of it. */
  reserve(element) {
    const box = boxOf(element);
    if (box) this.taken.push(box);
  }

  /**
   * Writes `text` next to the point (sx, sy), `clearance` user units away from it: above,
   * below, right, left or on a diagonal, whichever first overlaps no label or axis text
   * already drawn and stays in the picture (else the one overlapping least), so names never
   * sit on the ticks or on each other.
   */
  label(parent, text, sx, sy, clearance, attributes = {}) {
    const element = svg('text', { ...attributes, x: sx, y: sy, 'text-anchor': 'middle' }, parent, text);
    // Hidden plans have no layout: estimate the box from the font size then.
    const em = FONT_PX * this.px;
    const box = boxOf(element) ?? { x: sx - 0.3 * em * text.length, y: sy - 0.9 * em, width: 0.6 * em * text.length, height: 1.2 * em };
    const halfW = box.width / 2;
    const halfH = box.height / 2;
    // The baseline sits this far below the text's visual centre.
    const baseline = sy - (box.y + halfH);
    const gap = LABEL_GAP_PX * this.px;
    const [vx, vy, vw, vh] = this.viewBox;
    let best = null;
    const [ax, ay] = [clearance + halfW, clearance + halfH];
    const [bx, by] = [clearance * Math.SQRT1_2 + halfW, clearance * Math.SQRT1_2 + halfH];
    const sides = [[0, -ay], [0, ay], [ax, 0], [-ax, 0], [bx, -by], [-bx, -by], [bx, by], [-bx, by]];
    for (const [dx, dy] of sides) {
      const placed = { x: sx + dx - halfW - gap, y: sy + dy - halfH - gap, width: box.width + 2 * gap, height: box.height + 2 * gap };
      const outside = placed.x < vx || placed.y < vy || placed.x + placed.width > vx + vw || placed.y + placed.height > vy + vh;
      const overlap = this.taken.reduce((sum, other) => sum + overlapArea(placed, other), outside ? placed.width * placed.height : 0);
      if (!best || overlap < best.overlap) best = { cx: sx + dx, cy: sy + dy, overlap };
      if (overlap === 0) break;
    }
    element.setAttribute('x', best.cx.toFixed(2));
    element.setAttribute('y', (best.cy + baseline).toFixed(2));
    this.taken.push({ x: best.cx - halfW, y: best.cy - halfH, width: box.width, height: box.height });
    return element;
  }

  /** Walls, zones and landmarks of the site's GeoJSON plan (see `planFeatures`). */
  drawFeatures({ walls, zones, landmarks }) {
    const px = this.px;
    const layer = this.layers.plan;
    for (const zone of zones) {
      const group = svg('g', { class: 'zone', 'data-zone': zone.name }, layer);
      svg('title', {}, group, `Zone ${zone.name}`);
      const d = zone.rings.map((ring) => `M${this.points(ring).replace(/ /g, 'L')}Z`).join('');
      svg('path', { class: 'zone-area', d, 'fill-rule': 'evenodd' }, group);
    }
    for (const wall of walls) {
      svg('polyline', { class: 'wall', points: this.points(wall) }, layer);
    }
    // Named after the walls are drawn, so the names lie on top.
    for (const zone of zones) {
      const [cx, cy] = this.pt(...ringCentroid(zone.rings[0]));
      this.label(layer, zone.name, cx, cy, 0, { class: 'zone-name', 'data-zone-name': zone.name });
    }
    for (const landmark of landmarks) {
      const [sx, sy] = this.pt(landmark.x, landmark.y);
      const s = 6 * px;
      const group = svg('g', { class: 'landmark', 'data-landmark': landmark.name }, layer);
      svg('title', {}, group, `Landmark ${landmark.name} at x ${landmark.x} m, y ${landmark.y} m`);
      svg('path', { class: 'landmark-mark', d: `M${sx - s} ${sy - s}L${sx + s} ${sy + s}M${sx - s} ${sy + s}L${sx + s} ${sy - s}` }, group);
      this.label(group, landmark.name, sx, sy, s + 3 * px, { class: 'landmark-name' });
    }
  }
}

/**
 * A GeoJSON floor plan as the page draws it: LineStrings are walls, named Polygons zones
 * (their rings) and named Points landmarks, in site metres. Anything else is left out.
 */
export function planFeatures(plan) {
  const walls = [];
  const zones = [];
  const landmarks = [];
  for (const feature of (plan && plan.features) || []) {
    const geometry = feature && feature.geometry;
    if (!geometry) continue;
    const name = feature.properties && typeof feature.properties.name === 'string' ? feature.properties.name : null;
    if (geometry.type === 'LineString') walls.push(geometry.coordinates);
    else if (geometry.type === 'Polygon' && name) zones.push({ name, rings: geometry.coordinates });
    else if (geometry.type === 'Point' && name) {
      landmarks.push({ name, x: geometry.coordinates[0], y: geometry.coordinates[1] });
    }
  }
  return { walls, zones, landmarks };
}

/** The area centroid of a closed ring, falling back to its vertices' mean when it has no area. */
function ringCentroid(ring) {
  let twice = 0;
  let cx = 0;
  let cy = 0;
  for (let i = 0; i + 1 < ring.length; i += 1) {
    const [x0, y0] = ring[i];
    const [x1, y1] = ring[i + 1];
    const cross = x0 * y1 - x1 * y0;
    twice += cross;
    cx += (x0 + x1) * cross;
    cy += (y0 + y1) * cross;
  }
  if (Math.abs(twice) < 1e-12) {
    const n = ring.length;
    return [ring.reduce((sum, p) => sum + p[0], 0) / n, ring.reduce((sum, p) => sum + p[1], 0) / n];
  }
  return [cx / (3 * twice), cy / (3 * twice)];
}

/** An SVG element's box in user units, or null while it is not rendered. */
function boxOf(element) {
  try {
    const box = element.getBBox();
    return box.width > 0 || box.height > 0 ? { x: box.x, y: box.y, width: box.width, height: box.height } : null;
  } catch {
    return null;
  }
}

function overlapArea(a, b) {
  const w = Math.min(a.x + a.width, b.x + b.width) - Math.max(a.x, b.x);
  const h = Math.min(a.y + a.height, b.y + b.height) - Math.max(a.y, b.y);
  return w > 0 && h > 0 ? w * h : 0;
}

function formatTick(value) {
  return Number(value.toFixed(2)).toString();
}
