-- EPCs are stored in one spelling, upper-case hex without separators, so that a tag registered
-- as `3034-35fc-…` matches the `303435FC…` that readers report. Where two spellings of one tag
-- were both stored, the canonical one is kept and the other, a duplicate, goes.
UPDATE OR IGNORE object_tags
SET epc = UPPER(REPLACE(REPLACE(REPLACE(REPLACE(epc, '-', ''), ':', ''), ' ', ''), char(9), ''));

DELETE FROM object_tags
WHERE epc <> UPPER(REPLACE(REPLACE(REPLACE(REPLACE(epc, '-', ''), ':', ''), ' ', ''), char(9), ''));

UPDATE captures
SET epc = UPPER(REPLACE(REPLACE(REPLACE(REPLACE(epc, '-', ''), ':', ''), ' ', ''), char(9), ''));
