-- RGB-D cameras, detector training samples and models, and processed frame results.

CREATE TABLE cameras (
    id             INTEGER PRIMARY KEY,
    site_id        INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name           TEXT    NOT NULL,
    width          INTEGER NOT NULL,
    height         INTEGER NOT NULL,
    -- {fx, fy, cx, cy, distortion?} and {rotation: 3x3 row-major, translation: [tx, ty, tz]}
    intrinsics_json TEXT   NOT NULL,
    pose_json      TEXT    NOT NULL,
    depth_scale_m  REAL    NOT NULL,
    created_at     TEXT    NOT NULL,
    UNIQUE (site_id, name)
);

-- Training images as uploaded (PNG or JPEG bytes).
CREATE TABLE detector_samples (
    id         INTEGER PRIMARY KEY,
    object_id  INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    label      TEXT    NOT NULL CHECK (label IN ('frontal', 'side', 'negative')),
    width      INTEGER NOT NULL,
    height     INTEGER NOT NULL,
    image      BLOB    NOT NULL,
    created_at TEXT    NOT NULL
);
CREATE INDEX detector_samples_by_object ON detector_samples (object_id, label);

-- Trained detectors, versioned per object; the newest version is used.
CREATE TABLE detectors (
    id           INTEGER PRIMARY KEY,
    object_id    INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    version      INTEGER NOT NULL,
    model_json   TEXT    NOT NULL,
    summary_json TEXT    NOT NULL,
    created_at   TEXT    NOT NULL,
    UNIQUE (object_id, version)
);

CREATE TABLE frames (
    id          INTEGER PRIMARY KEY,
    camera_id   INTEGER NOT NULL REFERENCES cameras (id) ON DELETE CASCADE,
    mode        TEXT    NOT NULL,
    status      TEXT    NOT NULL,
    captured_at TEXT    NOT NULL,
    result_json TEXT
);
CREATE INDEX frames_by_camera ON frames (camera_id, id);
