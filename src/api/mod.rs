//! The HTTP API v1: one file per resource, problem+json errors.

pub mod access;
pub mod cameras;
pub mod captures;
pub mod detectors;
pub mod devices;
pub mod extract;
pub mod fingerprints;
pub mod floorplans;
pub mod frames;
pub mod health;
pub mod impinj;
pub mod locate;
pub mod objects;
pub mod openapi;
pub mod problem;
pub mod readers;
pub mod readings;
pub mod references;
pub mod rules;
pub mod settings;
pub mod sites;
pub mod stream;
pub mod teaching;
pub mod transfer;
pub mod validate;

use axum::Router;

use problem::ApiError;

use crate::state::AppState;

/// Body limit of every route that sets none of its own: a site, reader, fingerprint (520
/// readers), camera or object is a few kilobytes of JSON.
pub const JSON_BODY_LIMIT: usize = 64 * 1024;

/// Every API route; the caller adds state, static pages and middleware.
pub fn routes() -> Router<AppState> {
    Router::new()
        .merge(health::router())
        .merge(sites::router())
        .merge(readers::router())
        .merge(fingerprints::router())
        .merge(floorplans::router())
        .merge(locate::router())
        .merge(captures::router())
        .merge(readings::router())
        .merge(impinj::router())
        .merge(cameras::router())
        .merge(devices::router())
        .merge(objects::router())
        .merge(references::router())
        .merge(stream::router())
        .merge(frames::router())
        .merge(detectors::router())
        .merge(teaching::router())
        .merge(transfer::router())
        .route("/api/{*rest}", axum::routing::any(no_such_route))
        // Outermost, so each route's own limit (uploads, imports, batches) overrides it.
        .layer(axum::extract::DefaultBodyLimit::max(JSON_BODY_LIMIT))
}

/// Unrouted API paths answer 404 problem+json rather than falling through to the pages.
async fn no_such_route(uri: axum::http::Uri) -> ApiError {
    ApiError::NotFound(format!("no API route {}", uri.path()))
}
