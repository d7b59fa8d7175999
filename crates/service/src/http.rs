//! The HTTP server loop: a cap on open connections, a header-read timeout that also closes
//! idle keep-alive and silent connections, and graceful shutdown. `axum::serve` has none of
//! these settings, so this is its accept loop with hyper-util's builder configured: a
//! client that connects and sends nothing, or sends half a header, is dropped after
//! `header_timeout`; one that sends half a body is answered 408 by the body deadline (see
//! `api::limits`). At the cap the loop keeps accepting and closes the connection that has
//! been idle (or waiting for its headers) longest, so a new client such as a health check
//! is served at once instead of waiting for an idle one to time out.

use std::collections::HashMap;
use std::convert::Infallible;
use std::pin::Pin;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::Router;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto::Builder;
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::{watch, Notify};
use tower::ServiceExt;

/// Open-file descriptors kept free for the database, the log and run outputs.
const RESERVED_FILES: u64 = 64;

/// What the accept loop enforces on connections.
#[derive(Clone, Copy, Debug)]
pub struct ConnectionLimits {
    /// Open connections at most; at the cap the longest-idle one is closed for a new one.
    pub max_connections: usize,
    /// How long a client may take to send its request headers.
    pub header_timeout: Duration,
}

/// Raise this process's soft open-file limit to its hard limit (the usual soft default of
/// 1024 is what let 1 100 idle clients starve `accept`). Returns the soft limit in force.
pub fn raise_open_file_limit() -> Option<u64> {
    #[cfg(unix)]
    {
        match rlimit::increase_nofile_limit(u64::MAX) {
            Ok(n) => Some(n),
            Err(e) => {
                tracing::warn!("cannot read or raise the open-file limit: {e}");
                rlimit::getrlimit(rlimit::Resource::NOFILE).ok().map(|(soft, _)| soft)
            }
        }
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// The connection cap: as configured, but below the open-file limit so that `accept`
/// never fails for want of a descriptor.
pub fn connection_cap(configured: usize, open_files: Option<u64>) -> usize {
    match open_files {
        Some(n) => configured.min(n.saturating_sub(RESERVED_FILES).max(1) as usize),
        None => configured,
    }
}

/// One open connection as the accept loop sees it.
#[derive(Clone)]
struct Entry {
    /// Requests whose answer is not fully sent yet.
    busy: Arc<AtomicUsize>,
    /// When it was accepted or last finished an answer.
    since: Arc<Mutex<Instant>>,
    /// Closes it.
    evict: Arc<Notify>,
}

#[derive(Default)]
struct Connections {
    next: u64,
    open: HashMap<u64, Entry>,
}

impl Connections {
    /// The connection with no request in flight that has been so longest.
    fn longest_idle(&self) -> Option<u64> {
        let idle = self.open.iter().filter(|(_, e)| e.busy.load(Ordering::SeqCst) == 0);
        idle.min_by_key(|(_, e)| *e.since.lock().expect("not poisoned")).map(|(&id, _)| id)
    }
}

/// Serve `app` until `shutdown` turns true, then stop accepting and wait for open
/// connections to finish their requests (idle ones close at once).
pub async fn serve(listener: TcpListener, app: Router, limits: ConnectionLimits, mut shutdown: watch::Receiver<bool>) {
    let connections = Arc::new(Mutex::new(Connections::default()));
    let graceful = GracefulShutdown::new();
    let mut builder = Builder::new(TokioExecutor::new());
    builder.http1().timer(TokioTimer::new()).header_read_timeout(limits.header_timeout);
    builder
        .http2()
        .timer(TokioTimer::new())
        .keep_alive_interval(Some(limits.header_timeout))
        .keep_alive_timeout(limits.header_timeout);
    loop {
        let accepted = tokio::select! {
            accepted = listener.accept() => accepted,
            _ = stopped(&mut shutdown) => break,
        };
        let stream = match accepted {
            Ok((stream, _)) => stream,
            Err(e) => {
                // EMFILE and friends: back off briefly instead of spinning.
                tracing::error!("accept error: {e}");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let entry =
            Entry { busy: Arc::default(), since: Arc::new(Mutex::new(Instant::now())), evict: Arc::new(Notify::new()) };
        let id = {
            let mut open = connections.lock().expect("not poisoned");
            if open.open.len() >= limits.max_connections {
                match open.longest_idle() {
                    Some(victim) => {
                        let e = open.open.remove(&victim).expect("listed");
                        e.evict.notify_one();
                    }
                    None => {
                        // Every connection is in the middle of a request: refuse this one.
                        tracing::warn!(max = limits.max_connections, "connection cap reached with no idle connection");
                        continue;
                    }
                }
            }
            open.next += 1;
            let id = open.next;
            open.open.insert(id, entry.clone());
            id
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(counted(app.clone(), entry.busy.clone(), entry.since.clone()));
        let connection = builder.serve_connection_with_upgrades(TokioIo::new(stream), service).into_owned();
        let connection = graceful.watch(connection);
        let connections = connections.clone();
        tokio::spawn(async move {
            tokio::select! {
                done = connection => if let Err(e) = done {
                    tracing::debug!("connection closed: {e}");
                },
                // Dropping the connection closes the socket.
                _ = entry.evict.notified() => tracing::debug!("idle connection closed for a new one at the cap"),
            }
            connections.lock().expect("not poisoned").open.remove(&id);
        });
    }
    drop(listener);
    graceful.shutdown().await;
}

/// The router, counting the connection's requests in flight until their answers are sent.
fn counted(
    app: Router,
    busy: Arc<AtomicUsize>,
    since: Arc<Mutex<Instant>>,
) -> tower::util::BoxCloneService<axum::extract::Request<hyper::body::Incoming>, axum::response::Response, Infallible> {
    tower::util::BoxCloneService::new(tower::service_fn(
        move |request: axum::extract::Request<hyper::body::Incoming>| {
            let guard = Busy::new(busy.clone(), since.clone());
            let app = app.clone();
            async move {
                let response = app.oneshot(request.map(Body::new)).await?;
                Ok::<_, Infallible>(response.map(|body| Body::new(Guarded { body, _guard: guard })))
            }
        },
    ))
}

/// Counts one request in flight while it lives.
struct Busy {
    busy: Arc<AtomicUsize>,
    since: Arc<Mutex<Instant>>,
}

impl Busy {
    fn new(busy: Arc<AtomicUsize>, since: Arc<Mutex<Instant>>) -> Self {
        busy.fetch_add(1, Ordering::SeqCst);
        Busy { busy, since }
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        *self.since.lock().expect("not poisoned") = Instant::now();
        self.busy.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A response body that keeps its request counted until it is sent (or dropped).
struct Guarded {
    body: Body,
    _guard: Busy,
}

impl http_body::Body for Guarded {
    type Data = axum::body::Bytes;
    type Error = axum::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Self::Data>, Self::Error>>> {
        Pin::new(&mut self.get_mut().body).poll_frame(cx)
    }

    fn is_end_stream(&self) -> bool {
        self.body.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.body.size_hint()
    }
}

/// Resolves once the shutdown flag is true (the guard is not held across awaits).
async fn stopped(shutdown: &mut watch::Receiver<bool>) {
    let _ = shutdown.wait_for(|s| *s).await;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_stays_below_the_open_file_limit() {
        assert_eq!(connection_cap(4096, Some(1024)), 960);
        assert_eq!(connection_cap(100, Some(1024)), 100);
        assert_eq!(connection_cap(4096, None), 4096);
        assert_eq!(connection_cap(4096, Some(10)), 1);
    }
}
