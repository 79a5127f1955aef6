// Camera poses for the tests, built the way DESIGN section 2 defines them: OpenCV axes
// (x right, y down, z forward) and X_cam = R * X_world + t.

/** Kinect v1 RGB intrinsics (Burrus calibration, DESIGN section 2). */
export const KINECT_V1 = { fx: 529.215, fy: 525.564, cx: 328.943, cy: 267.481, width: 640, height: 480 };

const sub = (a, b) => a.map((v, i) => v - b[i]);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalise = (v) => {
  const n = Math.hypot(...v);
  return v.map((x) => x / n);
};

/**
 * A camera at `eye` looking at `target` with the world's z up: the rows of R are the camera's
 * right, down and forward axes in world coordinates, and t = -R * eye.
 */
export function lookAtCamera(name, { eye, target }, intrinsics = KINECT_V1) {
  const forward = normalise(sub(target, eye));
  const right = normalise(cross(forward, [0, 0, 1]));
  const down = cross(forward, right);
  const rotation = [right, down, forward];
  const translation = rotation.map((row) => -(row[0] * eye[0] + row[1] * eye[1] + row[2] * eye[2]));
  const { fx, fy, cx, cy, width, height } = intrinsics;
  return {
    name,
    width,
    height,
    intrinsics: { fx, fy, cx, cy },
    world_to_camera: { rotation, translation },
    depth_scale_m: 0.001,
  };
}
