//! The committed `openapi.yaml` is the document the code generates.

use headneck::http::openapi;

#[test]
fn committed_openapi_yaml_matches_the_code() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml");
    let generated = openapi::yaml();
    // Rewriting the file makes this test pass whatever it held: never
    // where `CI` is set (as CI services do), so that a stray
    // UPDATE_OPENAPI cannot hide a drift there.
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        assert!(
            std::env::var_os("CI").is_none(),
            "UPDATE_OPENAPI is set under CI: the drift check would compare the file with itself"
        );
        std::fs::write(path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(path).expect("openapi.yaml is committed");
    assert!(
        committed == generated,
        "openapi.yaml is out of date: regenerate with `cargo run -- openapi > openapi.yaml` \
         (or UPDATE_OPENAPI=1 cargo test --test openapi)"
    );
}

#[test]
fn every_route_is_documented() {
    let doc = openapi::yaml();
    for path in [
        "/healthz",
        "/readyz",
        "/metrics",
        "/openapi.yaml",
        "/v1/presets",
        "/v1/admittance",
    ] {
        assert!(
            doc.contains(&format!("\n  {path}:\n")),
            "{path} missing from the OpenAPI document"
        );
    }
    // Units are documented on the admittance fields.
    assert!(doc.contains("rad/s² per N"));
    assert!(doc.contains("application/problem+json"));
}
