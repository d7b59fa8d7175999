-- Sweep service schema (SQLite). Times are integer milliseconds since the Unix epoch,
-- written by the application (not by SQL's clock) so SQLite and PostgreSQL agree.

CREATE TABLE sweeps (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    name             TEXT    NOT NULL,
    -- The request as submitted, and the resolved base scenario and expanded axes.
    request_json     TEXT    NOT NULL,
    base_json        TEXT    NOT NULL,
    axes_json        TEXT    NOT NULL,
    idempotency_key  TEXT    UNIQUE,
    -- Hash of the request body: the same key with another body is a client error.
    request_hash     TEXT    NOT NULL,
    max_attempts     INTEGER NOT NULL,
    created_at       INTEGER NOT NULL,
    cancelled_at     INTEGER
);

-- One computed result per scenario content hash (hash covers the code version), so an
-- identical grid point in any sweep reuses it instead of running again.
CREATE TABLE results (
    id                            INTEGER PRIMARY KEY AUTOINCREMENT,
    scenario_hash                 TEXT    NOT NULL UNIQUE,
    code_version                  TEXT    NOT NULL,
    class                         TEXT    NOT NULL,
    q                             REAL    NOT NULL,
    fragment_count                INTEGER NOT NULL,
    largest_remnant_mass_fraction REAL    NOT NULL,
    largest_remnant_density       REAL    NOT NULL,
    wall_seconds                  REAL    NOT NULL,
    particle_steps_per_second     REAL    NOT NULL,
    result_json                   TEXT    NOT NULL,
    -- The run and attempt that produced it (audit of "written exactly once").
    run_id                        INTEGER NOT NULL,
    attempt                       INTEGER NOT NULL,
    created_at                    INTEGER NOT NULL
);

CREATE TABLE runs (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    sweep_id         INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    point_index      INTEGER NOT NULL,
    params_json      TEXT    NOT NULL,
    scenario_json    TEXT    NOT NULL,
    scenario_hash    TEXT    NOT NULL,
    state            TEXT    NOT NULL
        CHECK (state IN ('pending', 'running', 'succeeded', 'failed', 'cancelled')),
    -- Incremented by every claim: the fencing token of the current lease.
    attempt          INTEGER NOT NULL DEFAULT 0,
    -- Attempts that ended in a retryable failure (panic, lost lease); bounded by max_attempts.
    failures         INTEGER NOT NULL DEFAULT 0,
    max_attempts     INTEGER NOT NULL,
    available_at     INTEGER NOT NULL,
    lease_until      INTEGER,
    worker_id        TEXT,
    heartbeat_at     INTEGER,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    progress         REAL    NOT NULL DEFAULT 0,
    started_at       INTEGER,
    finished_at      INTEGER,
    result_id        INTEGER REFERENCES results(id),
    reused           INTEGER NOT NULL DEFAULT 0,
    error_kind       TEXT,
    error_message    TEXT,
    error_json       TEXT,
    UNIQUE (sweep_id, point_index)
);

-- The claim query: oldest available pending run.
CREATE INDEX runs_claim ON runs (state, available_at, id);
-- The rescuer: running runs by lease expiry.
CREATE INDEX runs_lease ON runs (state, lease_until);
CREATE INDEX runs_sweep_state ON runs (sweep_id, state);
CREATE INDEX runs_hash ON runs (scenario_hash);
