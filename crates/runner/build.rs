//! Embeds two versions.
//!
//! - The code version: the crate version plus the git commit ("0.1.0+abc1234", with
//!   "-dirty" when tracked files differ from the commit). Where the source has no git
//!   repository (a container build), `ACCRETE_GIT_COMMIT` gives the commit; else "+unknown".
//! - The model version: SHA-256 over the source of the crates that compute a result (the
//!   kernel, the analysis and this runner). It keys stored results instead of the commit,
//!   so a commit that changes only the service, the docs or the figures keeps every stored
//!   result valid, and a map can be computed over many commits and sessions. Any edit to
//!   those sources, even a comment, gives a new model version: conservative by design.

use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The crates whose source decides a result, relative to this crate's directory.
const MODEL_CRATES: &[&str] = &["../sph", "../analysis", "."];

fn main() {
    let version = env!("CARGO_PKG_VERSION");
    let build = match git(&["rev-parse", "--short=7", "HEAD"]) {
        Some(sha) if !sha.is_empty() => {
            // Untracked files do not change the build; modified tracked files do.
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            format!("{sha}{}", if dirty { "-dirty" } else { "" })
        }
        _ => std::env::var("ACCRETE_GIT_COMMIT")
            .ok()
            .map(|c| c.trim().to_string())
            .filter(|c| !c.is_empty() && c.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '-'))
            .unwrap_or_else(|| "unknown".to_string()),
    };
    println!("cargo:rerun-if-env-changed=ACCRETE_GIT_COMMIT");
    println!("cargo:rustc-env=ACCRETE_CODE_VERSION={version}+{build}");
    println!("cargo:rustc-env=ACCRETE_MODEL_VERSION={}", model_version());
    // A new commit or a change to the index re-runs this script; edits that are not yet
    // staged do not, so "-dirty" can lag behind the working tree until the next commit.
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        println!("cargo:rerun-if-changed={dir}/index");
        if let Some(head) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{head}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}

/// "m-" and the first 16 hex digits of SHA-256 over each model file's path (relative to
/// its crate, with the crate's name) and bytes, in sorted order. Files are read as bytes,
/// so the hash is the same on every machine that has the same checkout.
fn model_version() -> String {
    let here = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for krate in MODEL_CRATES {
        let root = here.join(krate);
        let name = root.canonicalize().ok().and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()));
        let name = name.unwrap_or_else(|| krate.to_string());
        // A directory given to rerun-if-changed is scanned as a whole for modifications.
        println!("cargo:rerun-if-changed={}", root.join("src").display());
        println!("cargo:rerun-if-changed={}", root.join("Cargo.toml").display());
        files.push((format!("{name}/Cargo.toml"), root.join("Cargo.toml")));
        collect(&root.join("src"), &format!("{name}/src"), &mut files);
    }
    files.sort();
    let mut hasher = Sha256::new();
    for (label, path) in &files {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("model source {}: {e}", path.display()));
        hasher.update(label.as_bytes());
        hasher.update([0]);
        hasher.update((bytes.len() as u64).to_le_bytes());
        hasher.update(&bytes);
    }
    let digest = hasher.finalize();
    let hex: String = digest.iter().take(8).map(|b| format!("{b:02x}")).collect();
    format!("m-{hex}")
}

fn collect(dir: &Path, label: &str, out: &mut Vec<(String, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            collect(&path, &format!("{label}/{name}"), out);
        } else if name.ends_with(".rs") {
            out.push((format!("{label}/{name}"), path));
        }
    }
}
