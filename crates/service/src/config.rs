//! The service's configuration: every setting, its flag, its environment variable and its
//! default, in one place. `accrete serve` flattens [`Config`] into its arguments and
//! `accrete work` (workers only, no HTTP) flattens [`WorkConfig`], the worker half of the
//! same settings; tests build them with `from_args` and change fields.

use std::net::SocketAddr;
use std::time::Duration;

/// Settings of `accrete serve`. Every flag can also be given by its environment variable.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct Config {
    /// The worker settings (database, workers, leases, retries, artifacts), shared with
    /// `accrete work`.
    #[command(flatten)]
    pub work: WorkConfig,

    /// Address to listen on. Loopback by default: the service is not meant to face a network
    /// without a token and a proxy in front.
    #[arg(long, env = "ACCRETE_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,

    /// Bearer token required on every mutating endpoint (none: no authentication).
    #[arg(long, env = "ACCRETE_TOKEN", hide_env_values = true)]
    pub token: Option<String>,

    /// Attempts of a run before a retryable failure (crash, panic, lost lease) is final;
    /// the default for sweeps that do not set `max_attempts`.
    #[arg(long, env = "ACCRETE_MAX_ATTEMPTS", default_value_t = 3)]
    pub max_attempts: u32,

    /// Largest number of grid points in one sweep.
    #[arg(long, env = "ACCRETE_MAX_POINTS", default_value_t = 10_000)]
    pub max_points: u64,

    /// Largest number of particles in one run (estimated from the resolution).
    #[arg(long, env = "ACCRETE_MAX_PARTICLES", default_value_t = 200_000)]
    pub max_particles_per_run: u64,

    /// Largest number of time steps in one run (a lower-bound estimate from t_end, the
    /// Courant factor, the spacing and the starting speeds).
    #[arg(long, env = "ACCRETE_MAX_STEPS", default_value_t = 10_000_000)]
    pub max_steps_per_run: u64,

    /// Largest work of one run: estimated particles × time steps (a lower bound, like the
    /// step estimate; real runs take up to about ten times more steps). The default is
    /// about 4 times the study's full-resolution run, up to about an hour on two cores.
    #[arg(long, env = "ACCRETE_MAX_PARTICLE_STEPS", default_value_t = 200_000_000)]
    pub max_particle_steps_per_run: u64,

    /// Open HTTP connections at most; further clients wait in the listen queue. Also kept
    /// below the process's open-file limit (which the service raises to its hard limit).
    #[arg(long, env = "ACCRETE_MAX_CONNECTIONS", default_value_t = 4096)]
    pub max_connections: usize,

    /// Time a client has to send a request's headers, and how long an idle keep-alive
    /// connection stays open [s].
    #[arg(long, env = "ACCRETE_HEADER_TIMEOUT_SECONDS", default_value_t = 10.0)]
    pub header_timeout_seconds: f64,

    /// Time for a whole request, body included, before it is answered 408 [s].
    #[arg(long, env = "ACCRETE_REQUEST_TIMEOUT_SECONDS", default_value_t = 30.0)]
    pub request_timeout_seconds: f64,

    /// Time a client has to send a request's body once its headers are in, before it is
    /// answered 408 [s]. Bodies are read before a request slot is taken.
    #[arg(long, env = "ACCRETE_BODY_TIMEOUT_SECONDS", default_value_t = 5.0)]
    pub body_timeout_seconds: f64,

    /// Writes and small reads served at once; more are answered 503 with `Retry-After` at
    /// once instead of queueing for the database.
    #[arg(long, env = "ACCRETE_MAX_CONCURRENT_REQUESTS", default_value_t = 64)]
    pub max_concurrent_requests: usize,

    /// Heavy reads (outcome maps in every format, artifact downloads) served at once, apart
    /// from the other requests so that a flood of them leaves writes and small reads served.
    #[arg(long, env = "ACCRETE_MAX_CONCURRENT_HEAVY_REQUESTS", default_value_t = 8)]
    pub max_concurrent_heavy_requests: usize,

    /// Web origins (`https://host:port`, comma-separated) allowed to send mutating
    /// requests from a browser. Requests with another `Origin` header are refused (403);
    /// requests without one (curl, scripts) are not affected.
    #[arg(long, env = "ACCRETE_ALLOWED_ORIGINS", value_delimiter = ',')]
    pub allowed_origins: Vec<String>,

    /// Export the database-wide gauges (runs by state, queue depth) on `/metrics`. They are
    /// the same on every node sharing a database: keep them on one node only.
    #[arg(long, env = "ACCRETE_DATABASE_METRICS", default_value_t = true, action = clap::ArgAction::Set)]
    pub database_metrics: bool,

    /// Sweep exports to load into the database before serving (files, or directories of
    /// `*.jsonl` / `*.jsonl.gz`), as `accrete import` would: `--import docs/maps` shows the
    /// published maps. Importing what is already there changes nothing.
    #[arg(long, env = "ACCRETE_IMPORT", value_delimiter = ',')]
    pub import: Vec<std::path::PathBuf>,
}

