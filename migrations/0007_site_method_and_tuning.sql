-- How a site matches live RSSI (`wknn` over the reference points, or `field`: the interpolated
-- per-reader field), the tracker's RSSI change threshold (NULL: the tracker's default), and
-- whether the "not heard" fill still follows the survey (cleared once a client sets it).
ALTER TABLE sites ADD COLUMN method TEXT NOT NULL DEFAULT 'wknn';
ALTER TABLE sites ADD COLUMN change_db REAL;
ALTER TABLE sites ADD COLUMN fill_from_survey INTEGER NOT NULL DEFAULT 1;
