-- PostgreSQL twin of migrations/0003: real reader devices, LLRP readers tagsight connects to
-- and Impinj IoT readers that post to it.

CREATE TABLE devices (
    id            BIGINT      GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    site_id       BIGINT      NOT NULL REFERENCES sites (id) ON DELETE CASCADE,
    name          TEXT        NOT NULL,
    kind          TEXT        NOT NULL CHECK (kind IN ('llrp', 'impinj-iot')),
    host          TEXT,
    port          BIGINT      NOT NULL,
    -- {"<antenna id>": "<reader name>"}
    antennas_json TEXT        NOT NULL,
    enabled       BOOLEAN     NOT NULL,
    created_at    TIMESTAMPTZ NOT NULL,
    UNIQUE (site_id, name)
);
