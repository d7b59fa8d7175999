//! What the command-line tests share: the built `accrete` binary and its stderr.

use std::process::{Command, Output};

/// `accrete ARGS`, run to its end.
pub fn accrete(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_accrete")).args(args).output().expect("the accrete binary runs")
}

/// A finished command's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
