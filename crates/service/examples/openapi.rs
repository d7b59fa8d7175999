//! Prints the service's OpenAPI document, as `/api/openapi.json` serves it. The committed
//! copy is regenerated with
//! `cargo run -p accrete-service --example openapi > api/openapi.json`.

fn main() {
    print!("{}", accrete_service::openapi_json());
}
