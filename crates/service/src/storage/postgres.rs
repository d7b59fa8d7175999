//! PostgreSQL backend: the path for workers on many machines sharing one database. Opens
//! the pool of a [`SqlStore`]; the statements are in `sql/`, shared with SQLite, and differ
//! only where [`Dialect`](super::Dialect) says (a claim skips rows other claimers hold
//! locked, so any number of claimers in any number of processes each take a different run
//! without waiting on each other).
//!
//! The database named by the URL is created if it does not exist (like SQLite's file) and
//! migrated from `migrations/postgres/`; sqlx holds an advisory lock while migrating, so
//! several processes may start at once.

use std::str::FromStr;
use std::time::Duration;

use sqlx::migrate::MigrateDatabase;
use sqlx::postgres::{PgConnectOptions, PgPoolOptions};
use sqlx::Postgres;

use super::{SqlStore, StoreError, StoreResult};

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/postgres");

/// SQLSTATE of "database does not exist" and "database already exists"; two concurrent
/// `CREATE DATABASE` of one name can also fail on the catalog's unique index instead.
const INVALID_CATALOG_NAME: &str = "3D000";
const DUPLICATE_DATABASE: &str = "42P04";
const UNIQUE_VIOLATION: &str = "23505";

/// How long the first connection may take before start-up gives up.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// Connect to (creating if needed) and migrate the PostgreSQL database named by `url`.
/// One pool serves reads and writes: PostgreSQL needs no single-writer path.
pub async fn connect(url: &str) -> StoreResult<SqlStore<Postgres>> {
    let options = PgConnectOptions::from_str(url)?;
    let pool_options = || {
        PgPoolOptions::new()
            .max_connections(8)
            .acquire_timeout(Duration::from_secs(30))
            .idle_timeout(Some(Duration::from_secs(600)))
            .max_lifetime(Some(Duration::from_secs(3600)))
    };
    // One plain connection first: a pool retries until its acquire timeout and then
    // only says "pool timed out"; this gives the real reason (refused, unknown host,
    // password) within a few seconds, with the host in the message.
    let target = format!("{}:{}/{}", options.get_host(), options.get_port(), options.get_database().unwrap_or(""));
    let probe =
        tokio::time::timeout(CONNECT_TIMEOUT, <sqlx::PgConnection as sqlx::Connection>::connect_with(&options)).await;
    let unreachable = |why: String| StoreError::Open(format!("cannot connect to PostgreSQL at {target}: {why}"));
    match probe {
        Err(_) => return Err(unreachable(format!("no answer within {} s", CONNECT_TIMEOUT.as_secs()))),
        Ok(Err(e)) if sqlstate(&e).as_deref() == Some(INVALID_CATALOG_NAME) => create_database(url).await?,
        Ok(Err(e)) => return Err(unreachable(e.to_string())),
        Ok(Ok(conn)) => {
            let _ = sqlx::Connection::close(conn).await;
        }
    }
    let pool = pool_options().connect_with(options).await?;
    MIGRATOR.run(&pool).await?;
    Ok(SqlStore { writer: pool.clone(), reader: pool })
}

fn sqlstate(e: &sqlx::Error) -> Option<String> {
    match e {
        sqlx::Error::Database(d) => d.code().map(|c| c.into_owned()),
        _ => None,
    }
}

/// Create the database named by `url` (through the server's `postgres` maintenance
/// database); a concurrent creation by another process is not an error.
pub async fn create_database(url: &str) -> StoreResult<()> {
    match Postgres::create_database(url).await {
        Ok(()) => Ok(()),
        Err(e) if matches!(sqlstate(&e).as_deref(), Some(DUPLICATE_DATABASE | UNIQUE_VIOLATION)) => Ok(()),
        Err(e) => Err(e.into()),
    }
}

/// Drop the database named by `url`, closing other sessions on it (`WITH (FORCE)`); no
/// error if it does not exist. For tests and tear-down tooling, never called by the service.
pub async fn drop_database(url: &str) -> StoreResult<()> {
    Ok(Postgres::force_drop_database(url).await?)
}
