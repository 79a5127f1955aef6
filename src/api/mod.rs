//! The HTTP API v1: one file per resource, problem+json errors.

pub mod cameras;
pub mod captures;
pub mod detectors;
pub mod devices;
pub mod extract;
pub mod fingerprints;
pub mod frames;
pub mod health;
pub mod impinj;
pub mod locate;
pub mod objects;
pub mod openapi;
pub mod problem;
pub mod readers;
pub mod readings;
pub mod settings;
pub mod sites;
pub mod stream;
pub mod validate;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};

use crate::state::AppState;

pub use problem::{ApiError, ApiResult, Problem};

/// Every API route; the caller adds state, static pages and middleware.
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/healthz", get(health::healthz))
        .route("/metrics", get(health::metrics))
        .route("/api/v1/sites", post(sites::create).get(sites::list))
        .route(
            "/api/v1/sites/{site}",
            get(sites::get).patch(sites::update).delete(sites::delete),
        )
        .route(
            "/api/v1/sites/{site}/readers",
            post(readers::create).get(readers::list),
        )
        .route(
            "/api/v1/sites/{site}/readers/{reader}",
            axum::routing::delete(readers::delete),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints",
            post(fingerprints::create).get(fingerprints::list),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints/import",
            post(fingerprints::import)
                .layer(DefaultBodyLimit::max(fingerprints::IMPORT_BODY_LIMIT)),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints/evaluation",
            get(fingerprints::evaluation),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints/{fingerprint}",
            axum::routing::delete(fingerprints::delete),
        )
        .route("/api/v1/sites/{site}/locate", post(locate::locate))
        .route("/api/v1/sites/{site}/captures", post(captures::create))
        .route(
            "/api/v1/sites/{site}/captures/{capture}",
            get(captures::get),
        )
        .route("/api/v1/sites/{site}/readings", post(readings::post))
        .route(
            "/api/v1/sites/{site}/readings/impinj",
            post(impinj::post).layer(DefaultBodyLimit::max(impinj::IMPINJ_BODY_LIMIT)),
        )
        .route(
            "/api/v1/sites/{site}/cameras",
            post(cameras::create).get(cameras::list),
        )
        .route(
            "/api/v1/cameras/{camera}",
            get(cameras::get).delete(cameras::delete),
        )
        .route(
            "/api/v1/sites/{site}/devices",
            post(devices::create).get(devices::list),
        )
        .route(
            "/api/v1/devices/{device}",
            get(devices::get).delete(devices::delete),
        )
        .route(
            "/api/v1/sites/{site}/objects",
            post(objects::create).get(objects::list),
        )
        .route("/api/v1/sites/{site}/stream", get(stream::stream))
        .route(
            "/api/v1/objects/{object}",
            get(objects::get).delete(objects::delete),
        )
        .route("/api/v1/objects/{object}/location", get(objects::location))
        .route(
            "/api/v1/cameras/{camera}/frames",
            post(frames::upload).layer(DefaultBodyLimit::max(frames::FRAME_BODY_LIMIT)),
        )
        .route("/api/v1/cameras/{camera}/frames/{frame}", get(frames::get))
        .route(
            "/api/v1/cameras/{camera}/frames/{frame}/rgb",
            get(frames::rgb),
        )
        .route(
            "/api/v1/objects/{object}/samples",
            post(detectors::add_samples)
                .layer(DefaultBodyLimit::max(detectors::SAMPLES_BODY_LIMIT)),
        )
        .route(
            "/api/v1/objects/{object}/detector/train",
            post(detectors::train),
        )
        .route("/api/v1/objects/{object}/detector", get(detectors::get))
        .route("/api/{*rest}", axum::routing::any(no_such_route))
}

/// Unrouted API paths answer 404 problem+json rather than falling through to the pages.
async fn no_such_route(uri: axum::http::Uri) -> ApiError {
    ApiError::NotFound(format!("no API route {}", uri.path()))
}
