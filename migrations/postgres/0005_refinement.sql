-- Adaptive refinement (crate::refine): the validated `refine` of the request (NULL: the
-- sweep has none), and when refinement found nothing more to add. Refinement keeps no
-- tree: the points a step adds are derived from the stored runs and their results alone.
ALTER TABLE sweeps ADD COLUMN refine_json TEXT;
ALTER TABLE sweeps ADD COLUMN refined_at BIGINT;
-- A run's refinement level (0: the initial grid) and its lattice point ("SLICE|COORD",
-- refine::PointId::key) on sweeps with refinement. The unique key makes a refinement step
-- idempotent: a step repeated after a crash, or taken by two nodes at once, inserts
-- nothing twice. (NULL keys, on sweeps without refinement, never conflict.)
ALTER TABLE runs ADD COLUMN level BIGINT NOT NULL DEFAULT 0;
ALTER TABLE runs ADD COLUMN point_key TEXT;
CREATE UNIQUE INDEX runs_point_key ON runs (sweep_id, point_key);
-- The sweep aggregate also counts refined points: keep it answered from the index alone.
CREATE INDEX runs_sweep_totals ON runs (sweep_id, state, reused, progress, started_at, finished_at, level);
DROP INDEX runs_sweep_counts;
