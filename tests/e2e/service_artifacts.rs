//! End to end: the artifacts a worker keeps for every computed run (listed, downloaded with
//! their content types, the VTU gzip-negotiated), served for reused results from the run
//! that computed them, kept in a directory when asked, capped by size; and the outcome-map
//! figures (SVG and PNG, opened and checked for the class colours, and for the colour map
//! when coloured by Q).

use crate::service_support::*;
use accrete_output::outcome_map::{class_colour, ColourScale};
use serde_json::{json, Value};

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG file");
    let be = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().unwrap());
    (be(16), be(20))
}

async fn bytes(server: &TestServer, path: &str, gzip: bool) -> (u16, reqwest::header::HeaderMap, Vec<u8>) {
    let mut req = server.client.get(server.url(path));
    if gzip {
        req = req.header("accept-encoding", "gzip");
    }
    let r = req.send().await.unwrap();
    let status = r.status().as_u16();
    let headers = r.headers().clone();
    (status, headers, r.bytes().await.unwrap().to_vec())
}

/// The plot of an outcome-map PNG, `(x0, y0, x1, y1)`, from its axis lines: the longest
/// black row (the x axis, from `x0 - 1` to `x1` at `y1`) and column (the y axis at `x0 - 1`,
/// from `y0` to `y1`).
fn plot_from_axis_lines(img: &image::RgbImage) -> (u32, u32, u32, u32) {
    let black = |x: u32, y: u32| img.get_pixel(x, y).0 == [0, 0, 0];
    let longest = |n: u32, at: &dyn Fn(u32) -> bool| {
        let (mut best, mut start, mut run) = ((0, 0), 0, 0);
        for k in 0..n {
            if at(k) {
                if run == 0 {
                    start = k;
                }
                run += 1;
                if run > best.1 {
                    best = (start, run);
                }
            } else {
                run = 0;
            }
        }
        best
    };
    let (w, h) = img.dimensions();
    let (y1, (xs, xn)) = (0..h).map(|y| (y, longest(w, &|x| black(x, y)))).max_by_key(|(_, r)| r.1).unwrap();
    let (_, (ys, _)) = (0..w).map(|x| (x, longest(h, &|y| black(x, y)))).max_by_key(|(_, r)| r.1).unwrap();
    (xs + 1, ys, xs + xn - 1, y1)
}

