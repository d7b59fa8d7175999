-- The outcome map shows the sub-label and whether the outcome had settled at t_end
-- (NULL for results stored before the classifier assessed it).
ALTER TABLE results ADD COLUMN sub_label TEXT;
ALTER TABLE results ADD COLUMN settled BOOLEAN;
