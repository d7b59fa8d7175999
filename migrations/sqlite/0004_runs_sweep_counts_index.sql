-- A sweep's run counts, progress and first/last times are aggregated from its runs on
-- every read. This index holds every column that aggregate reads, so it is answered from
-- the index alone (no visit to the wide run rows with their scenario JSON). It replaces
-- runs_sweep_state, of which it is an extension.
CREATE INDEX runs_sweep_counts ON runs (sweep_id, state, reused, progress, started_at, finished_at);
DROP INDEX runs_sweep_state;