fn names(list: &Value) -> Vec<String> {
    list["artifacts"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap().to_string()).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn runs_keep_their_figures_and_snapshot_and_maps_are_drawn() {
    let server = TestServer::start().await;
    let body = tiny_sweep(
        "artifacts",
        0.01,
        json!([{ "name": "v", "values": [10, 20] }, { "name": "b", "values": [0, 0.5] }]),
    );
    let (status, created) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    let sweep = server.wait_sweep(id, is_terminal).await;
    assert_eq!(sweep["status"], "succeeded", "{sweep}");
    let all = runs(&server.client, &server.base, id).await;
    let run = &all[0];
    let run_id = run["id"].as_i64().unwrap();

    let (status, list) = server.get(&format!("/api/v1/runs/{run_id}/artifacts")).await;
    assert_eq!(status, 200, "{list}");
    assert_eq!(list["computed_by"]["run_id"], run_id);
    assert_eq!(
        names(&list),
        [
            "result.json",
            "final_density.png",
            "energy.png",
            "final_density_y.png",
            "final_density_x.png",
            "timeseries.csv",
            "energy.svg",
            "final_density.svg",
            "final.vtu"
        ]
    );

    // Images are PNGs of the size `accrete run` draws, served inline.
    let (status, headers, image) =
        bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/final_density.png"), false).await;
    assert_eq!(status, 200);
    assert_eq!(headers["content-type"], "image/png");
    assert!(headers["content-disposition"].to_str().unwrap().starts_with("inline"));
    assert_eq!(png_size(&image), (1100, 860));
    let listed = list["artifacts"].as_array().unwrap().iter().find(|a| a["name"] == "final_density.png").unwrap();
    assert_eq!(listed["size"].as_u64().unwrap(), image.len() as u64);
    let (_, _, energy) = bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/energy.png"), false).await;
    assert_eq!(png_size(&energy), (1000, 800));

    // result.json is the stored result; the CSV has the time series' header.
    let (status, headers, json_bytes) =
        bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/result.json"), false).await;
    assert_eq!(status, 200);
    assert_eq!(headers["content-type"], "application/json");
    assert!(headers["content-disposition"].to_str().unwrap().contains(&format!("run-{run_id}-result.json")));
    let result: Value = serde_json::from_slice(&json_bytes).unwrap();
    assert_eq!(result["scenario_hash"], run["scenario_hash"]);
    // The file `accrete run` writes (issue 19, item 4): schema version, units, early stop.
    assert_eq!(result["schema_version"], 3, "{result}");
    assert_eq!(result["units"]["largest_remnant_density"], "kg/m^3");
    assert!(result.get("stopped_early").is_some_and(Value::is_null), "{result}");
    let (_, headers, csv) = bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/timeseries.csv"), false).await;
    assert!(headers["content-type"].to_str().unwrap().starts_with("text/csv"));
    assert!(String::from_utf8(csv).unwrap().starts_with("step,time_s,"));

    // The VTU: gzip to clients that take it, plain XML otherwise, one point per particle.
    let (_, headers, packed) = bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/final.vtu"), true).await;
    assert_eq!(headers["content-encoding"], "gzip");
    assert_eq!(&packed[..2], b"\x1f\x8b");
    let (status, headers, plain) = bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/final.vtu"), false).await;
    assert_eq!(status, 200);
    assert!(headers.get("content-encoding").is_none());
    assert_eq!(headers["content-type"], "application/xml");
    let xml = String::from_utf8(plain).unwrap();
    assert!(plain_len_ok(&xml, packed.len()));
    let particles = result["diagnostics"]["particles"].as_u64().unwrap();
    assert!(xml.contains(&format!("NumberOfPoints=\"{particles}\"")), "VTU has one point per particle");
    assert!(xml.contains("Name=\"fragment\""), "the final VTU has every particle's fragment, as accrete run's");

    // Unknown or unsafe names are not found.
    for bad in ["nothing.png", "..", "Final.PNG", "%2e%2e%2fetc"] {
        let (status, _, _) = bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/{bad}"), false).await;
        assert_eq!(status, 404, "{bad}");
    }
    let (status, _) = server.get("/api/v1/runs/999999/artifacts").await;
    assert_eq!(status, 404);

    // A resubmission reuses every result and serves the computing run's files.
    let (_, again) = server.post("/api/v1/sweeps", &body).await;
    assert_eq!(again["reused"], 4);
    let reruns = runs(&server.client, &server.base, again["id"].as_i64().unwrap()).await;
    let twin = reruns.iter().find(|r| r["scenario_hash"] == run["scenario_hash"]).unwrap();
    let twin_id = twin["id"].as_i64().unwrap();
    let (_, twin_list) = server.get(&format!("/api/v1/runs/{twin_id}/artifacts")).await;
    assert_eq!(twin_list["computed_by"]["run_id"], run_id);
    assert_eq!(names(&twin_list), names(&list));
    let (_, _, twin_image) =
        bytes(&server, &format!("/api/v1/runs/{twin_id}/artifacts/final_density.png"), false).await;
    assert_eq!(twin_image, image);

    // The outcome map as figures: SVG with labels, units and legend; PNG in the class colours.
    let (status, headers, svg) = bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.svg?x=v&y=b"), false).await;
    assert_eq!(status, 200);
    assert_eq!(headers["content-type"], "image/svg+xml");
    let svg = String::from_utf8(svg).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
    for text in
        ["impact speed v [m/s]", "impact parameter b [m]", "outcome", "artifacts (sweep", "4 of 4 points computed"]
    {
        assert!(svg.contains(text), "the SVG lacks {text:?}");
    }
    let classes: Vec<String> = all.iter().map(|r| r["result"]["class"].as_str().unwrap().to_string()).collect();
    let (status, headers, png) = bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.png"), false).await;
    assert_eq!(status, 200);
    assert_eq!(headers["content-type"], "image/png");
    assert_eq!(png_size(&png), (1100, 760));
    let decoded = image::load_from_memory(&png).unwrap().to_rgb8();
    for class in &classes {
        let c = class_colour(class);
        let n = decoded.pixels().filter(|p| p.0 == c).count();
        // Each cell is roughly 190 × 150 pixels; one cell of a class is far above this.
        assert!(n > 5000, "class {class} colour {c:?} covers only {n} pixels");
        let hex = format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2]);
        assert!(svg.to_uppercase().contains(&hex), "SVG lacks the colour {hex} of {class}");
    }
    let (_, _, wide) =
        bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.png?x=b&y=v&width=800&height=600"), false).await;
    assert_eq!(png_size(&wide), (800, 600));
    let (status, _, one_axis) = bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.svg?x=v&b=0.5"), false).await;
    assert_eq!(status, 200);
    assert!(String::from_utf8(one_axis).unwrap().contains("b = 0.5"), "the fixed axis is named in the subtitle");
    for (query, field) in [
        ("x=sigma0", "x"),
        ("width=10", "width"),
        ("width=319", "width"),
        ("x=v&b=0.3", "b"),
        ("format=csv", "format"),
        ("colour=nonsense", "colour"),
    ] {
        let (status, err) = server.get(&format!("/api/v1/sweeps/{id}/outcomes.svg?{query}")).await;
        assert_eq!(status, 422, "{query}: {err}");
        assert_eq!(err["field"], field, "{query}");
    }

    // Coloured by Q as the dashboard colours it (viridis, log scale over the values shown),
    // at a paper column's size: the PNG has each computed point's colour of the map.
    let (status, err) = server.get(&format!("/api/v1/sweeps/{id}/outcomes.png?colour=nonsense")).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("colour")), "{err}");
    let message = err["message"].as_str().unwrap();
    for name in ["class", "q", "density", "m1"] {
        assert!(message.contains(&format!("`{name}`")), "the message lists {name}: {message}");
    }
    let (status, headers, png) =
        bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.png?x=v&y=b&colour=q&width=340&height=255"), false).await;
    assert_eq!(status, 200);
    assert_eq!(headers["content-type"], "image/png");
    let decoded = image::load_from_memory(&png).expect("a PNG that decodes").to_rgb8();
    assert_eq!(decoded.dimensions(), (340, 255));
    let qs: Vec<f64> = all.iter().filter_map(|r| r["result"]["q"].as_f64()).filter(|q| *q > 0.0).collect();
    assert!(!qs.is_empty(), "the runs have Q: {all:?}");
    let scale = ColourScale { label: String::new(), log: true, range: None };
    let limits = scale.limits(qs.iter().copied()).unwrap();
    for q in &qs {
        let c = limits.colour(*q);
        let n = decoded.pixels().filter(|p| p.0 == c).count();
        // A cell of the 2 × 2 map is some 60 × 50 pixels at this size.
        assert!(n > 1000, "Q = {q}: its colour {c:?} covers only {n} pixels");
        assert_ne!(c, class_colour("sticking"));
    }
    // Marks (`mark=X,Y`, repeatable): reference points ringed at their axis values, black
    // with a white halo, the cell's colour left to be seen inside; one legend entry.
    let plain_path = format!("/api/v1/sweeps/{id}/outcomes.png?x=v&y=b&width=640&height=480");
    let (_, _, plain) = bytes(&server, &plain_path, false).await;
    let marked_path = format!("{plain_path}&mark=10,0&mark=15,0.25&mark=20,0.5&mark_label=study%20runs");
    let (status, headers, marked) = bytes(&server, &marked_path, false).await;
    assert_eq!((status, headers["content-type"].to_str().unwrap()), (200, "image/png"));
    let plain = image::load_from_memory(&plain).unwrap().to_rgb8();
    let marked = image::load_from_memory(&marked).expect("a PNG that decodes").to_rgb8();
    assert_eq!(marked.dimensions(), (640, 480));
    let (x0, y0, x1, y1) = plot_from_axis_lines(&plain);
    assert!(x1 - x0 > 200 && y1 - y0 > 200, "plot {x0}..{x1} × {y0}..{y1}");
    // Cell (i, j) of the 2 × 2 map has its value at its centre; (15, 0.25) is halfway.
    let at = |i: f64, j: f64| {
        (x0 as f64 + (i + 0.5) * (x1 - x0) as f64 / 2.0, y1 as f64 - (j + 0.5) * (y1 - y0) as f64 / 2.0)
    };
    for (i, j) in [(0.0, 0.0), (0.5, 0.5), (1.0, 1.0)] {
        let (cx, cy) = at(i, j);
        let near = |x: u32, y: u32| (x as f64 - cx).abs() < 45.0 && (y as f64 - cy).abs() < 45.0;
        let ring: Vec<(u32, u32)> = marked
            .enumerate_pixels()
            .filter(|(x, y, p)| near(*x, *y) && p.0 == [0, 0, 0] && plain.get_pixel(*x, *y).0 != [0, 0, 0])
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(ring.len() > 30, "black ring pixels round ({cx}, {cy}): {}", ring.len());
        let (lo_x, hi_x) = (ring.iter().map(|p| p.0).min().unwrap(), ring.iter().map(|p| p.0).max().unwrap());
        let (lo_y, hi_y) = (ring.iter().map(|p| p.1).min().unwrap(), ring.iter().map(|p| p.1).max().unwrap());
        let centre = ((lo_x + hi_x) as f64 / 2.0, (lo_y + hi_y) as f64 / 2.0);
        assert!(
            (centre.0 - cx).abs() <= 2.0 && (centre.1 - cy).abs() <= 2.0,
            "ring at {centre:?}, expected ({cx}, {cy})"
        );
        assert!(hi_x - lo_x >= 12, "a ring large enough to see: {lo_x}..{hi_x}");
        let middle = (cx.round() as u32, cy.round() as u32);
        assert_eq!(marked.get_pixel(middle.0, middle.1), plain.get_pixel(middle.0, middle.1), "open inside");
    }
    let halo = marked
        .enumerate_pixels()
        .filter(|(x, y, p)| p.0 == [255, 255, 255] && plain.get_pixel(*x, *y).0 != [255, 255, 255])
        .count();
    assert!(halo > 30, "a white halo: {halo} pixels");
    let (status, _, svg) =
        bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.svg?mark=15,0.25&mark_label=study%20runs"), false).await;
    let svg = String::from_utf8(svg).unwrap();
    assert!(status == 200 && svg.contains("study runs") && svg.contains("<circle"), "the SVG has the marks' entry");
    let (status, _, svg) =
        bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.svg?x=v&b=0.5&mark=12.5"), false).await;
    assert!(
        status == 200 && String::from_utf8(svg).unwrap().contains("marked points"),
        "one axis: mark=X, default label"
    );
    let fifty_one = vec!["mark=10,0"; 51].join("&");
    let long_label = format!("mark=10,0&mark_label={}", "x".repeat(81));
    for (query, field, says) in [
        ("mark=30,0.25", "mark", "outside the x axis's range, 10 to 20"),
        ("mark=15,-1", "mark", "outside the y axis's range, 0 to 0.5"),
        ("mark=15,abc", "mark", "not a number"),
        ("mark=nan,0", "mark", "not a finite number"),
        ("mark=15", "mark", "give `mark=X,Y`"),
        ("x=v&b=0.5&mark=15,0", "mark", "give `mark=X`"),
        (fifty_one.as_str(), "mark", "at most 50"),
        (long_label.as_str(), "mark_label", "at most 80 characters"),
        ("mark_label=runs", "mark_label", "needs `mark`"),
    ] {
        for ext in ["png", "svg"] {
            let (status, err) = server.get(&format!("/api/v1/sweeps/{id}/outcomes.{ext}?{query}")).await;
            assert_eq!((status, err["field"].as_str()), (422, Some(field)), "{query}: {err}");
            assert!(err["message"].as_str().unwrap().contains(says), "{query}: {err}");
        }
    }

    // With ACCRETE_FIGURE_DIR set, this sweep's figures at a column's and a page's size go
    // there, to be looked at.
    if let Some(dir) = std::env::var_os("ACCRETE_FIGURE_DIR") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        for colour in ["class", "q", "density", "m1"] {
            for (w, h) in [(340, 255), (1200, 900)] {
                let path = format!("/api/v1/sweeps/{id}/outcomes.png?colour={colour}&width={w}&height={h}");
                let (_, _, png) = bytes(&server, &path, false).await;
                std::fs::write(dir.join(format!("service-{colour}-{w}x{h}.png")), png).unwrap();
                let (_, _, png) =
                    bytes(&server, &format!("{path}&mark=10,0&mark=15,0.25&mark_label=study%20runs"), false).await;
                std::fs::write(dir.join(format!("service-{colour}-{w}x{h}-marked.png")), png).unwrap();
            }
        }
    }
    for (colour, label) in
        [("q", "Q = E_kin,end"), ("density", "remnant density ρ [kg/m³]"), ("m1", "largest remnant M₁/M")]
    {
        let (status, _, svg) =
            bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.svg?colour={colour}"), false).await;
        assert_eq!(status, 200, "{colour}");
        let svg = String::from_utf8(svg).unwrap();
        assert!(svg.contains(label), "colour={colour}: the colour bar is labelled {label:?}");
        assert!(!svg.contains(">outcome<"), "colour={colour}: no class legend");
    }
    let (status, _) = server.get("/api/v1/sweeps/999999/outcomes.png").await;
    assert_eq!(status, 404);

    // The vocabulary the dashboard and the clients read is the figures' palette and axes.
    let (status, vocabulary) = server.get("/api/v1/vocabulary").await;
    assert_eq!(status, 200);
    let served: Vec<&serde_json::Value> =
        vocabulary["classes"].as_array().unwrap().iter().chain(vocabulary["states"].as_array().unwrap()).collect();
    assert_eq!(served.len(), accrete_output::outcome_map::PALETTE.len());
    for (s, v) in accrete_output::outcome_map::PALETTE.iter().zip(served) {
        let hex = format!("#{:02x}{:02x}{:02x}", s.rgb[0], s.rgb[1], s.rgb[2]);
        assert_eq!(
            (v["key"].as_str(), v["label"].as_str(), v["colour"].as_str()),
            (Some(s.key), Some(s.label), Some(&*hex))
        );
    }
    let axes = vocabulary["axes"].as_array().unwrap();
    assert_eq!(axes.len(), accrete_runner::axes::AXES.len());
    for (a, v) in accrete_runner::axes::AXES.iter().zip(axes) {
        assert_eq!(
            (v["name"].as_str(), v["axis_label"].as_str()),
            (Some(a.name), Some(&*accrete_runner::axes::axis_label(a.name)))
        );
    }
    server.service.shutdown().await;
}

