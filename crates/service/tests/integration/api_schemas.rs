//! The API's responses against its OpenAPI document, in process (the router called with
//! `oneshot` on an in-memory database, no sockets): every object a route returns carries
//! exactly the properties its schema names (required ones always, none undocumented), so
//! the view types and the document cannot drift apart; every documented operation is
//! routed and no other method of its path; the served document is the generated one, and
//! the committed `api/openapi.json` is that document.

use crate::queue_checks;
use std::sync::Arc;

use accrete_service::storage::{self, Completion, DynStore};
use accrete_service::{router, Config};
use axum::body::Body;
use axum::http::{Method, Request};
use serde_json::{json, Value};
use tower::ServiceExt;

/// The committed copy, for readers, the fuzzer (`tests/e2e/api_fuzz.rs`) and clients.
const COMMITTED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../api/openapi.json");

struct App {
    router: axum::Router,
    store: DynStore,
}

impl App {
    async fn new() -> App {
        let config = Config::from_args(["--workers", "0"]).unwrap();
        let store = storage::connect("sqlite::memory:").await.expect("in-memory database");
        App { router: router(&config, store.clone(), Arc::default(), Arc::default()), store }
    }

    async fn call(&self, method: Method, uri: &str, body: Option<Value>) -> (u16, Value) {
        let request = Request::builder().method(method).uri(uri).header("content-type", "application/json");
        let body = body.map_or_else(Body::empty, |b| Body::from(b.to_string()));
        let response = self.router.clone().oneshot(request.body(body).unwrap()).await.unwrap();
        let status = response.status().as_u16();
        let bytes = axum::body::to_bytes(response.into_body(), 1 << 24).await.unwrap();
        (status, serde_json::from_slice(&bytes).unwrap_or(Value::Null))
    }
}

/// The schema of the response `status` of `method path`.
fn response_schema<'a>(spec: &'a Value, method: &str, path: &str, status: u16) -> &'a Value {
    let op = &spec["paths"][path][method];
    let schema = &op["responses"][status.to_string()]["content"]["application/json"]["schema"];
    assert!(schema.is_object(), "{method} {path} documents no JSON response {status}");
    schema
}

fn resolve<'a>(spec: &'a Value, schema: &'a Value) -> &'a Value {
    match schema["$ref"].as_str() {
        Some(r) => &spec["components"]["schemas"][r.trim_start_matches("#/components/schemas/")],
        None => schema,
    }
}

/// Walk `value` along `schema`: objects with listed properties have their required keys
/// and no others; arrays are checked item by item; `null` passes where the schema allows it.
fn check(spec: &Value, schema: &Value, value: &Value, at: &str) {
    let schema = resolve(spec, schema);
    if let Some(options) = schema["oneOf"].as_array() {
        let fits = |s: &Value| {
            let s = resolve(spec, s);
            match value {
                Value::Null => s["type"] == "null",
                Value::Object(_) => s["type"] == "object",
                _ => true,
            }
        };
        let option = options.iter().find(|s| fits(s)).unwrap_or_else(|| panic!("{at}: {value} fits no option"));
        return check(spec, option, value, at);
    }
    match value {
        Value::Object(map) => {
            let Some(props) = schema["properties"].as_object() else { return };
            // A map's other keys are its entries; `false` allows none.
            if schema.get("additionalProperties").is_some_and(|a| a != false) {
                return;
            }
            for key in map.keys() {
                assert!(props.contains_key(key), "{at}: `{key}` is served but not in the schema");
            }
            for key in schema["required"].as_array().into_iter().flatten() {
                let key = key.as_str().unwrap();
                assert!(map.contains_key(key), "{at}: required `{key}` is not served");
            }
            for (key, v) in map {
                check(spec, &props[key], v, &format!("{at}.{key}"));
            }
        }
        Value::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                check(spec, &schema["items"], item, &format!("{at}[{k}]"));
            }
        }
        _ => {}
    }
}

