-- Real reader devices: LLRP readers tagsight connects to, and Impinj IoT readers that post to it.

CREATE TABLE devices (
    id            INTEGER PRIMARY KEY,
    site_id       INTEGER NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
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
