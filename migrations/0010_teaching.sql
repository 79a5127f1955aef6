-- Teaching from live frames. A sample says where it came from: an upload, a box an operator
-- drew on a frame, an accepted RFID-assisted proposal, or a frame in which the object's tag was
-- heard out of the camera's view (a whole-scene negative).
ALTER TABLE detector_samples ADD COLUMN origin TEXT NOT NULL DEFAULT 'upload'
    CHECK (origin IN ('upload', 'drawn', 'proposal', 'heard_elsewhere'));

-- Crops the service proposes as positives, waiting for an operator. The crop is kept here, so a
-- proposal outlives the frame's images; only the newest few per object are kept.
CREATE TABLE sample_proposals (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    object_id   INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
    camera_id   INTEGER NOT NULL REFERENCES cameras (id) ON DELETE CASCADE,
    frame_id    INTEGER NOT NULL,
    view        TEXT    NOT NULL CHECK (view IN ('frontal', 'side')),
    x           INTEGER NOT NULL,
    y           INTEGER NOT NULL,
    width       INTEGER NOT NULL,
    height      INTEGER NOT NULL,
    image       BLOB    NOT NULL,
    captured_at TEXT    NOT NULL,
    created_at  TEXT    NOT NULL
);
CREATE INDEX sample_proposals_by_object ON sample_proposals (object_id, id);
