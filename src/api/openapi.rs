//! The OpenAPI document of what the server serves; openapi.yaml is written from it.

use utoipa::openapi::path::{Operation, ParameterIn, PathItem};
use utoipa::openapi::{ContentBuilder, Ref, RefOr, ResponseBuilder};
use utoipa::{Modify, OpenApi};

use super::access::SecurityDocs;
use super::{
    cameras, captures, detectors, devices, fingerprints, floorplans, frames, health, impinj,
    locate, objects, readers, readings, references, sites, stream, teaching, transfer,
};

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

#[derive(OpenApi)]
#[openapi(
    info(title = "tagsight", description = "Finds RFID-tagged objects indoors: RSSI fingerprinting fused with RGB-D detection."),
    paths(
        health::healthz, health::metrics,
        sites::create, sites::list, sites::get, sites::update, sites::delete, sites::tune,
        floorplans::put, floorplans::get,
        transfer::export, transfer::import,
        readers::create, readers::list, readers::delete,
        fingerprints::create, fingerprints::import, fingerprints::list, fingerprints::delete, fingerprints::evaluation,
        locate::locate,
        captures::create, captures::get,
        readings::post, impinj::post, impinj::post_to_device,
        cameras::create, cameras::list, cameras::get, cameras::delete,
        devices::create, devices::list, devices::get, devices::delete,
        frames::upload, frames::latest, frames::get, frames::rgb,
        detectors::add_samples, detectors::train, detectors::get,
        teaching::sample_from_frame, teaching::list_proposals, teaching::proposal_image, teaching::accept, teaching::reject,
        objects::create, objects::list, objects::find, objects::get, objects::delete, objects::location,
        references::put, references::get, references::delete,
        stream::stream,
    ),
    modifiers(&ProblemResponses, &SecurityDocs),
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
        (name = "teaching", description = "Training samples from live frames: drawn boxes and RFID-assisted proposals"),
        (name = "devices", description = "Real readers: LLRP and Impinj IoT"),
        (name = "stream", description = "Live events"),
        (name = "health", description = "Liveness and metrics"),
    )
)]
pub struct ApiDoc;

/// Makes every error response say what the server sends: problem+json bodies, and the
/// statuses the extractors answer with before a handler runs (a path id or query parameter that
/// does not parse: 400; a JSON body that is malformed, too large, not JSON or of the wrong
/// shape: 400, 413, 415, 422).
struct ProblemResponses;

/// A status an extractor can answer with, and why.
const PATH_REJECTION: (&str, &str) = ("400", "A path parameter does not parse");
const QUERY_REJECTION: (&str, &str) = ("400", "A query parameter does not parse");
const JSON_REJECTIONS: [(&str, &str); 4] = [
    ("400", "Malformed JSON"),
    ("413", "Body too large"),
    ("415", "Not application/json"),
    (
        "422",
        "The JSON is not of the schema's shape, or a field is invalid",
    ),
];

fn operations(item: &mut PathItem) -> impl Iterator<Item = &mut Operation> {
    [
        &mut item.get,
        &mut item.put,
        &mut item.post,
        &mut item.delete,
        &mut item.patch,
        &mut item.head,
        &mut item.options,
        &mut item.trace,
    ]
    .into_iter()
    .filter_map(Option::as_mut)
}

fn is_problem(schema: Option<&RefOr<utoipa::openapi::schema::Schema>>) -> bool {
    matches!(schema, Some(RefOr::Ref(r)) if r.ref_location.ends_with("/Problem"))
}

impl Modify for ProblemResponses {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        for item in openapi.paths.paths.values_mut() {
            for operation in operations(item) {
                let parameters = operation.parameters.as_deref().unwrap_or_default();
                let mut implied = Vec::new();
                if parameters
                    .iter()
                    .any(|p| p.parameter_in == ParameterIn::Path)
                {
                    implied.push(PATH_REJECTION);
                }
                if parameters
                    .iter()
                    .any(|p| p.parameter_in == ParameterIn::Query)
                {
                    implied.push(QUERY_REJECTION);
                }
                let json_body = operation
                    .request_body
                    .as_ref()
                    .is_some_and(|body| body.content.contains_key("application/json"));
                if json_body {
                    implied.extend(JSON_REJECTIONS);
                }
                let mut by_status: std::collections::BTreeMap<&str, Vec<&str>> =
                    std::collections::BTreeMap::new();
                for (status, description) in implied {
                    by_status.entry(status).or_default().push(description);
                }
                let responses = &mut operation.responses.responses;
                for (status, descriptions) in by_status {
                    let description = descriptions.join("; ");
                    responses.entry(status.to_owned()).or_insert_with(|| {
                        RefOr::T(
                            ResponseBuilder::new()
                                .description(description)
                                .content(
                                    PROBLEM_JSON,
                                    ContentBuilder::new()
                                        .schema(Some(Ref::from_schema_name("Problem")))
                                        .build(),
                                )
                                .build(),
                        )
                    });
                }
                for response in responses.values_mut() {
                    let RefOr::T(response) = response else {
                        continue;
                    };
                    let problem = response
                        .content
                        .get("application/json")
                        .is_some_and(|content| is_problem(content.schema.as_ref()));
                    if problem {
                        let content = response
                            .content
                            .shift_remove("application/json")
                            .expect("checked above");
                        response.content.insert(PROBLEM_JSON.to_owned(), content);
                    }
                }
            }
        }
    }
}

/// The document as YAML, as committed in openapi.yaml.
pub fn yaml() -> String {
    ApiDoc::openapi()
        .to_yaml()
        .expect("the OpenAPI document serialises")
}
