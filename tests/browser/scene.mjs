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
