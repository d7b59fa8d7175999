//! The published maps (`docs/maps/`) as a new user sees them: `accrete serve --import
//! docs/maps` on a fresh database loads every export file; each sweep's outcome map has one
//! cell per run of its file, in the class the file records for that point; its figure is a
//! PNG of the requested size; and, where chromium is installed, the dashboard draws the
//! same number of cells.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::browser_support::{find_program, Browser, Guard};
use crate::service_support::spawn_serve;
use serde_json::Value;

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs").join("maps")
}

/// Each file's sweep name, its axes (the two the map is drawn over) and its runs'
/// classes by point (`params` as JSON text), read with the service's own parser.
fn published() -> Vec<(String, Vec<String>, BTreeMap<String, Option<String>>)> {
    let files = accrete_service::transfer::files_in(&maps_dir()).expect("docs/maps is readable");
    let names: Vec<String> = files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).collect();
    for expected in ["strength.jsonl.gz", "impact.jsonl.gz"] {
        assert!(names.iter().any(|n| n == expected), "docs/maps lacks {expected} (has {names:?})");
    }
    files
        .iter()
        .map(|f| {
            let bytes = std::fs::read(f).unwrap();
            let file = accrete_service::transfer::parse(&accrete_service::transfer::decode(&bytes).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let axes: Value = serde_json::from_str(&file.sweep.axes_json).unwrap();
            let axes = axes.as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap().to_string()).collect();
            let classes = file
                .runs
                .iter()
                .map(|r| {
                    let params: Value = serde_json::from_str(&r.params_json).unwrap();
                    (params.to_string(), r.result.as_ref().map(|x| x.class.clone()))
                })
                .collect();
            (file.sweep.name, axes, classes)
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn published_maps_load_and_show_as_computed() {
    let maps = published();
    let dir = tempfile::tempdir().unwrap();
    let import = maps_dir().display().to_string();
    // No workers: nothing is computed, the maps are shown as published.
    let (child, base) = spawn_serve(&dir.path().join("fresh.db"), &["--workers", "0", "--import", &import], "error");
    let _server = Guard(child);
    let client = reqwest::Client::new();

    let list: Value = client.get(format!("{base}/api/v1/sweeps")).send().await.unwrap().json().await.unwrap();
    let sweeps = list["sweeps"].as_array().unwrap();
    assert_eq!(sweeps.len(), maps.len(), "one sweep per file: {list}");
    let mut shown = Vec::new();
    for (name, axes, classes) in &maps {
        let sweep = sweeps.iter().find(|s| s["name"] == name.as_str()).unwrap_or_else(|| panic!("{name} not listed"));
        let id = sweep["id"].as_i64().unwrap();
        let (x, y) = (&axes[0], &axes[1]);
        let map: Value = client
            .get(format!("{base}/api/v1/sweeps/{id}/outcomes?x={x}&y={y}"))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let cells = map["cells"].as_array().unwrap_or_else(|| panic!("{map}"));
        assert_eq!(cells.len(), classes.len(), "{name}: one cell per run of the file");
        for cell in cells {
            let key = cell["params"].to_string();
            let recorded = classes.get(&key).unwrap_or_else(|| panic!("{name}: cell {key} not in the file"));
            assert_eq!(cell["class"].as_str().map(str::to_string), *recorded, "{name}: class at {key}");
        }
        let png = client
            .get(format!("{base}/api/v1/sweeps/{id}/outcomes.png?x={x}&y={y}&width=680&height=510"))
            .send()
            .await
            .unwrap();
        assert_eq!(png.status().as_u16(), 200);
        let image = image::load_from_memory(&png.bytes().await.unwrap()).expect("a PNG");
        assert_eq!((image.width(), image.height()), (680, 510));
        shown.push((id, cells.len()));
    }

    let (Some(chromium), Some(driver)) =
        (find_program(&["chromium", "chromium-browser", "google-chrome"]), find_program(&["chromedriver"]))
    else {
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            b"published_maps: browser part skipped: chromium and chromedriver are needed\n",
        );
        return;
    };
    let browser = Browser::start(&driver, &chromium).await.expect("a browser session");
    for (id, n) in shown {
        browser.goto(&format!("{base}/#/sweeps/{id}")).await;
        let count = browser
            .wait(
                &format!("const c = document.querySelectorAll('#map rect.cell').length; return c === {n} && c;"),
                "the published map's cells",
            )
            .await;
        assert_eq!(count, n as u64);
    }
    browser.close().await;
}
