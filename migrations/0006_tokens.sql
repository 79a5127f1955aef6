-- API tokens. Only the SHA-256 of each token is kept; the token itself is shown once, at
-- creation. A revoked token keeps its row (revoked_at set), so the database still "holds a
-- token" and authentication stays on after every token is revoked.

CREATE TABLE tokens (
    id         INTEGER PRIMARY KEY AUTOINCREMENT,
    name       TEXT    NOT NULL UNIQUE,
    role       TEXT    NOT NULL CHECK (role IN ('admin', 'installer', 'device', 'viewer', 'metrics')),
    -- The one site a device token may write to; NULL for every other role.
    site_id    INTEGER,
    hash       TEXT    NOT NULL UNIQUE,
    created_at TEXT    NOT NULL,
    revoked_at TEXT,
    CHECK ((role = 'device') = (site_id IS NOT NULL))
);
