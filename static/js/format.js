// Number, time and colour formatting shared by both pages.

export const metres = (value, digits = 2) =>
  Number.isFinite(value) ? `${value.toFixed(digits)} m` : '—';

export const dbm = (value) => (Number.isFinite(value) ? `${value.toFixed(1)} dBm` : 'not heard');

export const millis = (value) => (Number.isFinite(value) ? `${value.toFixed(value < 10 ? 2 : 1)} ms` : '—');

/** "1 camera", "2 cameras": a count with its noun in the right number. */
export const counted = (count, singular, plural = `${singular}s`) => `${count} ${count === 1 ? singular : plural}`;

/** "12 s ago" style age of an RFC 3339 timestamp; "never" for null. */
export function ago(timestamp, now = Date.now()) {
  if (!timestamp) return 'never';
  const then = Date.parse(timestamp);
  if (!Number.isFinite(then)) return String(timestamp);
  const seconds = Math.max(0, Math.round((now - then) / 1000));
  if (seconds < 60) return `${seconds} s ago`;
  const minutes = Math.round(seconds / 60);
  if (minutes < 60) return `${minutes} min ago`;
  const hours = Math.round(minutes / 60);
  if (hours < 48) return `${hours} h ago`;
  return new Date(then).toLocaleString();
}

// Viridis (perceptually uniform, readable with colour-vision deficiencies), 9 stops.
const VIRIDIS = [
  [68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
  [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37],
];

/** Colour for t in [0, 1] on the viridis scale, as "rgb(r g b)". */
export function viridis(t) {
  const clamped = Math.min(1, Math.max(0, Number.isFinite(t) ? t : 0));
  const position = clamped * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(position));
  const f = position - i;
  const [a, b] = [VIRIDIS[i], VIRIDIS[i + 1]];
  const channel = (k) => Math.round(a[k] + f * (b[k] - a[k]));
  return `rgb(${channel(0)} ${channel(1)} ${channel(2)})`;
}

/** Black or white, whichever reads better on viridis(t). */
export const inkOnViridis = (t) => (t > 0.55 ? '#000' : '#fff');

/** Creates an HTML element with attributes and children (strings become text). */
export function html(tag, attributes = {}, ...children) {
  const element = document.createElement(tag);
  for (const [name, value] of Object.entries(attributes)) {
    if (value === undefined || value === null || value === false) continue;
    if (name === 'class') element.className = value;
    else if (name.startsWith('on') && typeof value === 'function') element.addEventListener(name.slice(2), value);
    else element.setAttribute(name, value === true ? '' : String(value));
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    element.append(child instanceof Node ? child : String(child));
  }
  return element;
}

/**
 * The RoS half-width in force for a site and where it comes from: fixed by the site, derived
 * from the survey's leave-one-out error, or the paper's value until the survey can tell.
 */
export function deltaOf(site) {
  const effective = site.effective_delta_m ?? site.delta_m ?? site.derived_delta_m;
  let origin = 'default';
  if (Number.isFinite(site.delta_m)) origin = 'fixed';
  else if (Number.isFinite(site.derived_delta_m)) origin = 'derived';
  const words = { fixed: 'fixed for the site', derived: 'derived from the survey', default: "the paper's value until the survey has two points" };
  return { metres: effective, origin, text: `${metres(effective)} (${words[origin]})` };
}
