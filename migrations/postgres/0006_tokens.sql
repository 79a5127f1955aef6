-- PostgreSQL twin of migrations/0006: API tokens, kept as their SHA-256 only. A revoked token
-- keeps its row, so authentication stays on after every token is revoked.

CREATE TABLE tokens (
    id         BIGINT      GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    name       TEXT        NOT NULL UNIQUE,
    role       TEXT        NOT NULL CHECK (role IN ('admin', 'installer', 'device', 'viewer', 'metrics')),
    -- The one site a device token may write to; NULL for every other role.
    site_id    BIGINT,
    hash       TEXT        NOT NULL UNIQUE,
    created_at TIMESTAMPTZ NOT NULL,
    revoked_at TIMESTAMPTZ,
    CHECK ((role = 'device') = (site_id IS NOT NULL))
);
