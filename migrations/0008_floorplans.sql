-- A site's floor plan: the GeoJSON FeatureCollection its installer sent (walls, named zones,
-- named landmarks, site metres), validated before it is stored, one per site.
CREATE TABLE floorplans (
    site_id    INTEGER PRIMARY KEY REFERENCES sites (id) ON DELETE CASCADE,
    geojson    TEXT    NOT NULL,
    updated_at TEXT    NOT NULL
);
