//! The OpenAPI document of what the server serves; openapi.yaml is written from it.

use utoipa::OpenApi;

use super::{
    cameras, captures, detectors, devices, fingerprints, frames, health, impinj, locate, objects,
    readers, readings, sites, stream,
};

#[derive(OpenApi)]
#[openapi(
    info(title = "tagsight", description = "Finds RFID-tagged objects indoors: RSSI fingerprinting fused with RGB-D detection."),
    paths(
        health::healthz, health::metrics,
        sites::create, sites::list, sites::get, sites::update, sites::delete, sites::tune,
        readers::create, readers::list, readers::delete,
        fingerprints::create, fingerprints::import, fingerprints::list, fingerprints::delete, fingerprints::evaluation,
        locate::locate,
        captures::create, captures::get,
        readings::post, impinj::post,
        cameras::create, cameras::list, cameras::get, cameras::delete,
        devices::create, devices::list, devices::get, devices::delete,
        frames::upload, frames::get, frames::rgb,
        detectors::add_samples, detectors::train, detectors::get,
        objects::create, objects::list, objects::get, objects::delete, objects::location,
        stream::stream,
    ),
    tags(
        (name = "sites", description = "Floors and their localisation settings"),
        (name = "readers", description = "Antennas: the dimensions of a fingerprint"),
        (name = "fingerprints", description = "The surveyed RSSI map"),
        (name = "locate", description = "One-off WKNN fixes"),
        (name = "captures", description = "Surveying a point from live readings"),
        (name = "readings", description = "Live RSSI readings"),
        (name = "objects", description = "Tagged objects and where they are"),
        (name = "cameras", description = "Calibrated RGB-D cameras"),
        (name = "frames", description = "RGB-D frames through the fused pipeline"),
        (name = "detectors", description = "HOG-SVM detector training"),
        (name = "devices", description = "Real readers: LLRP and Impinj IoT"),
        (name = "stream", description = "Live events"),
        (name = "health", description = "Liveness and metrics"),
    )
)]
pub struct ApiDoc;

/// The document as YAML, as committed in openapi.yaml.
pub fn yaml() -> String {
    ApiDoc::openapi()
        .to_yaml()
        .expect("the OpenAPI document serialises")
}
