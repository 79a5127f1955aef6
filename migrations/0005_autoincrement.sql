-- Ids are never reused: a phone app's cached object id must not come to name another object
-- after a delete. SQLite reuses the largest rowid unless a table is AUTOINCREMENT, which needs a
-- rebuild. Migrations run in a transaction, where foreign keys cannot be switched off, so every
-- table is first copied to a new one whose keys name the new tables; the old tables are then
-- dropped children first (nothing references them any more, so no cascade fires) and the new
-- ones renamed, which rewrites their references to the final names. Copying explicit ids sets
-- each table's sequence to its largest id.

CREATE TABLE sites_new (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    name             TEXT    NOT NULL UNIQUE,
    width_m          REAL    NOT NULL,
    length_m         REAL    NOT NULL,
    default_rssi_dbm REAL    NOT NULL DEFAULT -90,
    k                INTEGER NOT NULL DEFAULT 4,
    weighting        TEXT    NOT NULL DEFAULT 'idw',
    missing          TEXT    NOT NULL DEFAULT 'penalty',
    window_ms        INTEGER NOT NULL DEFAULT 1000,
    delta_m          REAL,
    created_at       TEXT    NOT NULL
);
INSERT INTO sites_new SELECT id, name, width_m, length_m, default_rssi_dbm, k, weighting, missing, window_ms, delta_m, created_at FROM sites;

CREATE TABLE readers_new (
    id      INTEGER PRIMARY KEY AUTOINCREMENT,
    site_id INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    name    TEXT    NOT NULL,
    x       REAL    NOT NULL,
    y       REAL    NOT NULL,
    z       REAL    NOT NULL,
    UNIQUE (site_id, name)
);
INSERT INTO readers_new SELECT id, site_id, name, x, y, z FROM readers;

CREATE TABLE fingerprints_new (
    id            INTEGER PRIMARY KEY AUTOINCREMENT,
    site_id       INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    x             REAL    NOT NULL,
    y             REAL    NOT NULL,
    z             REAL    NOT NULL,
    survey        TEXT    NOT NULL,
    rssi_json     TEXT    NOT NULL,
    rssi_std_json TEXT,
    samples       INTEGER,
    created_at    TEXT    NOT NULL
);
INSERT INTO fingerprints_new SELECT id, site_id, x, y, z, survey, rssi_json, rssi_std_json, samples, created_at FROM fingerprints;

CREATE TABLE objects_new (
    id            INTEGER PRIMARY KEY AUTOINCREMENT,
    site_id       INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    name          TEXT    NOT NULL,
    width_m       REAL    NOT NULL,
    height_m      REAL    NOT NULL,
    window_width  INTEGER NOT NULL,
    window_height INTEGER NOT NULL,
    created_at    TEXT    NOT NULL,
    UNIQUE (site_id, name)
);
INSERT INTO objects_new SELECT id, site_id, name, width_m, height_m, window_width, window_height, created_at FROM objects;

CREATE TABLE object_tags_new (
    site_id   INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    epc       TEXT    NOT NULL,
    object_id INTEGER NOT NULL REFERENCES objects_new (id) ON DELETE CASCADE,
    PRIMARY KEY (site_id, epc)
);
INSERT INTO object_tags_new SELECT site_id, epc, object_id FROM object_tags;

CREATE TABLE object_locations_new (
    object_id INTEGER PRIMARY KEY REFERENCES objects_new (id) ON DELETE CASCADE,
    x         REAL    NOT NULL,
    y         REAL    NOT NULL,
    z         REAL    NOT NULL,
    error_m   REAL    NOT NULL,
    source    TEXT    NOT NULL,
    timestamp TEXT    NOT NULL,
    frame_id  INTEGER,
    camera_id INTEGER
);
INSERT INTO object_locations_new SELECT object_id, x, y, z, error_m, source, timestamp, frame_id, camera_id FROM object_locations;

CREATE TABLE captures_new (
    id             INTEGER PRIMARY KEY AUTOINCREMENT,
    site_id        INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    epc            TEXT    NOT NULL,
    x              REAL    NOT NULL,
    y              REAL    NOT NULL,
    z              REAL    NOT NULL,
    survey         TEXT    NOT NULL,
    duration_ms    INTEGER NOT NULL,
    status         TEXT    NOT NULL,
    reads          INTEGER NOT NULL DEFAULT 0,
    fingerprint_id INTEGER REFERENCES fingerprints_new (id) ON DELETE SET NULL,
    error          TEXT,
    started_at     TEXT    NOT NULL
);
INSERT INTO captures_new SELECT id, site_id, epc, x, y, z, survey, duration_ms, status, reads, fingerprint_id, error, started_at FROM captures;

