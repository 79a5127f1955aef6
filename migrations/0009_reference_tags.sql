-- Objects fixed at a known floor position: their readings measure each reader's drift since
-- the survey. An object is a reference tag or not; deleting it deletes the mark.
CREATE TABLE reference_tags (
    object_id INTEGER PRIMARY KEY REFERENCES objects(id) ON DELETE CASCADE,
    x REAL NOT NULL,
    y REAL NOT NULL,
    created_at TEXT NOT NULL
);
