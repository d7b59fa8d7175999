//! The READMEs against the binary (issue 11, item 14): every flag they mention exists, the
//! `accrete` commands they show run (at a tiny resolution), the files they name are
//! written, and their curl examples work against a real server and answer as shown.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const READMES: &[&str] = &["README.md", "crates/service/README.md", "deploy/README.md"];

fn readme(path: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(path)).unwrap()
}

fn accrete() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_accrete"));
    c.current_dir(ROOT);
    c
}

/// `--long-flags` in `text`.
fn flags(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while let Some(k) = text[i..].find("--") {
        let start = i + k;
        let mut end = start + 2;
        while end < bytes.len()
            && (bytes[end].is_ascii_lowercase() || bytes[end].is_ascii_digit() || bytes[end] == b'-')
        {
            end += 1;
        }
        let before_ok = start == 0 || !(bytes[start - 1].is_ascii_alphanumeric() || bytes[start - 1] == b'-');
        if before_ok && end > start + 2 && bytes[start + 2].is_ascii_lowercase() {
            out.insert(text[start..end].trim_end_matches('-').to_string());
        }
        i = end;
    }
    out
}

/// Every flag of every subcommand, from `--help`.
fn binary_flags() -> BTreeSet<String> {
    let help = |args: &[&str]| {
        let o = accrete().args(args).arg("--help").output().unwrap();
        assert!(o.status.success(), "accrete {args:?} --help");
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let mut all = flags(&help(&[]));
    for sub in ["check", "run", "presets", "bench", "serve", "work", "export", "import"] {
        all.extend(flags(&help(&[sub])));
    }
    for sub in ["convergence", "stability", "throughput", "profiles"] {
        let o = accrete().args(["bench", sub, "--help"]).output().unwrap();
        all.extend(flags(&String::from_utf8_lossy(&o.stdout)));
    }
    all
}

/// Lines of the READMEs that talk to `accrete` (commands and the flag table), not to curl
/// or cargo.
fn accrete_lines(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| {
            let t = l.trim_start();
            t.contains("`--")
                || t.contains("accrete serve")
                || t.contains("accrete run")
                || t.contains("-- serve")
                || t.contains("-- run")
                || t.contains("accrete bench")
        })
        .collect()
}

#[test]
fn every_flag_in_the_readmes_exists() {
    let known = binary_flags();
    // cargo's own flags in the quick start, and sbatch's in the Slurm guide.
    let others: BTreeSet<&str> = ["--release", "--workspace", "--test", "--signal", "--time", "--wait"].into();
    let mut missing = vec![];
    for file in READMES {
        let text = readme(file);
        for line in accrete_lines(&text) {
            for flag in flags(line) {
                // `--retry-*` stands for the flags that start with `--retry-`.
                let family =
                    line.contains(&format!("{flag}-*")) && known.iter().any(|k| k.starts_with(&format!("{flag}-")));
                if !known.contains(&flag) && !others.contains(flag.as_str()) && !family {
                    missing.push(format!("{file}: {flag} in {line:?}"));
                }
            }
        }
    }
    assert!(missing.is_empty(), "flags the binary does not have:\n{}", missing.join("\n"));
}

/// `cargo run --release -- ARGS` lines of the README's code blocks.
fn cargo_run_commands(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("cargo run --release -- "))
        .map(|rest| rest.split('#').next().unwrap().split_whitespace().map(String::from).collect())
        .collect()
}

/// `export` and `import` as the README shows them, on databases and files in `dir`: the
/// export reads a database into which the published maps were imported (so sweep 1
/// exists), its file lands in `dir`, and the import loads that file into a fresh SQLite
/// database in place of the README's PostgreSQL URL.
fn moved(args: &mut Vec<String>, dir: &Path) {
    let maps = dir.join("maps.db");
    if !maps.exists() {
        let url = format!("sqlite://{}", maps.display());
        let o = accrete().args(["import", "docs/maps", "--database-url", &url]).output().unwrap();
        assert!(o.status.success(), "import docs/maps: {}", String::from_utf8_lossy(&o.stderr));
    }
    let export = args[0] == "export";
    let db = if export { maps } else { dir.join("imported.db") };
    let mut k = 1;
    while k < args.len() {
        if args[k] == "--database-url" {
            args.drain(k..(k + 2).min(args.len()));
            continue;
        }
        if args[k - 1] == "--out" || (!export && !args[k].starts_with('-')) {
            args[k] = dir.join(&args[k]).display().to_string();
        }
        k += 1;
    }
    args.extend(["--database-url".to_string(), format!("sqlite://{}", db.display())]);
}