CREATE TABLE cameras_new (
    id              INTEGER PRIMARY KEY AUTOINCREMENT,
    site_id         INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    name            TEXT    NOT NULL,
    width           INTEGER NOT NULL,
    height          INTEGER NOT NULL,
    -- {fx, fy, cx, cy, distortion?} and {rotation: 3x3 row-major, translation: [tx, ty, tz]}
    intrinsics_json TEXT    NOT NULL,
    pose_json       TEXT    NOT NULL,
    depth_scale_m   REAL    NOT NULL,
    created_at      TEXT    NOT NULL,
    UNIQUE (site_id, name)
);
INSERT INTO cameras_new SELECT id, site_id, name, width, height, intrinsics_json, pose_json, depth_scale_m, created_at FROM cameras;

CREATE TABLE detector_samples_new (
    id         INTEGER PRIMARY KEY AUTOINCREMENT,
    object_id  INTEGER NOT NULL REFERENCES objects_new (id) ON DELETE CASCADE,
    label      TEXT    NOT NULL CHECK (label IN ('frontal', 'side', 'negative')),
    width      INTEGER NOT NULL,
    height     INTEGER NOT NULL,
    image      BLOB    NOT NULL,
    created_at TEXT    NOT NULL
);
INSERT INTO detector_samples_new SELECT id, object_id, label, width, height, image, created_at FROM detector_samples;

CREATE TABLE detectors_new (
    id           INTEGER PRIMARY KEY AUTOINCREMENT,
    object_id    INTEGER NOT NULL REFERENCES objects_new (id) ON DELETE CASCADE,
    version      INTEGER NOT NULL,
    model_json   TEXT    NOT NULL,
    summary_json TEXT    NOT NULL,
    created_at   TEXT    NOT NULL,
    UNIQUE (object_id, version)
);
INSERT INTO detectors_new SELECT id, object_id, version, model_json, summary_json, created_at FROM detectors;

CREATE TABLE frames_new (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    camera_id   INTEGER NOT NULL REFERENCES cameras_new (id) ON DELETE CASCADE,
    mode        TEXT    NOT NULL,
    status      TEXT    NOT NULL,
    captured_at TEXT    NOT NULL,
    result_json TEXT
);
INSERT INTO frames_new SELECT id, camera_id, mode, status, captured_at, result_json FROM frames;

CREATE TABLE devices_new (
    id            INTEGER PRIMARY KEY AUTOINCREMENT,
    site_id       INTEGER NOT NULL REFERENCES sites_new (id) ON DELETE CASCADE,
    name          TEXT    NOT NULL,
    kind          TEXT    NOT NULL CHECK (kind IN ('llrp', 'impinj-iot')),
    host          TEXT,
    port          INTEGER NOT NULL,
    -- {"<antenna id>": "<reader name>"}
    antennas_json TEXT    NOT NULL,
    enabled       INTEGER NOT NULL,
    created_at    TEXT    NOT NULL,
    UNIQUE (site_id, name)
);
INSERT INTO devices_new SELECT id, site_id, name, kind, host, port, antennas_json, enabled, created_at FROM devices;

DROP TABLE object_locations;
DROP TABLE object_tags;
DROP TABLE frames;
DROP TABLE detectors;
DROP TABLE detector_samples;
DROP TABLE captures;
DROP TABLE fingerprints;
DROP TABLE readers;
DROP TABLE devices;
DROP TABLE cameras;
DROP TABLE objects;
DROP TABLE sites;

ALTER TABLE sites_new RENAME TO sites;
ALTER TABLE readers_new RENAME TO readers;
ALTER TABLE fingerprints_new RENAME TO fingerprints;
ALTER TABLE objects_new RENAME TO objects;
ALTER TABLE object_tags_new RENAME TO object_tags;
ALTER TABLE object_locations_new RENAME TO object_locations;
ALTER TABLE captures_new RENAME TO captures;
ALTER TABLE cameras_new RENAME TO cameras;
ALTER TABLE detector_samples_new RENAME TO detector_samples;
ALTER TABLE detectors_new RENAME TO detectors;
ALTER TABLE frames_new RENAME TO frames;
ALTER TABLE devices_new RENAME TO devices;

CREATE INDEX fingerprints_by_site ON fingerprints (site_id, survey);
CREATE INDEX object_tags_by_object ON object_tags (object_id);
CREATE INDEX detector_samples_by_object ON detector_samples (object_id, label);
CREATE INDEX frames_by_camera ON frames (camera_id, id);