#[derive(clap::Parser)]
struct Standalone {
    #[command(flatten)]
    config: Config,
}

impl Config {
    /// Parse flags (without the program name) on top of the environment and defaults.
    pub fn from_args<I, S>(args: I) -> Result<Config, clap::Error>
    where
        I: IntoIterator<Item = S>,
        S: Into<std::ffi::OsString> + Clone,
    {
        use clap::Parser;
        let argv = std::iter::once(std::ffi::OsString::from("accrete-serve")).chain(args.into_iter().map(Into::into));
        Standalone::try_parse_from(argv).map(|s| s.config)
    }

    /// The database URL with a plain path turned into `sqlite://PATH`.
    pub fn database_url(&self) -> String {
        self.work.database_url()
    }

    /// Threads each run computes with (see [`WorkConfig::threads_per_run`]).
    pub fn threads_per_run(&self) -> usize {
        self.work.threads_per_run()
    }

    /// This machine's name in worker ids (see [`WorkConfig::node_id`]).
    pub fn node_id(&self) -> String {
        self.work.node_id()
    }

    /// How long a shutdown waits for running runs to stop.
    pub fn shutdown_grace(&self) -> Duration {
        self.work.shutdown_grace()
    }
    /// How long a client may take to send its request headers.
    pub fn header_timeout(&self) -> Duration {
        secs(self.header_timeout_seconds)
    }
    /// How long a request may take to be answered.
    pub fn request_timeout(&self) -> Duration {
        secs(self.request_timeout_seconds)
    }
    /// How long a client may take to send a request's body.
    pub fn body_timeout(&self) -> Duration {
        secs(self.body_timeout_seconds)
    }

    /// Reject settings that cannot work, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        self.work.check()?;
        for (flag, v) in [
            ("--header-timeout-seconds", self.header_timeout_seconds),
            ("--request-timeout-seconds", self.request_timeout_seconds),
            ("--body-timeout-seconds", self.body_timeout_seconds),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{flag} must be a positive number of seconds, got {v}"));
            }
        }
        if self.max_connections == 0 || self.max_concurrent_requests == 0 || self.max_concurrent_heavy_requests == 0 {
            return Err(
                "--max-connections, --max-concurrent-requests and --max-concurrent-heavy-requests must be at least 1"
                    .into(),
            );
        }
        if self.body_timeout_seconds > self.request_timeout_seconds {
            return Err("--body-timeout-seconds must be at most --request-timeout-seconds".into());
        }
        if let Some(bad) =
            self.allowed_origins.iter().find(|o| !(o.starts_with("http://") || o.starts_with("https://")))
        {
            return Err(format!("--allowed-origins: {bad:?} is not an origin like https://host:port"));
        }
        if self.max_attempts == 0 {
            return Err("--max-attempts must be at least 1".into());
        }
        if self.token.as_deref().is_some_and(|t| t.trim().is_empty()) {
            return Err("--token must not be empty".into());
        }
        Ok(())
    }
}