#[test]
fn the_readme_s_run_commands_work_and_write_the_files_it_names() {
    let text = readme("README.md");
    let dir = tempfile::tempdir().unwrap();
    let mut ran = 0;
    let mut runs = 0;
    for mut args in cargo_run_commands(&text) {
        if args[0] == "serve" {
            continue; // started by the curl test below
        }
        let is_run = args[0] == "run";
        if is_run || (args.len() > 1 && args[0] == "bench" && args[1] == "throughput") {
            // The same command at a resolution and end time a test can afford.
            let mut set = |flag: &str, value: String| match args.iter().position(|a| a == flag) {
                Some(k) => args[k + 1] = value,
                None => args.extend([flag.to_string(), value]),
            };
            set("--particles", "300".into());
            set("--t-end", "0.002".into());
            if is_run {
                runs += 1;
                set("--out", dir.path().join(format!("out{runs}")).display().to_string());
            }
        }
        if args[0] == "export" || args[0] == "import" {
            moved(&mut args, dir.path());
        }
        let o = accrete().args(&args).output().unwrap();
        assert!(
            o.status.success(),
            "README command `accrete {}` failed:\n{}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 5 && runs >= 2, "the README shows presets, two runs, an export and an import");
    // The files the README names after the run commands.
    let after = &text[text.find("`out/…/result.json`").expect("the README describes the outputs")..];
    let paragraph = &after[..after.find("\n\n").unwrap_or(after.len())];
    let named: Vec<&str> = paragraph
        .split('`')
        .skip(1)
        .step_by(2)
        .flat_map(|s| s.split(" + "))
        .map(|s| s.trim().trim_start_matches("out/…/"))
        .filter(|s| [".json", ".pvd", ".png", ".svg", ".csv"].iter().any(|e| s.ends_with(e)) && !s.contains('*'))
        .collect();
    assert!(named.len() >= 3, "{paragraph}");
    for name in named {
        assert!(dir.path().join("out1").join(name).exists(), "the README names {name}, which a run does not write");
    }
}

#[test]
fn the_readmes_curl_examples_answer_as_shown() {
    if Command::new("curl").arg("--version").stdout(Stdio::null()).status().is_err() {
        println!("skipped: curl is not installed (.ci/run installs it)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = format!("sqlite://{}", dir.path().join("readme.db").display());
    let mut server = accrete()
        .args(["serve", "--bind", "127.0.0.1:0", "--workers", "0", "--database-url", &db])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = line.trim().rsplit("http://").next().unwrap().to_string();

    let mut checked = 0;
    let mut failures = vec![];
    for file in ["README.md", "crates/service/README.md"] {
        let text = readme(file);
        let lines: Vec<&str> = text.lines().collect();
        let mut k = 0;
        while k < lines.len() {
            let mut command = lines[k].trim().to_string();
            k += 1;
            if !command.starts_with("curl ") {
                continue;
            }
            while command.ends_with('\\') && k < lines.len() {
                command.pop();
                command.push_str(lines[k].trim());
                k += 1;
            }
            let shown = lines.get(k).and_then(|l| l.trim().strip_prefix("# ")).map(str::to_string);
            let command = command.split(" # ").next().unwrap().to_string();
            let command = command
                .replace("http://127.0.0.1:8080", &format!("http://{addr}"))
                .replace("localhost:8080", &addr)
                .replace("curl -s ", "curl -sS --fail-with-body ")
                // Files the examples download land in the test's directory, not the checkout.
                .replace(" -o ", &format!(" -o {}/", dir.path().display()));
            if command.contains("Authorization") || command.contains("TOKEN") || command.contains("/artifacts/") {
                continue; // needs a server with a token, or a run that has finished
            }
            let o = Command::new("sh").arg("-c").arg(&command).current_dir(ROOT).output().unwrap();
            let out = String::from_utf8_lossy(&o.stdout).into_owned();
            checked += 1;
            if !o.status.success() {
                failures.push(format!("{file}: `{command}` failed: {out} {}", String::from_utf8_lossy(&o.stderr)));
                continue;
            }
            // Where the README shows the answer, the answer has the same fields.
            if let Some(shown) = shown.filter(|s| s.starts_with('{')) {
                let shown: serde_json::Value = serde_json::from_str(&shown).unwrap();
                let got: serde_json::Value = serde_json::from_str(&out).unwrap_or_default();
                for key in shown.as_object().unwrap().keys() {
                    if got.get(key).is_none() {
                        failures.push(format!("{file}: `{command}` answered {out} without `{key}`"));
                    }
                }
            }
        }
    }

    // The README's 422 example names a field; a body with that mistake gets that field.
    let text = readme("crates/service/README.md");
    let example = text.split("\"field\":\"").nth(1).and_then(|s| s.split('"').next()).expect("a 422 example");
    let body =
        r#"{"name":"x","base":{"preset":"study-v20-b0","particles":300},"axes":[{"name":"v","values":[10,-5]}]}"#;
    let o = Command::new("curl")
        .args(["-sS", "-X", "POST", &format!("http://{addr}/api/v1/sweeps"), "-H", "content-type: application/json"])
        .args(["-d", body])
        .output()
        .unwrap();
    let answer: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_default();
    let _ = server.kill();
    let _ = server.wait();
    assert_eq!(answer["field"], example, "the README's 422 example: {answer}");
    assert!(checked >= 6, "only {checked} curl examples found");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
