//! GET /api/v1/sites/{site}/stream: live events over a WebSocket.
//!
//! Each client reads from the shared broadcast ring, so a stalled client costs at most the
//! ring's fixed size; when it falls behind it gets a `lagged` event and stays connected.

use std::collections::HashSet;
use std::sync::Arc;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade, close_code};
use axum::response::Response;
use axum::routing;
use futures_util::SinkExt;
use futures_util::stream::StreamExt;
use serde::Deserialize;
use tokio::sync::broadcast::error::RecvError;

use super::extract::Path;
use super::problem::{ApiError, ApiResult, Problem};
use crate::events::SiteEvent;
use crate::service::lookup;
use crate::state::AppState;

/// What a client may send: `{"subscribe": [object ids]}`; an empty list means everything.
#[derive(Debug, Deserialize)]
struct ClientMessage {
    subscribe: Vec<i64>,
}

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new().route("/api/v1/sites/{site}/stream", routing::get(stream))
}

#[utoipa::path(operation_id = "stream_stream", get, path = "/api/v1/sites/{site}/stream", tag = "stream", params(("site" = i64, Path)),
    responses((status = 101, description = "WebSocket of JSON events: location, frame, lagged"),
              (status = 400, description = "Not a WebSocket upgrade", body = Problem),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn stream(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> ApiResult<Response> {
    lookup::existing_site(&state, site_id).await?;
    let upgrade = upgrade.map_err(|rejection| {
        ApiError::BadRequest(format!(
            "a WebSocket upgrade is needed: {}",
            rejection.body_text()
        ))
    })?;
    Ok(upgrade.on_upgrade(move |socket| serve_client(state, site_id, socket)))
}

fn wanted(event: &SiteEvent, site_id: i64, filter: &HashSet<i64>) -> bool {
    event.site_id == site_id
        && (filter.is_empty()
            || event.object_ids.is_empty()
            || event.object_ids.iter().any(|id| filter.contains(id)))
}

/// Resolves once the server is stopping (or its state is gone).
async fn stopped(shutdown: &mut tokio::sync::watch::Receiver<bool>) {
    let _ = shutdown.wait_for(|stopping| *stopping).await.is_ok();
}

async fn serve_client(state: AppState, site_id: i64, socket: WebSocket) {
    state.metrics.stream_opened();
    let mut events = state.tracker.events().subscribe();
    let mut shutdown = state.shutdown.clone();
    let (mut sink, mut incoming) = socket.split();
    let mut filter = HashSet::new();
    loop {
        let outgoing: Option<Utf8Bytes> = tokio::select! {
            () = stopped(&mut shutdown) => {
                let close = CloseFrame { code: close_code::AWAY, reason: "server shutting down".into() };
                let _ = tokio::time::timeout(std::time::Duration::from_secs(1), sink.send(Message::Close(Some(close)))).await;
                break;
            }
            received = events.recv() => match received {
                Ok(event) if wanted(&event, site_id, &filter) => Some(Utf8Bytes::from(Arc::clone(&event.json).as_ref())),
                Ok(_) => None,
                Err(RecvError::Lagged(skipped)) => {
                    state.metrics.stream_lagged(skipped);
                    Some(format!(r#"{{"type":"lagged","skipped":{skipped}}}"#).into())
                }
                Err(RecvError::Closed) => break,
            },
            message = incoming.next() => match message {
                Some(Ok(Message::Text(text))) => {
                    if let Ok(ClientMessage { subscribe }) = serde_json::from_str(&text) {
                        filter = subscribe.into_iter().collect();
                    }
                    None
                }
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => None,
            },
        };
        if let Some(text) = outgoing {
            // A client that stops reading blocks this send; shutdown must still end it.
            tokio::select! {
                sent = sink.send(Message::Text(text)) => if sent.is_err() { break },
                () = stopped(&mut shutdown) => break,
            }
        }
    }
    state.metrics.stream_closed();
}
