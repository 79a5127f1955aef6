// The camera footprint drawn on the dashboard (static/js/geometry.js), checked against hand
// computations with the Kinect v1 intrinsics of docs/ARCHITECTURE.md.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  cameraCentre,
  floorFootprint,
  gridPoints,
  pixelOnFloor,
  polygonArea,
  undistortNormalised,
} from '../../static/js/geometry.js';
import { KINECT_V1, lookAtCamera } from './scene.mjs';

const { fx, fy, cx, cy } = KINECT_V1;

/** Looking straight down from (2.4, 1.2, 2.0): image x = world x, image y = -world y. */
const DOWN = {
  name: 'down',
  width: 640,
  height: 480,
  intrinsics: { fx, fy, cx, cy },
  world_to_camera: {
    rotation: [
      [1, 0, 0],
      [0, -1, 0],
      [0, 0, -1],
    ],
    translation: [-2.4, 1.2, 2.0],
  },
};

const close = (actual, expected, tolerance, what) =>
  assert.ok(Math.abs(actual - expected) <= tolerance, `${what}: ${actual} != ${expected}`);

test('the optical centre is -R^T t', () => {
  assert.deepEqual(cameraCentre(DOWN).map((v) => Number(v.toFixed(12))), [2.4, 1.2, 2]);
  const eye = [2.4, -1.0, 1.5];
  const camera = lookAtCamera('kinect', { eye, target: [2.4, 1.4, 0] });
  cameraCentre(camera).forEach((v, i) => close(v, eye[i], 1e-12, `centre[${i}]`));
});

test('a camera looking straight down sees the rectangle its corner rays cut on the floor', () => {
  // Hand computation: at height 2 m a pixel (u, v) lands at x = 2.4 + 2 (u - cx) / fx and
  // y = 1.2 - 2 (v - cy) / fy; all four corners fall inside the 4.8 m x 2.4 m floor.
  const xLeft = 2.4 + (2 * (0 - cx)) / fx;
  const xRight = 2.4 + (2 * (640 - cx)) / fx;
  const yTop = 1.2 - (2 * (0 - cy)) / fy;
  const yBottom = 1.2 - (2 * (480 - cy)) / fy;
  const cases = [
    [0, 0, xLeft, yTop],
    [640, 0, xRight, yTop],
    [640, 480, xRight, yBottom],
    [0, 480, xLeft, yBottom],
  ];
  for (const [u, v, x, y] of cases) {
    const hit = pixelOnFloor(DOWN, u, v);
    close(hit[0], x, 1e-9, `x of pixel (${u}, ${v})`);
    close(hit[1], y, 1e-9, `y of pixel (${u}, ${v})`);
  }
  const footprint = floorFootprint(DOWN, 4.8, 2.4);
  assert.equal(footprint.length, 4);
  for (const [, , x, y] of cases) {
    assert.ok(
      footprint.some(([fxm, fym]) => Math.abs(fxm - x) < 1e-9 && Math.abs(fym - y) < 1e-9),
      `corner (${x}, ${y}) in ${JSON.stringify(footprint)}`,
    );
  }
  close(polygonArea(footprint), (xRight - xLeft) * (yTop - yBottom), 1e-9, 'area');
});

test('a view that reaches past the walls is clipped to the floor, and the sky is not floor', () => {
  // Looking level from 1.5 m: the upper half of the image never meets the floor, so the
  // footprint is bounded by the far wall and lies in front of the camera.
  const level = lookAtCamera('level', { eye: [2.4, -2.5, 1.5], target: [2.4, 10, 1.5] });
  const footprint = floorFootprint(level, 4.8, 2.4);
  assert.ok(footprint.length >= 3);
  for (const [x, y] of footprint) {
    assert.ok(x >= -1e-9 && x <= 4.8 + 1e-9 && y >= -1e-9 && y <= 2.4 + 1e-9, `(${x}, ${y}) inside`);
  }
  // The nearest floor it sees: the bottom image row at v = 480 looks down by atan((480 - cy) / fy).
  const nearestY = -2.5 + 1.5 / ((480 - cy) / fy);
  close(Math.min(...footprint.map(([, y]) => y)), nearestY, 1e-9, 'nearest visible y');
  assert.equal(pixelOnFloor(level, 320, 0), null);
  const up = lookAtCamera('up', { eye: [2.4, 1.2, 1.0], target: [2.4, 1.3, 5.0] });
  assert.deepEqual(floorFootprint(up, 4.8, 2.4), []);
});

test('undistortion inverts the Brown-Conrady model', () => {
  // Forward model as OpenCV documents it (projectPoints), coefficients of a typical webcam.
  const d = [0.12, -0.25, 0.001, -0.002, 0.08];
  const distort = (x, y) => {
    const r2 = x * x + y * y;
    const radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    return [x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x), y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y];
  };
  for (const [x, y] of [[0, 0], [0.3, -0.2], [-0.55, 0.45], [0.6, 0.5]]) {
    const [xd, yd] = distort(x, y);
    const [xu, yu] = undistortNormalised(xd, yd, d);
    close(xu, x, 1e-6, `x of (${x}, ${y})`);
    close(yu, y, 1e-6, `y of (${x}, ${y})`);
  }
  assert.deepEqual(undistortNormalised(0.25, -0.5, undefined), [0.25, -0.5]);
});

test('survey grid points are the cell corners inside the walls', () => {
  // 4.8 m x 2.4 m at 0.4 m: x = 0.4 .. 4.4 (11 values), y = 0.4 .. 2.0 (5 values).
  const points = gridPoints(4.8, 2.4, 0.4);
  assert.equal(points.length, 55);
  assert.deepEqual([points[0].x, points[0].y], [0.4, 0.4]);
  assert.deepEqual([points[54].x, points[54].y], [4.4, 2.0]);
  assert.deepEqual([points[11].x, points[11].y, points[11].row, points[11].column], [0.4, 0.8, 1, 0]);
  // 1 m x 1 m at 0.3 m: 0.3, 0.6, 0.9 on each axis.
  assert.deepEqual(gridPoints(1, 1, 0.3).map((p) => [p.x, p.y]).slice(0, 3), [[0.3, 0.3], [0.6, 0.3], [0.9, 0.3]]);
  // A cell larger than the floor still gives one point, in the middle.
  assert.deepEqual(gridPoints(0.5, 0.5, 1).map((p) => [p.x, p.y]), [[0.25, 0.25]]);
});
