//! openapi.yaml is generated from the code; this keeps the committed file fresh and valid.

use std::path::Path;

const COMMITTED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml");

#[test]
fn committed_openapi_is_fresh() {
    let generated = tagsight::api::openapi::yaml();
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(COMMITTED, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(COMMITTED).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi.yaml is stale: run `UPDATE_OPENAPI=1 cargo test --test api openapi` and commit it"
    );
}

/// Validated with openapi-spec-validator (installed by .ci/run) as an independent check.
#[test]
fn committed_openapi_validates_as_openapi_3() {
    assert!(Path::new(COMMITTED).exists());
    let output = std::process::Command::new("python3")
        .args(["-m", "openapi_spec_validator", COMMITTED])
        .output()
        .expect("python3 runs");
    assert!(
        output.status.success(),
        "openapi.yaml does not validate (pip install openapi-spec-validator):\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn every_route_is_documented() {
    let document = tagsight::api::openapi::yaml();
    for path in [
        "/api/v1/sites/{site}/fingerprints/import",
        "/api/v1/sites/{site}/captures/{capture}",
        "/api/v1/objects/{object}/location",
        "/api/v1/sites/{site}/stream",
        "/healthz",
    ] {
        assert!(document.contains(&format!("{path}:")), "{path} missing");
    }
}
