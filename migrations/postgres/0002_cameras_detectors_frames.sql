-- PostgreSQL twin of migrations/0002: RGB-D cameras, detector training samples and models,
-- and processed frame results.

CREATE TABLE cameras (
    id              BIGINT           GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    site_id         BIGINT           NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name            TEXT             NOT NULL,
    width           BIGINT           NOT NULL,
    height          BIGINT           NOT NULL,
    -- {fx, fy, cx, cy, distortion?} and {rotation: 3x3 row-major, translation: [tx, ty, tz]}
    intrinsics_json TEXT             NOT NULL,
    pose_json       TEXT             NOT NULL,
    depth_scale_m   DOUBLE PRECISION NOT NULL,
    created_at      TIMESTAMPTZ      NOT NULL,
    UNIQUE (site_id, name)
);

-- Training images as uploaded (PNG or JPEG bytes).
CREATE TABLE detector_samples (
    id         BIGINT      GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    object_id  BIGINT      NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    label      TEXT        NOT NULL CHECK (label IN ('frontal', 'side', 'negative')),
    width      BIGINT      NOT NULL,
    height     BIGINT      NOT NULL,
    image      BYTEA       NOT NULL,
    created_at TIMESTAMPTZ NOT NULL
);
CREATE INDEX detector_samples_by_object ON detector_samples (object_id, label);

-- Trained detectors, versioned per object; the newest version is used.
CREATE TABLE detectors (
    id           BIGINT      GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    object_id    BIGINT      NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    version      BIGINT      NOT NULL,
    model_json   TEXT        NOT NULL,
    summary_json TEXT        NOT NULL,
    created_at   TIMESTAMPTZ NOT NULL,
    UNIQUE (object_id, version)
);

CREATE TABLE frames (
    id          BIGINT      GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    camera_id   BIGINT      NOT NULL REFERENCES cameras (id) ON DELETE CASCADE,
    mode        TEXT        NOT NULL,
    status      TEXT        NOT NULL,
    captured_at TIMESTAMPTZ NOT NULL,
    result_json TEXT
);
CREATE INDEX frames_by_camera ON frames (camera_id, id);
