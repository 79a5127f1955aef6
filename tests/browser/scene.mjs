// Camera poses for the tests, built the way docs/ARCHITECTURE.md defines them: OpenCV axes
// (x right, y down, z forward) and X_cam = R * X_world + t.

/** Kinect v1 RGB intrinsics (Burrus calibration, docs/ARCHITECTURE.md). */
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

const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k += 1) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});

function crc32(bytes) {
  let c = 0xffffffff;
  for (const byte of bytes) c = CRC_TABLE[(c ^ byte) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

/**
 * An 8-bit RGB PNG of a grey floor (bottom half) under a lighter wall, enough for the frame
 * endpoints to decode; `zlib` is node:zlib, passed in to keep this module import-light.
 */
export function scenePng(zlib, width, height) {
  const rows = Buffer.alloc((width * 3 + 1) * height);
  for (let y = 0; y < height; y += 1) {
    const offset = y * (width * 3 + 1);
    rows[offset] = 0; // filter: none
    const shade = y < height / 2 ? 200 : 110;
    rows.fill(shade, offset + 1, offset + 1 + width * 3);
  }
  const chunk = (type, data) => {
    const length = Buffer.alloc(4);
    length.writeUInt32BE(data.length);
    const body = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const crc = Buffer.alloc(4);
    crc.writeUInt32BE(crc32(body));
    return Buffer.concat([length, body, crc]);
  };
  const header = Buffer.alloc(13);
  header.writeUInt32BE(width, 0);
  header.writeUInt32BE(height, 4);
  header[8] = 8; // bit depth
  header[9] = 2; // colour type: RGB
  return Buffer.concat([
    Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]),
    chunk('IHDR', header),
    chunk('IDAT', zlib.deflateSync(rows)),
    chunk('IEND', Buffer.alloc(0)),
  ]);
}

/** A PNG of `chunks` in order: [type, data] pairs after the signature. */
function pngOf(chunks) {
  const chunk = (type, data) => {
    const length = Buffer.alloc(4);
    length.writeUInt32BE(data.length);
    const body = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const crc = Buffer.alloc(4);
    crc.writeUInt32BE(crc32(body));
    return Buffer.concat([length, body, crc]);
  };
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), ...chunks.map(([t, d]) => chunk(t, d))]);
}

/**
 * The 16-bit depth PNG (millimetres along the optical axis, 0 = no measurement) that `camera`
 * (from lookAtCamera) sees of the floor and of upright boxes `{min: [x, y, z], max: [x, y, z]}`
 * standing on it; nothing else is in the room.
 */
export function depthPng(zlib, camera, boxes) {
  const { width, height, intrinsics: { fx, fy, cx, cy }, world_to_camera: { rotation: [right, down, forward], translation } } = camera;
  // eye = -R^T t
  const eye = [0, 1, 2].map((i) => -(right[i] * translation[0] + down[i] * translation[1] + forward[i] * translation[2]));
  const rows = Buffer.alloc((width * 2 + 1) * height);
  for (let v = 0; v < height; v += 1) {
    const offset = v * (width * 2 + 1);
    rows[offset] = 0;
    for (let u = 0; u < width; u += 1) {
      const [a, b] = [(u - cx) / fx, (v - cy) / fy];
      // The ray's world direction for a camera z of 1, so the hit's t is its depth.
      const dir = [0, 1, 2].map((i) => right[i] * a + down[i] * b + forward[i]);
      let depth = dir[2] < 0 ? -eye[2] / dir[2] : Infinity;
      for (const box of boxes) {
        let near = -Infinity;
        let far = Infinity;
        for (let i = 0; i < 3; i += 1) {
          const t0 = (box.min[i] - eye[i]) / dir[i];
          const t1 = (box.max[i] - eye[i]) / dir[i];
          near = Math.max(near, Math.min(t0, t1));
          far = Math.min(far, Math.max(t0, t1));
        }
        if (near <= far && near > 0) depth = Math.min(depth, near);
      }
      const mm = Number.isFinite(depth) && depth < 8 ? Math.round(depth * 1000) : 0;
      rows.writeUInt16BE(Math.min(65535, mm), offset + 1 + u * 2);
    }
  }
  const header = Buffer.alloc(13);
  header.writeUInt32BE(width, 0);
  header.writeUInt32BE(height, 4);
  header[8] = 16; // bit depth
  header[9] = 0; // colour type: grey
  return pngOf([['IHDR', header], ['IDAT', zlib.deflateSync(rows)], ['IEND', Buffer.alloc(0)]]);
}
