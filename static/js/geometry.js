// Camera geometry for drawing a camera's field of view on the floor plan (DESIGN section 2:
// X_cam = R * X_world + t, OpenCV camera axes, Brown-Conrady distortion [k1, k2, p1, p2, k3]).

/** Undistortion iterations; OpenCV's cv::undistortPoints also uses a fixed small count. */
const UNDISTORT_ITERATIONS = 20;
/** A point must lie this far in front of the camera (metres along the optical axis) to count. */
const MIN_DEPTH_M = 1e-3;

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const transpose = (m) => [0, 1, 2].map((c) => [m[0][c], m[1][c], m[2][c]]);
const apply = (m, v) => [dot(m[0], v), dot(m[1], v), dot(m[2], v)];

/** The camera's optical centre in world coordinates: C = -R^T t. */
export function cameraCentre(camera) {
  const { rotation, translation } = camera.world_to_camera;
  const c = apply(transpose(rotation), translation);
  return [-c[0], -c[1], -c[2]];
}

/**
 * Maps a distorted normalised image point back to the ideal pinhole point by fixed-point
 * iteration of the Brown-Conrady model (the same scheme as OpenCV's undistortPoints).
 */
export function undistortNormalised(xd, yd, distortion) {
  if (!distortion || distortion.length === 0) return [xd, yd];
  const [k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0] = distortion;
  let x = xd;
  let y = yd;
  for (let i = 0; i < UNDISTORT_ITERATIONS; i += 1) {
    const r2 = x * x + y * y;
    const radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return [x, y];
}

/** Direction (camera frame) of the ray through pixel (u, v). */
export function pixelRay(camera, u, v) {
  const { fx, fy, cx, cy, distortion } = camera.intrinsics;
  const [x, y] = undistortNormalised((u - cx) / fx, (v - cy) / fy, distortion);
  return [x, y, 1];
}

/** Where the ray through pixel (u, v) meets the floor z = 0, or null if it never does. */
export function pixelOnFloor(camera, u, v) {
  const rt = transpose(camera.world_to_camera.rotation);
  const centre = cameraCentre(camera);
  const direction = apply(rt, pixelRay(camera, u, v));
  if (Math.abs(direction[2]) < 1e-12) return null;
  const s = -centre[2] / direction[2];
  if (s <= 0) return null;
  return [centre[0] + s * direction[0], centre[1] + s * direction[1]];
}

/** Sutherland-Hodgman: keeps the part of `polygon` where a*x + b*y + c >= 0. */
export function clipHalfPlane(polygon, [a, b, c]) {
  const out = [];
  const side = (p) => a * p[0] + b * p[1] + c;
  for (let i = 0; i < polygon.length; i += 1) {
    const p = polygon[i];
    const q = polygon[(i + 1) % polygon.length];
    const sp = side(p);
    const sq = side(q);
    if (sp >= 0) out.push(p);
    if ((sp >= 0) !== (sq >= 0)) {
      const f = sp / (sp - sq);
      out.push([p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])]);
    }
  }
  return out;
}

/**
 * The part of the floor rectangle [0, width_m] x [0, length_m] that the camera sees: the floor
 * clipped by the four planes through the optical centre and adjacent image-corner rays, and by
 * the plane just in front of the camera. When all four corner rays hit the floor inside the
 * site this is exactly the quadrilateral of their floor intersections; when the image shows the
 * horizon or walls it stays bounded. Returns [[x, y], ...] in world metres (empty if unseen).
 */
export function floorFootprint(camera, widthM, lengthM) {
  const { rotation: r, translation: t } = camera.world_to_camera;
  const { width, height } = camera;
  const corners = [
    pixelRay(camera, 0, 0),
    pixelRay(camera, width, 0),
    pixelRay(camera, width, height),
    pixelRay(camera, 0, height),
  ];
  const principal = pixelRay(camera, camera.intrinsics.cx, camera.intrinsics.cy);
  // A camera-frame half-space n . X_cam >= offset becomes, for floor points X_world = (x, y, 0),
  // (n^T R) . (x, y, 0) + n . t - offset >= 0.
  const onFloor = (n, offset) => [
    n[0] * r[0][0] + n[1] * r[1][0] + n[2] * r[2][0],
    n[0] * r[0][1] + n[1] * r[1][1] + n[2] * r[2][1],
    dot(n, t) - offset,
  ];
  const halfPlanes = [onFloor([0, 0, 1], MIN_DEPTH_M)];
  for (let i = 0; i < 4; i += 1) {
    let normal = cross(corners[i], corners[(i + 1) % 4]);
    if (dot(normal, principal) < 0) normal = normal.map((value) => -value);
    halfPlanes.push(onFloor(normal, 0));
  }
  let polygon = [
    [0, 0],
    [widthM, 0],
    [widthM, lengthM],
    [0, lengthM],
  ];
  for (const plane of halfPlanes) {
    polygon = clipHalfPlane(polygon, plane);
    if (polygon.length === 0) break;
  }
  return polygon.length >= 3 ? polygon : [];
}

/** Shoelace area of a polygon, square metres. */
export function polygonArea(polygon) {
  let twice = 0;
  for (let i = 0; i < polygon.length; i += 1) {
    const [x0, y0] = polygon[i];
    const [x1, y1] = polygon[(i + 1) % polygon.length];
    twice += x0 * y1 - x1 * y0;
  }
  return Math.abs(twice) / 2;
}

/**
 * Reference points of a survey grid: the grid nodes (multiples of `cellM`) strictly inside the
 * walls, as the paper places reference points on cell corners.
 */
export function gridPoints(widthM, lengthM, cellM) {
  const points = [];
  if (!(cellM > 0)) return points;
  const nx = Math.floor(widthM / cellM + 1e-9);
  const ny = Math.floor(lengthM / cellM + 1e-9);
  const round = (value) => Math.round(value * 1000) / 1000;
  for (let j = 1; j <= ny; j += 1) {
    const y = round(j * cellM);
    if (y >= lengthM - 1e-9) continue;
    for (let i = 1; i <= nx; i += 1) {
      const x = round(i * cellM);
      if (x >= widthM - 1e-9) continue;
      points.push({ x, y, column: i - 1, row: j - 1 });
    }
  }
  if (points.length === 0) points.push({ x: round(widthM / 2), y: round(lengthM / 2), column: 0, row: 0 });
  return points;
}