/// Every key a detail view serves is in its schema and every property of the schema is
/// served: for the single sweep, run and result there are no optional fields.
fn all_properties_served(spec: &Value, schema: &str, value: &Value) {
    let props = spec["components"]["schemas"][schema]["properties"].as_object().unwrap();
    let served: Vec<&String> = value.as_object().unwrap().keys().collect();
    let documented: Vec<&String> = props.keys().collect();
    let mut a = served.clone();
    let mut b = documented.clone();
    a.sort();
    b.sort();
    assert_eq!(a, b, "{schema}: served keys against documented properties");
}

#[tokio::test]
async fn responses_carry_exactly_the_documented_properties() {
    let spec: Value = serde_json::from_str(&accrete_service::openapi_json()).unwrap();
    let app = App::new().await;
    let sweep = json!({ "name": "schemas", "base": { "preset": "study-v20-b0", "particles": 300, "t_end": 0.05 },
                        "axes": [{ "name": "v", "values": [10, 20] }, { "name": "b", "values": [0.0, 0.5] }] });
    let (status, created) = app.call(Method::POST, "/api/v1/sweeps", Some(sweep)).await;
    assert_eq!(status, 201, "{created}");
    check(&spec, response_schema(&spec, "post", "/api/v1/sweeps", 201), &created, "created");
    all_properties_served(&spec, "SweepCreated", &created);
    let id = created["id"].as_i64().unwrap();

    // One run computed (through the queue, as a worker would), one failed.
    let now = storage::now_millis();
    let c = app.store.claim("t:1:0", now, now + 60_000).await.unwrap().unwrap();
    assert!(app
        .store
        .complete(c.lease(), now, Completion::Computed(queue_checks::result(&c.scenario_hash)))
        .await
        .unwrap());
    let f = app.store.claim("t:1:0", now, now + 60_000).await.unwrap().unwrap();
    let failure = storage::FailureRecord {
        kind: storage::FailureKind::NonFinite,
        message: "velocity is NaN".into(),
        diagnostics_json: Some(r#"{"step": 3}"#.into()),
    };
    assert!(app.store.fail(f.lease(), now, &failure, None).await.unwrap());

    let get = |path: &str, uri: String| (path.to_string(), uri);
    let reads = [
        get("/api/v1/sweeps", "/api/v1/sweeps".into()),
        get("/api/v1/sweeps/{id}", format!("/api/v1/sweeps/{id}")),
        get("/api/v1/sweeps/{id}/runs", format!("/api/v1/sweeps/{id}/runs")),
        get("/api/v1/sweeps/{id}/outcomes", format!("/api/v1/sweeps/{id}/outcomes?x=v&y=b")),
        get("/api/v1/sweeps/{id}/outcomes", format!("/api/v1/sweeps/{id}/outcomes?x=v")),
        get("/api/v1/runs/{id}", format!("/api/v1/runs/{}", c.run_id)),
        get("/api/v1/runs/{id}", format!("/api/v1/runs/{}", f.run_id)),
        get("/api/v1/runs/{id}/artifacts", format!("/api/v1/runs/{}/artifacts", c.run_id)),
        get("/api/v1/runs/{id}/artifacts", format!("/api/v1/runs/{}/artifacts", f.run_id)),
        get("/api/v1/presets", "/api/v1/presets".into()),
        get("/api/v1/vocabulary", "/api/v1/vocabulary".into()),
    ];
    for (path, uri) in &reads {
        let (status, body) = app.call(Method::GET, uri, None).await;
        assert_eq!(status, 200, "{uri}: {body}");
        check(&spec, response_schema(&spec, "get", path, 200), &body, uri);
    }
    let (_, sweep) = app.call(Method::GET, &format!("/api/v1/sweeps/{id}"), None).await;
    all_properties_served(&spec, "Sweep", &sweep);
    let (_, run) = app.call(Method::GET, &format!("/api/v1/runs/{}", c.run_id), None).await;
    all_properties_served(&spec, "Run", &run);
    all_properties_served(&spec, "RunResultSummary", &run["result"]);
    let (_, failed) = app.call(Method::GET, &format!("/api/v1/runs/{}", f.run_id), None).await;
    assert_eq!(failed["error"]["kind"], "non_finite");

    let actions = [
        ("/api/v1/runs/{id}/retry", format!("/api/v1/runs/{}/retry", f.run_id)),
        ("/api/v1/sweeps/{id}/retry-failed", format!("/api/v1/sweeps/{id}/retry-failed")),
        ("/api/v1/sweeps/{id}/cancel", format!("/api/v1/sweeps/{id}/cancel")),
    ];
    for (path, uri) in &actions {
        let (status, body) = app.call(Method::POST, uri, None).await;
        assert_eq!(status, 200, "{uri}: {body}");
        check(&spec, response_schema(&spec, "post", path, 200), &body, uri);
    }

    // Errors: a query parameter that does not parse is named, in the documented shape.
    let (status, err) = app.call(Method::GET, &format!("/api/v1/sweeps/{id}/runs?limit=many"), None).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("limit")), "{err}");
    check(&spec, &json!({ "$ref": "#/components/schemas/Error" }), &err, "error");
    let (status, err) = app.call(Method::GET, &format!("/api/v1/sweeps/{id}/runs?state=done"), None).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("state")), "{err}");
    let (status, err) = app.call(Method::GET, &format!("/api/v1/sweeps/{id}/outcomes?format=xml"), None).await;
    assert_eq!((status, err["field"].as_str()), (422, Some("format")), "{err}");
}

