-- Sites, their readers (fingerprint dimensions), surveyed fingerprints, tagged objects and
-- the latest location of every object.

CREATE TABLE sites (
    id               INTEGER PRIMARY KEY,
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

CREATE TABLE readers (
    id      INTEGER PRIMARY KEY,
    site_id INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name    TEXT    NOT NULL,
    x       REAL    NOT NULL,
    y       REAL    NOT NULL,
    z       REAL    NOT NULL,
    UNIQUE (site_id, name)
);

-- rssi_json maps reader name -> mean dBm (null = not heard); names are the API's identifiers
-- for readers, and a deleted reader's column is ignored when the survey is built.
CREATE TABLE fingerprints (
    id            INTEGER PRIMARY KEY,
    site_id       INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    x             REAL    NOT NULL,
    y             REAL    NOT NULL,
    z             REAL    NOT NULL,
    survey        TEXT    NOT NULL,
    rssi_json     TEXT    NOT NULL,
    rssi_std_json TEXT,
    samples       INTEGER,
    created_at    TEXT    NOT NULL
);
CREATE INDEX fingerprints_by_site ON fingerprints (site_id, survey);

CREATE TABLE objects (
    id            INTEGER PRIMARY KEY,
    site_id       INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name          TEXT    NOT NULL,
    width_m       REAL    NOT NULL,
    height_m      REAL    NOT NULL,
    window_width  INTEGER NOT NULL,
    window_height INTEGER NOT NULL,
    created_at    TEXT    NOT NULL,
    UNIQUE (site_id, name)
);

-- A tag identifies one object within a site.
CREATE TABLE object_tags (
    site_id   INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    epc       TEXT    NOT NULL,
    object_id INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    PRIMARY KEY (site_id, epc)
);
CREATE INDEX object_tags_by_object ON object_tags (object_id);

CREATE TABLE object_locations (
    object_id INTEGER PRIMARY KEY REFERENCES objects (id) ON DELETE CASCADE,
    x         REAL    NOT NULL,
    y         REAL    NOT NULL,
    z         REAL    NOT NULL,
    error_m   REAL    NOT NULL,
    source    TEXT    NOT NULL,
    timestamp TEXT    NOT NULL,
    frame_id  INTEGER,
    camera_id INTEGER
);

-- A survey capture averages one tag's readings over a window into a new fingerprint.
CREATE TABLE captures (
    id             INTEGER PRIMARY KEY,
    site_id        INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    epc            TEXT    NOT NULL,
    x              REAL    NOT NULL,
    y              REAL    NOT NULL,
    z              REAL    NOT NULL,
    survey         TEXT    NOT NULL,
    duration_ms    INTEGER NOT NULL,
    status         TEXT    NOT NULL,
    reads          INTEGER NOT NULL DEFAULT 0,
    fingerprint_id INTEGER REFERENCES fingerprints (id) ON DELETE SET NULL,
    error          TEXT,
    started_at     TEXT    NOT NULL
);
