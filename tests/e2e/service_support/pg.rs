//! A throw-away PostgreSQL database for end-to-end tests, on the local server (trust auth;
//! `ACCRETE_TEST_PG_URL` overrides `postgres://postgres@127.0.0.1:5432/test`, only the
//! database name is replaced). The service creates it on first connect; it is dropped
//! (`WITH (FORCE)`) when the guard goes out of scope, also when the test fails.

pub struct ScratchDb {
    pub url: String,
}

impl ScratchDb {
    pub fn new(prefix: &str) -> ScratchDb {
        let server = std::env::var("ACCRETE_TEST_PG_URL")
            .unwrap_or_else(|_| "postgres://postgres@127.0.0.1:5432/test".to_string());
        let server = server.split('?').next().unwrap_or_default();
        let base = server.rsplit_once('/').map_or(server, |(base, _)| base);
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos();
        ScratchDb { url: format!("{base}/accrete_test_{prefix}_{}_{nanos}", std::process::id()) }
    }
}

impl Drop for ScratchDb {
    fn drop(&mut self) {
        let url = self.url.clone();
        // Drop cannot await, and may run inside a runtime: drop on a thread of its own.
        let dropped = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
            rt.block_on(accrete_service::storage::postgres::drop_database(&url))
        })
        .join();
        if let Ok(Err(e)) = dropped {
            eprintln!("could not drop scratch database {}: {e}", self.url);
        }
    }
}
