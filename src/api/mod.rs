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

use problem::ApiError;

use crate::state::AppState;

/// Every API route; the caller adds state, static pages and middleware.
pub fn routes() -> Router<AppState> {
    Router::new()
        .merge(health::router())
        .merge(sites::router())
        .merge(readers::router())
        .merge(fingerprints::router())
        .merge(locate::router())
        .merge(captures::router())
        .merge(readings::router())
        .merge(impinj::router())
        .merge(cameras::router())
        .merge(devices::router())
        .merge(objects::router())
        .merge(stream::router())
        .merge(frames::router())
        .merge(detectors::router())
        .route("/api/{*rest}", axum::routing::any(no_such_route))
}

/// Unrouted API paths answer 404 problem+json rather than falling through to the pages.
async fn no_such_route(uri: axum::http::Uri) -> ApiError {
    ApiError::NotFound(format!("no API route {}", uri.path()))
}
