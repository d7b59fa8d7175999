//! SQLite backend: opens the pools of a [`SqlStore`]. WAL journal, busy timeout and
//! foreign keys are set on every connection (sqlx applies connect options per connection).
//! All writes go through a pool with a single connection (the one writer path); reads use
//! a separate read-only pool and never block on WAL. The statements are in `sql/`.

use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::Sqlite;

use super::{SqlStore, StoreError, StoreResult};

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations/sqlite");

/// Open (creating the file if needed) and migrate the SQLite database named by `url`.
pub async fn connect(url: &str) -> StoreResult<SqlStore<Sqlite>> {
    let options = SqliteConnectOptions::from_str(url)?
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        .busy_timeout(Duration::from_secs(30))
        .foreign_keys(true);
    let in_memory = url.contains(":memory:") || url.contains("mode=memory");
    if !in_memory {
        check_directory(options.get_filename())?;
    }
    let writer = SqlitePoolOptions::new()
        .max_connections(1)
        // An in-memory database lives only as long as its connection.
        .min_connections(if in_memory { 1 } else { 0 })
        .idle_timeout(if in_memory { None } else { Some(Duration::from_secs(600)) })
        .max_lifetime(if in_memory { None } else { Some(Duration::from_secs(3600)) })
        .connect_with(options.clone())
        .await?;
    MIGRATOR.run(&writer).await?;
    // Separate read connections would see a different in-memory database.
    let reader = if in_memory {
        writer.clone()
    } else {
        // A short acquire timeout: a read that cannot get a connection soon is better
        // answered 503 than after half a minute (the API also sheds load before this).
        SqlitePoolOptions::new()
            .max_connections(4)
            .acquire_timeout(Duration::from_secs(5))
            .connect_with(options.read_only(true))
            .await?
    };
    Ok(SqlStore { writer, reader })
}

/// SQLite creates the file but not its directory; say which directory is missing.
fn check_directory(file: &std::path::Path) -> StoreResult<()> {
    let dir = match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => return Ok(()),
    };
    if dir.is_dir() {
        Ok(())
    } else {
        Err(StoreError::Open(format!(
            "cannot create the SQLite database {}: the directory {} does not exist (create it, or give another --database-url)",
            file.display(),
            dir.display()
        )))
    }
}
