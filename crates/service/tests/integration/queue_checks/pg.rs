//! A throw-away PostgreSQL database per test, on the local server (trust auth): created by
//! the store on first connect, dropped (with `WITH (FORCE)`) when the guard goes out of
//! scope, also when the test panics. `ACCRETE_TEST_PG_URL` names the server and user
//! (default `postgres://postgres@127.0.0.1:5432/test`; only the database name is replaced).

use std::sync::atomic::{AtomicU32, Ordering};

use accrete_service::storage::{self, DynStore};

pub struct ScratchDb {
    pub url: String,
}

static COUNTER: AtomicU32 = AtomicU32::new(0);

impl ScratchDb {
    pub fn new() -> ScratchDb {
        let server = std::env::var("ACCRETE_TEST_PG_URL")
            .unwrap_or_else(|_| "postgres://postgres@127.0.0.1:5432/test".to_string());
        let server = server.split('?').next().unwrap_or_default();
        let base = server.rsplit_once('/').map_or(server, |(base, _)| base);
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos();
        let name = format!("accrete_test_{}_{}_{}", std::process::id(), nanos, COUNTER.fetch_add(1, Ordering::Relaxed));
        ScratchDb { url: format!("{base}/{name}") }
    }

    /// Connect a store to the scratch database (creating and migrating it); a server that
    /// cannot be reached fails the test with a message saying so.
    pub async fn store(&self) -> DynStore {
        match storage::connect(&self.url).await {
            Ok(s) => s,
            Err(e) => panic!(
                "PostgreSQL is not reachable for the PostgreSQL backend tests ({}: {e}); start the \
                 local server (`bash .ci/run` does) or set ACCRETE_TEST_PG_URL",
                self.url
            ),
        }
    }
}

impl Drop for ScratchDb {
    fn drop(&mut self) {
        let url = self.url.clone();
        // Drop cannot await, and may run inside a runtime: drop on a thread of its own.
        let dropped = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
            rt.block_on(storage::postgres::drop_database(&url))
        })
        .join();
        if let Ok(Err(e)) = dropped {
            eprintln!("could not drop scratch database {}: {e}", self.url);
        }
    }
}