fn plain_len_ok(xml: &str, packed: usize) -> bool {
    xml.starts_with("<?xml") && xml.len() > packed
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn artifacts_in_a_directory_and_the_size_cap() {
    let files = tempfile::tempdir().unwrap();
    let dir = files.path().to_path_buf();
    let server = TestServer::start_with(|c| c.work.artifact_dir = Some(dir.clone())).await;
    let (_, created) =
        server.post("/api/v1/sweeps", &tiny_sweep("in a dir", 0.01, json!([{ "name": "v", "values": [15] }]))).await;
    let id = created["id"].as_i64().unwrap();
    server.wait_sweep(id, is_terminal).await;
    let run = &runs(&server.client, &server.base, id).await[0];
    let run_id = run["id"].as_i64().unwrap();
    let hash = run["scenario_hash"].as_str().unwrap();
    let on_disk = dir.join(&hash[..2]).join(hash).join("final_density.png");
    let file = std::fs::read(&on_disk).expect("the image is a file in the artifact directory");
    let (status, _, served) =
        bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/final_density.png"), false).await;
    assert_eq!(status, 200);
    assert_eq!(served, file);
    // A file that disappeared is reported as gone, not as a server error.
    std::fs::remove_file(&on_disk).unwrap();
    let (status, _, _) = bytes(&server, &format!("/api/v1/runs/{run_id}/artifacts/final_density.png"), false).await;
    assert_eq!(status, 410);
    server.service.shutdown().await;

    // A cap of 0 keeps no files; result.json is always there.
    let capped = TestServer::start_with(|c| c.work.artifact_max_bytes = 0).await;
    let (_, created) =
        capped.post("/api/v1/sweeps", &tiny_sweep("capped", 0.01, json!([{ "name": "v", "values": [15] }]))).await;
    let id = created["id"].as_i64().unwrap();
    capped.wait_sweep(id, is_terminal).await;
    let run_id = runs(&capped.client, &capped.base, id).await[0]["id"].as_i64().unwrap();
    let (_, list) = capped.get(&format!("/api/v1/runs/{run_id}/artifacts")).await;
    assert_eq!(names(&list), ["result.json"]);
    capped.service.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_without_a_result_has_no_artifacts_and_the_dashboard_is_served() {
    let server = TestServer::start_with(|c| c.work.workers = 0).await;
    let (_, created) =
        server.post("/api/v1/sweeps", &tiny_sweep("waiting", 0.01, json!([{ "name": "v", "values": [15] }]))).await;
    let id = created["id"].as_i64().unwrap();
    let run_id = runs(&server.client, &server.base, id).await[0]["id"].as_i64().unwrap();
    let (status, list) = server.get(&format!("/api/v1/runs/{run_id}/artifacts")).await;
    assert_eq!(status, 200);
    assert_eq!(list, json!({ "run_id": run_id, "computed_by": null, "artifacts": [] }));
    let (status, err) = server.get(&format!("/api/v1/runs/{run_id}/artifacts/final.vtu")).await;
    assert_eq!(status, 404, "{err}");
    // The pending point is drawn (grey) in the figure.
    let (status, _, svg) = bytes(&server, &format!("/api/v1/sweeps/{id}/outcomes.svg"), false).await;
    assert_eq!(status, 200);
    assert!(String::from_utf8(svg).unwrap().contains("0 of 1 points computed"));

    // The dashboard: a page and its scripts from the binary, nothing from elsewhere.
    let page = server.client.get(server.url("/")).send().await.unwrap();
    assert!(page.headers()["content-type"].to_str().unwrap().starts_with("text/html"));
    let html = page.text().await.unwrap();
    for asset in ["/ui/common.js", "/ui/map.js", "/ui/app.js", "/ui/style.css"] {
        assert!(html.contains(asset));
        let r = server.client.get(server.url(asset)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 200, "{asset}");
        // The SVG namespace is a name, not a download.
        let text = r.text().await.unwrap().replace("http://www.w3.org/2000/svg", "");
        assert!(!text.contains("http://") && !text.contains("https://"), "{asset} loads nothing from elsewhere");
    }
    assert!(!html.contains("http://") && !html.contains("https://"));
    let (status, _) = server.get("/ui/missing.js").await;
    assert_eq!(status, 404);
    server.service.shutdown().await;
}
