-- PostgreSQL twin of migrations/0009: objects fixed at a known floor position, whose readings
-- measure each reader's drift since the survey.
CREATE TABLE reference_tags (
    object_id  BIGINT           PRIMARY KEY REFERENCES objects (id) ON DELETE CASCADE,
    x          DOUBLE PRECISION NOT NULL,
    y          DOUBLE PRECISION NOT NULL,
    created_at TIMESTAMPTZ      NOT NULL
);
