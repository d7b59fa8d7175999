//! Embeds the code version: the crate version plus the git commit ("0.1.0+abc1234", with
//! "-dirty" when tracked files differ from the commit). Where the source has no git
//! repository (a container build), `ACCRETE_GIT_COMMIT` gives the commit; else "+unknown".

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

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
