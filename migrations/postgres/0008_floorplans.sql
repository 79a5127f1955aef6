-- PostgreSQL twin of migrations/0008: a site's floor plan, the GeoJSON its installer sent,
-- validated before it is stored, one per site.
CREATE TABLE floorplans (
    site_id    BIGINT      PRIMARY KEY REFERENCES sites (id) ON DELETE CASCADE,
    geojson    TEXT        NOT NULL,
    updated_at TIMESTAMPTZ NOT NULL
);
