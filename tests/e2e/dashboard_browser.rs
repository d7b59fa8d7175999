//! The dashboard in a real headless browser (Debian's `chromium` and `chromium-driver`)
//! against a real `accrete serve` with a tiny, completed sweep: the sweep is listed with
//! its progress; the outcome map has one cell per point in the class colours; a click opens
//! the run with its density image loaded; the submit form shows the server's 422 next to the
//! field; cancel is refused without the token and works with it. Screenshots go to
//! `target/browser-test/`. Without chromium or chromedriver the test prints
//! "skipped: ..." and passes (`.ci/run` installs both).

use std::path::PathBuf;

use crate::browser_support::{find_program, Browser, Guard};
use crate::service_support::*;
use serde_json::{json, Value};

const TOKEN: &str = "browser-test-token";

fn spawn_server(db: &std::path::Path) -> (Guard, String) {
    // Half the test's points fail on purpose; their warnings would only be noise here.
    let extra = ["--threads-per-run", "2", "--node-id", "browser-node", "--token", TOKEN];
    let (child, base) = spawn_serve(db, &extra, "error");
    (Guard(child), base)
}

async fn submit(client: &reqwest::Client, base: &str, body: &Value) -> i64 {
    let r = client.post(format!("{base}/api/v1/sweeps")).bearer_auth(TOKEN).json(body).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 201);
    r.json::<Value>().await.unwrap()["id"].as_i64().unwrap()
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dashboard_in_headless_chromium() {
    let (Some(chromium), Some(driver)) =
        (find_program(&["chromium", "chromium-browser", "google-chrome"]), find_program(&["chromedriver"]))
    else {
        // Straight to the stderr stream, past the test harness's capture, so that a plain
        // `cargo test` shows it.
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            b"dashboard_in_headless_chromium: skipped: chromium and chromedriver are needed \
              (apt-get install chromium chromium-driver)\n",
        );
        return;
    };
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target").join("browser-test");
    std::fs::create_dir_all(&out).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (_server, base) = spawn_server(&dir.path().join("dashboard.db"));
    let client = reqwest::Client::new();

    // A tiny sweep over two axes, run to the end before the browser looks. A third axis
    // makes half the points fail at once: a time-step floor above the natural step.
    let body = tiny_sweep(
        "browser map",
        0.01,
        json!([
            { "name": "v", "values": [10, 20] },
            { "name": "b", "values": [0, 0.5] },
            { "name": "numerics.dt_floor", "values": [1e-9, 0.005] },
        ]),
    );
    let id = submit(&client, &base, &body).await;
    let sweep = wait_sweep(&client, &base, id, is_terminal).await;
    assert_eq!(sweep["counts"]["succeeded"], 4, "{sweep}");
    assert_eq!(sweep["counts"]["failed"], 4, "{sweep}");

    let browser = match Browser::start(&driver, &chromium).await {
        Ok(b) => b,
        Err(e) => panic!("chromium and chromedriver are installed but no session starts: {e}"),
    };

    // Sweeps list: the sweep with its status, its counts in words, and a half-full bar (the
    // failed half counts as not done).
    browser.goto(&format!("{base}/#/")).await;
    let row = browser
        .wait(
            &format!(
                "const r = document.querySelector('#sweeps-body tr[data-sweep=\"{id}\"]'); \
                 return r && {{ text: r.textContent, progress: r.querySelector('[data-progress]').dataset.progress }};"
            ),
            "the sweep in the list",
        )
        .await;
    assert!(row["text"].as_str().unwrap().contains("browser map"), "{row}");
    assert!(row["text"].as_str().unwrap().contains("8 runs: 4 succeeded4 failed"), "{row}");
    assert_eq!(row["progress"], "0.5", "{row}");
    browser.screenshot(&out.join("sweeps.png")).await;

    // The sweep page: one cell per point, each in its class colour from the shared palette.
    browser.goto(&format!("{base}/#/sweeps/{id}")).await;
    let cells = browser
        .wait(
            "const c = [...document.querySelectorAll('#map rect.cell')]; \
             return c.length === 4 && c.map(r => ({ fill: r.getAttribute('fill'), class: r.dataset.class, run: r.dataset.run }));",
            "four map cells",
        )
        .await;
    let runs = runs(&client, &base, id).await;
    for cell in cells.as_array().unwrap() {
        let run = runs
            .iter()
            .find(|r| cell["run"].as_str().unwrap().parse::<i64>().ok() == r["id"].as_i64())
            .expect("cell's run");
        let class = run["result"]["class"].as_str().unwrap();
        assert_eq!(cell["class"], class, "{cell}");
        assert_eq!(cell["fill"], hex(accrete_output::outcome_map::class_colour(class)), "{cell}");
    }
    let legend = browser.eval("return document.querySelector('#legend').textContent;", json!([])).await;
    for cell in cells.as_array().unwrap() {
        let class = cell["class"].as_str().unwrap();
        let label = accrete_output::outcome_map::class_style(class).map_or(class, |s| s.label);
        assert!(legend.as_str().unwrap().contains(label), "legend {legend} lacks {label}");
    }
    browser.screenshot(&out.join("outcome-map.png")).await;
    // A finished sweep offers only what can act: no Cancel, Retry for its failed runs; its
    // counts read "8 runs: ..." (issue 19, Rough).
    let actions = browser
        .wait(
            "const c = document.querySelector('#cancel-sweep'), r = document.querySelector('#retry-failed'); \
             const h = document.querySelector('#sweep-head'); \
             return c.hidden && !r.hidden && h.textContent.includes('8 runs: ') && h.textContent;",
            "the finished sweep's actions",
        )
        .await;
    assert!(actions.as_str().unwrap().contains("4 failed"), "{actions}");

    // Hovering a cell shows its numbers.
    let tip = browser
        .eval(
            "const r = document.querySelector('#map rect.cell'); const b = r.getBoundingClientRect(); \
             r.dispatchEvent(new MouseEvent('mousemove', { bubbles: true, clientX: b.x + 5, clientY: b.y + 5 })); \
             const t = document.getElementById('tooltip'); return !t.hidden && t.textContent;",
            json!([]),
        )
        .await;
    let tip = tip.as_str().expect("a visible tooltip");
    for part in ["impact speed v [m/s]: ", "Q: ", "M₁/M: ", "remnant density: "] {
        assert!(tip.contains(part), "tooltip {tip:?} lacks {part:?}");
    }
    // Colouring by Q switches the cells to the continuous scale.
    browser
        .eval(
            "const s = document.getElementById('map-colour'); s.value = 'q'; \
             s.dispatchEvent(new Event('change', { bubbles: true }));",
            json!([]),
        )
        .await;
    browser
        .wait(
            "return [...document.querySelectorAll('#map rect.cell')].every(r => r.getAttribute('fill').startsWith('rgb(')) \
             && document.querySelector('#legend').textContent.includes('log scale');",
            "the map coloured by Q",
        )
        .await;
    // The figure links draw the map as the page colours it.
    let links = browser
        .eval("return [...document.querySelectorAll('#figure-links a')].map(a => a.getAttribute('href'));", json!([]))
        .await;
    let links: Vec<&str> = links.as_array().unwrap().iter().map(|l| l.as_str().unwrap()).collect();
    assert!(links[0].contains("outcomes.svg?") && links[0].contains("colour=q"), "{links:?}");
    assert!(links[1].contains("outcomes.png?") && links[1].contains("colour=q"), "{links:?}");
    assert!(!links[2].contains("colour="), "the CSV takes no colouring: {links:?}");
    // (Navigating to the same address keeps the page: the selectors are set back instead.)
    browser
        .eval(
            "const s = document.getElementById('map-colour'); s.value = 'class'; \
             s.dispatchEvent(new Event('change', { bubbles: true }));",
            json!([]),
        )
        .await;

    // The third axis, fixed by its selector at the failing value: every cell is marked failed.
    browser
        .eval(
            "const s = document.getElementById('fix-numerics.dt_floor'); s.value = '0.005'; \
             s.dispatchEvent(new Event('change', { bubbles: true }));",
            json!([]),
        )
        .await;
    let failed = browser
        .wait(
            "const c = [...document.querySelectorAll('#map rect.cell')]; \
             return c.length === 4 && c.every(r => r.dataset.state === 'failed') && \
                    { fills: c.map(r => r.getAttribute('fill')), crosses: document.querySelectorAll('#map path').length, \
                      legend: document.querySelector('#legend').textContent };",
            "the failed slice",
        )
        .await;
    let black = hex(accrete_output::outcome_map::class_colour("failed"));
    assert!(failed["fills"].as_array().unwrap().iter().all(|f| *f == json!(black)), "{failed}");
    assert_eq!(failed["crosses"], 4, "{failed}");
    assert!(failed["legend"].as_str().unwrap().contains("failed"), "{failed}");
    browser.screenshot(&out.join("outcome-map-failed.png")).await;
    browser
        .eval(
            "const s = document.getElementById('fix-numerics.dt_floor'); s.value = '1e-9'; \
             s.dispatchEvent(new Event('change', { bubbles: true }));",
            json!([]),
        )
        .await;
    browser
        .wait(
            "const c = [...document.querySelectorAll('#map rect.cell')]; \
             return c.length === 4 && c.every(r => r.dataset.state === 'succeeded' && r.getAttribute('fill').startsWith('#'));",
            "the computed slice again",
        )
        .await;

    // Hover shows the numbers; a click opens the run, whose density image loads.
    browser.click("#map rect.cell").await;
    // The figures sit below the result and its evidence and load lazily: scroll to them as
    // a reader would.
    let image = browser
        .wait(
            "const f = document.querySelector('.images'); if (f) f.scrollIntoView(); \
             const i = document.querySelector('img[data-artifact=\"final_density.png\"]'); \
             return location.hash.startsWith('#/runs/') && i && i.complete && i.naturalWidth > 0 && \
                    { w: i.naturalWidth, h: i.naturalHeight, hash: location.hash };",
            "the run page with its final density image",
        )
        .await;
    assert_eq!(image["w"], 1100, "{image}");
    assert_eq!(image["h"], 860, "{image}");
    let energy = browser
        .wait(
            "const i = document.querySelector('img[data-artifact=\"energy.png\"]'); \
             return i && i.complete && i.naturalWidth;",
            "the energy plot",
        )
        .await;
    assert!(energy.as_u64().unwrap() > 0);
    let page = browser.eval("return document.querySelector('main').textContent;", json!([])).await;
    let page = page.as_str().unwrap();
    // 0.01 s after contact the bodies still press into each other: no final class, and
    // the page says so; the union's shape is measured while they touch.
    for expected in [
        "result.json",
        "final.vtu",
        "Evidence",
        "Q = E_kin(end)/E_kin(start)",
        "One body or two?",
        "shape of the union",
    ] {
        assert!(page.contains(expected), "run page lacks {expected:?}");
    }
    let badge =
        browser.eval("const b = document.querySelector('#provisional'); return b && b.textContent;", json!([])).await;
    assert!(badge.as_str().is_some_and(|t| t.contains("not over") || t.contains("provisional")), "{badge}");
    // The evidence in words with units, not raw JSON.
    let evidence = browser.eval("return document.querySelector('#evidence').textContent;", json!([])).await;
    let evidence = evidence.as_str().unwrap();
    assert!(!evidence.contains('{') && evidence.contains(" kg"), "evidence: {evidence}");
    browser.eval("document.querySelector('.images').scrollIntoView();", json!([])).await;
    browser.screenshot(&out.join("run.png")).await;

    // Cancel: refused without the token, done with it (a longer sweep that is still queued).
    let long = tiny_sweep("to cancel", 0.3, json!([{ "name": "v", "values": [10, 12, 14, 16, 18, 20] }]));
    let long_id = submit(&client, &base, &long).await;
    browser.goto(&format!("{base}/#/sweeps/{long_id}")).await;
    browser.wait("return document.querySelector('#cancel-sweep');", "the cancel button").await;
    browser.click("#cancel-sweep").await;
    let refused = browser
        .wait("const m = document.querySelector('#action-message .error'); return m && m.textContent;", "a refusal")
        .await;
    assert!(refused.as_str().unwrap().contains("token"), "{refused}");
    let (_, still) = get(&client, &format!("{base}/api/v1/sweeps/{long_id}")).await;
    assert!(still["cancelled_at"].is_null(), "cancel without the token changed nothing: {still}");
    browser.screenshot(&out.join("cancel-refused.png")).await;

    browser.type_into("#token", TOKEN).await;
    browser.click("#token-form button[type=submit]").await;
    let stored = browser.eval("return sessionStorage.getItem('accrete-token');", json!([])).await;
    assert_eq!(stored, TOKEN);
    browser.click("#cancel-sweep").await;
    let done = browser
        .wait("const m = document.querySelector('#action-message .ok'); return m && m.textContent;", "cancel confirmed")
        .await;
    assert!(done.as_str().unwrap().contains("Cancelled"), "{done}");
    let cancelled = wait_sweep(&client, &base, long_id, |s| !s["cancelled_at"].is_null()).await;
    assert!(["cancelled", "cancelling"].contains(&cancelled["status"].as_str().unwrap()), "{cancelled}");
    browser.screenshot(&out.join("cancelled.png")).await;

    // Retry failed runs, with the token now in the session.
    browser.goto(&format!("{base}/#/sweeps/{id}")).await;
    browser.wait("return document.querySelector('#retry-failed');", "the retry button").await;
    browser.click("#retry-failed").await;
    let retried = browser
        .wait("const m = document.querySelector('#action-message .ok'); return m && m.textContent;", "retry confirmed")
        .await;
    assert!(retried.as_str().unwrap().contains("Re-queued 4 failed run(s)"), "{retried}");

    // Submit form: a bad end time comes back as a 422 shown beside its field.
    browser.goto(&format!("{base}/#/submit")).await;
    browser.wait("return document.querySelector('#submit-form select[name=preset] option');", "the presets").await;
    browser.type_into("#submit-form input[name=t_end]", "-1").await;
    browser.click("#submit-sweep").await;
    let error = browser
        .wait(
            "const f = document.querySelector('.field[data-field=\"base.t_end\"]'); \
             return f && f.classList.contains('invalid') && f.querySelector('.field-error').textContent;",
            "the field error",
        )
        .await;
    assert!(error.as_str().unwrap().contains("base.t_end"), "{error}");
    let general = browser.eval("return document.querySelector('#submit-message').textContent;", json!([])).await;
    assert_eq!(general, "", "the error is at the field, not in the general box");
    browser.screenshot(&out.join("submit-422.png")).await;

    browser.close().await;
    println!("dashboard screenshots in {}", out.display());
}

async fn get(client: &reqwest::Client, url: &str) -> (u16, Value) {
    let r = client.get(url).send().await.unwrap();
    (r.status().as_u16(), r.json().await.unwrap_or(Value::Null))
}