/// Settings of `accrete work`: workers (and a rescuer) on the shared database without an
/// HTTP listener, for cluster jobs and worker pods; `accrete serve` takes them too
/// ([`Config::work`]).
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct WorkConfig {
    /// Database: `postgres://USER@HOST/DB` (workers on many machines), or `sqlite://PATH`
    /// / a plain file path (several processes on one machine).
    #[arg(long, env = "ACCRETE_DATABASE_URL", default_value = "sqlite://accrete.db")]
    pub database_url: String,

    /// Runs executed in parallel by this process (with `serve`, 0: API only, no workers).
    #[arg(long, env = "ACCRETE_WORKERS", default_value_t = 1)]
    pub workers: usize,

    /// Rayon threads per run (default: the cores divided among the workers).
    #[arg(long, env = "ACCRETE_THREADS_PER_RUN")]
    pub threads_per_run: Option<usize>,

    /// Name of this process in worker ids; must differ between processes sharing a
    /// database (default: the host name). At start-up, runs this node left running are
    /// re-queued at once.
    #[arg(long, env = "ACCRETE_NODE_ID")]
    pub node_id: Option<String>,

    /// Lease of a claimed run [s]; a run whose worker stops heartbeating this long is
    /// re-queued by the rescuer.
    #[arg(long, env = "ACCRETE_LEASE_SECONDS", default_value_t = 60.0)]
    pub lease_seconds: f64,

    /// Interval of heartbeats and progress writes of a running run [s].
    #[arg(long, env = "ACCRETE_HEARTBEAT_SECONDS", default_value_t = 2.0)]
    pub heartbeat_seconds: f64,

    /// How often an idle worker looks for work [s] (new submissions wake workers at once).
    #[arg(long, env = "ACCRETE_POLL_SECONDS", default_value_t = 2.0)]
    pub poll_seconds: f64,

    /// How often the rescuer looks for expired leases, and the refinement sweep-up for
    /// steps left untaken [s].
    #[arg(long, env = "ACCRETE_RESCUE_SECONDS", default_value_t = 10.0)]
    pub rescue_seconds: f64,

    /// First retry delay [s]; doubles with each failure up to `--retry-max-seconds`.
    #[arg(long, env = "ACCRETE_RETRY_BASE_SECONDS", default_value_t = 5.0)]
    pub retry_base_seconds: f64,

    /// Longest retry delay [s].
    #[arg(long, env = "ACCRETE_RETRY_MAX_SECONDS", default_value_t = 300.0)]
    pub retry_max_seconds: f64,

    /// Time given to running runs to give their claims back on SIGTERM/SIGINT [s].
    #[arg(long, env = "ACCRETE_SHUTDOWN_GRACE_SECONDS", default_value_t = 30.0)]
    pub shutdown_grace_seconds: f64,

    /// Largest total size of one run's artifacts [bytes]; 0 keeps none (as for `serve`).
    #[arg(long, env = "ACCRETE_ARTIFACT_MAX_BYTES", default_value_t = 32 * 1024 * 1024)]
    pub artifact_max_bytes: u64,

    /// Keep run artifacts as files under this directory instead of in the database (the API
    /// nodes must see the same directory).
    #[arg(long, env = "ACCRETE_ARTIFACT_DIR")]
    pub artifact_dir: Option<std::path::PathBuf>,

    /// Where workers draw a run's figures before keeping them (default: the system's
    /// temporary directory). Workers refuse to start when they cannot write there.
    #[arg(long, env = "ACCRETE_SCRATCH_DIR")]
    pub scratch_dir: Option<std::path::PathBuf>,
}

#[derive(clap::Parser)]
struct StandaloneWork {
    #[command(flatten)]
    config: WorkConfig,
}

impl WorkConfig {
    /// Parse flags (without the program name) on top of the environment and defaults.
    pub fn from_args<I, S>(args: I) -> Result<WorkConfig, clap::Error>
    where
        I: IntoIterator<Item = S>,
        S: Into<std::ffi::OsString> + Clone,
    {
        use clap::Parser;
        let argv = std::iter::once(std::ffi::OsString::from("accrete-work")).chain(args.into_iter().map(Into::into));
        StandaloneWork::try_parse_from(argv).map(|s| s.config)
    }

    /// The database URL with a plain path turned into `sqlite://PATH`.
    pub fn database_url(&self) -> String {
        database_url(&self.database_url)
    }

    /// Threads each run computes with: `--threads-per-run`, or the cores shared among
    /// the workers.
    pub fn threads_per_run(&self) -> usize {
        self.threads_per_run.filter(|&n| n > 0).unwrap_or_else(|| {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            (cores / self.workers.max(1)).max(1)
        })
    }

