//! The SQL of both backends, written once. Statements use what SQLite and PostgreSQL agree
//! on (`$n` placeholders, `CAST(… AS BIGINT)`, `TRUE`/`FALSE`, `ON CONFLICT`, `RETURNING`);
//! the few real differences are the [`Dialect`] constants, and how the pools are opened
//! lives in `storage/sqlite.rs` and `storage/postgres.rs`.
//!
//! Generic over `sqlx::Database` rather than sqlx's `Any` driver: `Any` decodes SQLite's
//! integer booleans as integers (so `bool` columns would need casts in every statement) and
//! opens connections from a URL only (losing SQLite's busy timeout and read-only pool),
//! while each concrete driver keeps its own types and options. The price is the `where`
//! clause on the two `impl` blocks: Rust does not carry a trait's `where` clauses to its
//! users, so [`Dialect`] cannot hold them.
//!
//! Every statement on a claimed run is fenced by `id AND attempt AND state = 'running'`:
//! a stale worker can never overwrite a newer attempt. On PostgreSQL,
//! under READ COMMITTED, a fenced `UPDATE` that waited on a concurrent one re-checks its
//! condition on the newest row version, so the fence holds across machines too.

mod queue;
mod refined_points;
mod rows;
mod sweeps;
mod transfer;

use sqlx::{Database, Decode, Encode, Pool, Type};

/// What really differs between the backends' SQL.
pub trait Dialect: Database<QueryResult: RowsAffected> {
    /// Ends the claim's subquery. PostgreSQL locks the chosen row and skips rows other
    /// claimers hold, so claimers on any number of machines never wait on each other;
    /// SQLite has one writer at a time and needs nothing.
    const CLAIM_LOCK: &'static str;
    /// Begins a multi-statement write. SQLite takes the write lock at the first statement
    /// (`IMMEDIATE`), so a second process on the file waits instead of failing on a lock
    /// upgrade; PostgreSQL locks rows as it goes.
    const BEGIN_WRITE: &'static str;
    /// Ends a `SELECT` of one row that a transaction is about to act on (a refinement
    /// step on its sweep). PostgreSQL locks it until commit, so two nodes take a sweep's
    /// steps one after the other; SQLite's write transaction already excludes all others.
    const ROW_LOCK: &'static str;
}

impl Dialect for sqlx::Sqlite {
    const CLAIM_LOCK: &'static str = "";
    const BEGIN_WRITE: &'static str = "BEGIN IMMEDIATE";
    const ROW_LOCK: &'static str = "";
}

impl Dialect for sqlx::Postgres {
    const CLAIM_LOCK: &'static str = "FOR UPDATE SKIP LOCKED";
    const BEGIN_WRITE: &'static str = "BEGIN";
    const ROW_LOCK: &'static str = "FOR UPDATE";
}

/// How many rows a statement changed (sqlx has it on each driver's result type, not in a trait).
pub trait RowsAffected {
    fn rows_affected(&self) -> u64;
}

impl RowsAffected for sqlx::sqlite::SqliteQueryResult {
    fn rows_affected(&self) -> u64 {
        self.rows_affected()
    }
}

impl RowsAffected for sqlx::postgres::PgQueryResult {
    fn rows_affected(&self) -> u64 {
        self.rows_affected()
    }
}

/// A Rust type stored in one column of backend `DB`, read and written. (sqlx encodes
/// `Option<T>` per driver, so the statements' `where` clauses name those separately.)
pub trait Column<DB: Database>: for<'q> Encode<'q, DB> + for<'r> Decode<'r, DB> + Type<DB> + Send + Sync {}

impl<DB: Database, T> Column<DB> for T where T: for<'q> Encode<'q, DB> + for<'r> Decode<'r, DB> + Type<DB> + Send + Sync {}

/// A store on either backend. All writes go through `writer`; SQLite gives it one
/// connection (the single writer path: claims and result writes queue up in-process
/// instead of racing for the file's lock) and reads use a separate read-only pool that
/// never blocks on the WAL. PostgreSQL uses one pool for both.
pub struct SqlStore<DB: Database> {
    pub(super) writer: Pool<DB>,
    pub(super) reader: Pool<DB>,
}

impl<DB: Dialect> SqlStore<DB> {
    /// A write transaction, begun as the dialect says.
    async fn begin_write(&self) -> sqlx::Result<sqlx::Transaction<'static, DB>> {
        self.writer.begin_with(DB::BEGIN_WRITE).await
    }
}
