-- PostgreSQL twin of migrations/0007: a site's matching method, the tracker's RSSI change
-- threshold (NULL: the tracker's default), and whether the "not heard" fill follows the survey.
ALTER TABLE sites ADD COLUMN method TEXT NOT NULL DEFAULT 'wknn';
ALTER TABLE sites ADD COLUMN change_db DOUBLE PRECISION;
ALTER TABLE sites ADD COLUMN fill_from_survey BOOLEAN NOT NULL DEFAULT TRUE;