#[tokio::test]
async fn the_served_document_is_the_generated_one() {
    let app = App::new().await;
    let (status, served) = app.call(Method::GET, "/api/openapi.json", None).await;
    assert_eq!(status, 200);
    assert_eq!(served, serde_json::from_str::<Value>(&accrete_service::openapi_json()).unwrap());
}

/// `api/openapi.json` is the generated document; `UPDATE_OPENAPI=1` rewrites it.
#[test]
fn the_committed_document_is_current() {
    let generated = accrete_service::openapi_json();
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(COMMITTED, &generated).expect("api/openapi.json is writable");
    }
    let committed = std::fs::read_to_string(COMMITTED).unwrap_or_default();
    assert!(
        committed == generated,
        "api/openapi.json is not the generated OpenAPI document; regenerate it with \
         `cargo run -p accrete-service --example openapi > api/openapi.json` \
         (or `UPDATE_OPENAPI=1 cargo test -p accrete-service --test integration api_schemas::`) and commit it"
    );
}

/// The path with its parameters filled in.
fn concrete(path: &str) -> String {
    path.replace("{id}", "999999").replace("{name}", "result.json").replace("{asset}", "app.js")
}

/// The router against the document: every documented operation is routed (not answered by
/// the "no route" or "method not allowed" fallbacks) and every other method of a documented
/// path is refused with 405. Every route is in the document by construction: the router is
/// built from the handlers' descriptions (`api::openapi::routes`).
#[tokio::test]
async fn the_router_serves_exactly_the_documented_operations() {
    let spec: Value = serde_json::from_str(&accrete_service::openapi_json()).unwrap();
    let app = App::new().await;
    let paths = spec["paths"].as_object().unwrap();
    assert!(paths.len() >= 20, "every route is described: {}", paths.len());
    for (path, ops) in paths {
        let ops = ops.as_object().unwrap();
        for method in [Method::GET, Method::POST, Method::PUT, Method::DELETE, Method::PATCH] {
            let documented = ops.contains_key(&method.as_str().to_lowercase());
            let body = (method != Method::GET).then(|| json!({}));
            let (status, answer) = app.call(method.clone(), &concrete(path), body).await;
            if documented {
                assert_ne!(answer["error"], "no_route", "{method} {path} is documented but not routed");
                assert_ne!(status, 405, "{method} {path} is documented but not routed");
            } else {
                assert_eq!((status, &answer["error"]), (405, &json!("method_not_allowed")), "{method} {path}");
            }
        }
    }
    let (status, missing) = app.call(Method::GET, "/api/v1/nothing-here", None).await;
    assert_eq!((status, missing["error"].as_str()), (404, Some("no_route")));
}