    /// This machine's name in worker ids: `--node-id`, or the host name.
    pub fn node_id(&self) -> String {
        self.node_id.clone().filter(|s| !s.is_empty()).unwrap_or_else(|| {
            std::fs::read_to_string("/etc/hostname")
                .ok()
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .or_else(|| std::env::var("HOSTNAME").ok())
                .unwrap_or_else(|| "local".to_string())
        })
    }

    /// Where workers draw figures: `--scratch-dir` or the temporary directory.
    pub fn scratch_dir(&self) -> std::path::PathBuf {
        self.scratch_dir.clone().unwrap_or_else(std::env::temp_dir)
    }

    /// How long a claim holds a run without a heartbeat.
    pub fn lease(&self) -> Duration {
        secs(self.lease_seconds)
    }
    /// How often a running run's lease is extended.
    pub fn heartbeat(&self) -> Duration {
        secs(self.heartbeat_seconds)
    }
    /// How long an idle worker waits before looking for work again.
    pub fn poll(&self) -> Duration {
        secs(self.poll_seconds)
    }
    /// How often expired leases are looked for.
    pub fn rescue_interval(&self) -> Duration {
        secs(self.rescue_seconds)
    }
    /// How long a shutdown waits for running runs to stop.
    pub fn shutdown_grace(&self) -> Duration {
        secs(self.shutdown_grace_seconds)
    }

    /// Reject worker settings that cannot work, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("--lease-seconds", self.lease_seconds),
            ("--heartbeat-seconds", self.heartbeat_seconds),
            ("--poll-seconds", self.poll_seconds),
            ("--rescue-seconds", self.rescue_seconds),
        ];
        for (flag, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{flag} must be a positive number of seconds, got {v}"));
            }
        }
        if self.heartbeat_seconds >= self.lease_seconds {
            return Err("--heartbeat-seconds must be shorter than --lease-seconds".into());
        }
        if !(self.retry_base_seconds >= 0.0 && self.retry_max_seconds >= self.retry_base_seconds) {
            return Err("--retry-base-seconds must be >= 0 and at most --retry-max-seconds".into());
        }
        if !(self.shutdown_grace_seconds.is_finite() && self.shutdown_grace_seconds >= 0.0) {
            return Err(format!(
                "--shutdown-grace-seconds must be a number of seconds >= 0, got {}",
                self.shutdown_grace_seconds
            ));
        }
        Ok(())
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s.max(0.0))
}

/// `raw` as a database URL: a plain file path becomes `sqlite://PATH` (what `--database-url`
/// accepts everywhere: `serve`, `work`, `export`, `import`).
pub fn database_url(raw: &str) -> String {
    let url = raw.trim();
    if url.contains("://") || url.starts_with("sqlite:") {
        url.to_string()
    } else {
        format!("sqlite://{url}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `serve` and `work` read the worker flags the same way.
    #[test]
    fn work_settings_agree_with_serve_settings() {
        let serve = Config::from_args(["--node-id", "n"]).unwrap();
        let work = WorkConfig::from_args(["--node-id", "n"]).unwrap();
        assert_eq!(serve.work, work);
        let serve = Config::from_args(["--lease-seconds", "7", "--workers", "3", "--poll-seconds", "0.5"]).unwrap();
        let work = WorkConfig::from_args(["--lease-seconds", "7", "--workers", "3", "--poll-seconds", "0.5"]).unwrap();
        assert_eq!(serve.work, work);
    }

    #[test]
    fn bad_worker_settings_name_the_flag() {
        let err = WorkConfig::from_args(["--heartbeat-seconds", "5", "--lease-seconds", "4"]).unwrap().check();
        assert!(err.unwrap_err().contains("--heartbeat-seconds"));
        let err = WorkConfig::from_args(["--poll-seconds", "NaN"]).unwrap().check();
        assert!(err.unwrap_err().contains("--poll-seconds"));
        let err = WorkConfig::from_args(["--shutdown-grace-seconds", "inf"]).unwrap().check();
        assert!(err.unwrap_err().contains("--shutdown-grace-seconds"));
        assert!(WorkConfig::from_args(["--workers", "-1"]).is_err(), "clap rejects negative counts");
    }
}
