-- PostgreSQL twin of migrations/0001: sites, their readers (fingerprint dimensions), surveyed
-- fingerprints, tagged objects and the latest location of every object.
--
-- Types, the same for every PostgreSQL migration: ids are BIGINT identities (never reused,
-- as SQLite's AUTOINCREMENT since 0005), integers BIGINT, reals DOUBLE PRECISION, times
-- TIMESTAMPTZ, flags BOOLEAN, images BYTEA, JSON documents TEXT (kept byte for byte, as SQLite
-- keeps them).

CREATE TABLE sites (
    id               BIGINT           GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    name             TEXT             NOT NULL UNIQUE,
    width_m          DOUBLE PRECISION NOT NULL,
    length_m         DOUBLE PRECISION NOT NULL,
    default_rssi_dbm DOUBLE PRECISION NOT NULL DEFAULT -90,
    k                BIGINT           NOT NULL DEFAULT 4,
    weighting        TEXT             NOT NULL DEFAULT 'idw',
    missing          TEXT             NOT NULL DEFAULT 'penalty',
    window_ms        BIGINT           NOT NULL DEFAULT 1000,
    delta_m          DOUBLE PRECISION,
    created_at       TIMESTAMPTZ      NOT NULL
);

CREATE TABLE readers (
    id      BIGINT           GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    site_id BIGINT           NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name    TEXT             NOT NULL,
    x       DOUBLE PRECISION NOT NULL,
    y       DOUBLE PRECISION NOT NULL,
    z       DOUBLE PRECISION NOT NULL,
    UNIQUE (site_id, name)
);

-- rssi_json maps reader name -> mean dBm (null = not heard).
CREATE TABLE fingerprints (
    id            BIGINT           GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    site_id       BIGINT           NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    x             DOUBLE PRECISION NOT NULL,
    y             DOUBLE PRECISION NOT NULL,
    z             DOUBLE PRECISION NOT NULL,
    survey        TEXT             NOT NULL,
    rssi_json     TEXT             NOT NULL,
    rssi_std_json TEXT,
    samples       BIGINT,
    created_at    TIMESTAMPTZ      NOT NULL
);
CREATE INDEX fingerprints_by_site ON fingerprints (site_id, survey);

CREATE TABLE objects (
    id            BIGINT           GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    site_id       BIGINT           NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name          TEXT             NOT NULL,
    width_m       DOUBLE PRECISION NOT NULL,
    height_m      DOUBLE PRECISION NOT NULL,
    window_width  BIGINT           NOT NULL,
    window_height BIGINT           NOT NULL,
    created_at    TIMESTAMPTZ      NOT NULL,
    UNIQUE (site_id, name)
);

-- A tag identifies one object within a site.
CREATE TABLE object_tags (
    site_id   BIGINT NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    epc       TEXT   NOT NULL,
    object_id BIGINT NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    PRIMARY KEY (site_id, epc)
);
CREATE INDEX object_tags_by_object ON object_tags (object_id);

CREATE TABLE object_locations (
    object_id BIGINT           PRIMARY KEY REFERENCES objects (id) ON DELETE CASCADE,
    x         DOUBLE PRECISION NOT NULL,
    y         DOUBLE PRECISION NOT NULL,
    z         DOUBLE PRECISION NOT NULL,
    error_m   DOUBLE PRECISION NOT NULL,
    source    TEXT             NOT NULL,
    timestamp TIMESTAMPTZ      NOT NULL,
    frame_id  BIGINT,
    camera_id BIGINT
);

-- A survey capture averages one tag's readings over a window into a new fingerprint.
CREATE TABLE captures (
    id             BIGINT           GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    site_id        BIGINT           NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    epc            TEXT             NOT NULL,
    x              DOUBLE PRECISION NOT NULL,
    y              DOUBLE PRECISION NOT NULL,
    z              DOUBLE PRECISION NOT NULL,
    survey         TEXT             NOT NULL,
    duration_ms    BIGINT           NOT NULL,
    status         TEXT             NOT NULL,
    reads          BIGINT           NOT NULL DEFAULT 0,
    fingerprint_id BIGINT           REFERENCES fingerprints (id) ON DELETE SET NULL,
    error          TEXT,
    started_at     TIMESTAMPTZ      NOT NULL
);
