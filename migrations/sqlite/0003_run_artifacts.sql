-- Run artifacts: the files a worker renders at the end of a computed run (final density
-- PNGs, energy/Q(t) plot, time series CSV, final snapshot VTU gzip-compressed), kept per
-- result so that a run reusing a cached result serves the files of the run that computed
-- it, and so that every node sharing the database can serve them. `data` holds the bytes
-- (the default store, size-capped by --artifact-max-bytes); with --artifact-dir it is NULL
-- and `path` names the file under that directory instead.

CREATE TABLE artifacts (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    result_id        INTEGER NOT NULL REFERENCES results(id) ON DELETE CASCADE,
    name             TEXT    NOT NULL,
    content_type     TEXT    NOT NULL,
    -- 'gzip' when the stored bytes are compressed (served as Content-Encoding: gzip).
    content_encoding TEXT,
    -- Stored bytes (compressed size for gzip).
    size             INTEGER NOT NULL,
    data             BLOB,
    path             TEXT,
    created_at       INTEGER NOT NULL,
    UNIQUE (result_id, name),
    CHECK ((data IS NULL) <> (path IS NULL))
);
