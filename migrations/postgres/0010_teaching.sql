-- PostgreSQL twin of migrations/0010: where a sample came from, and the crops the service
-- proposes as positives while they wait for an operator.
ALTER TABLE detector_samples ADD COLUMN origin TEXT NOT NULL DEFAULT 'upload'
    CHECK (origin IN ('upload', 'drawn', 'proposal', 'heard_elsewhere'));

CREATE TABLE sample_proposals (
    id          BIGINT      GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
    object_id   BIGINT      NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    camera_id   BIGINT      NOT NULL REFERENCES cameras (id) ON DELETE CASCADE,
    frame_id    BIGINT      NOT NULL,
    view        TEXT        NOT NULL CHECK (view IN ('frontal', 'side')),
    x           BIGINT      NOT NULL,
    y           BIGINT      NOT NULL,
    width       BIGINT      NOT NULL,
    height      BIGINT      NOT NULL,
    image       BYTEA       NOT NULL,
    captured_at TIMESTAMPTZ NOT NULL,
    created_at  TIMESTAMPTZ NOT NULL
);
CREATE INDEX sample_proposals_by_object ON sample_proposals (object_id, id);
