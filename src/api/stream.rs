//! GET /api/v1/sites/{site}/stream: live events over a WebSocket.
//!
//! Each client gets the latest state of each object and camera at most at the stream rate
//! (see `events`): a stalled client holds nothing but its place and skips to the latest states
//! when it reads again.

use std::collections::HashSet;
use std::net::{IpAddr, Ipv4Addr};
use std::sync::Arc;

use axum::Extension;
use axum::Router;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade, close_code};
use axum::extract::{ConnectInfo, State};
use axum::response::Response;
use axum::routing;
use futures_util::SinkExt;
use futures_util::stream::StreamExt;
use serde::Deserialize;

use super::access::Peer;
use super::extract::Path;
use super::problem::{ApiError, ApiResult, Problem};
use crate::events::{SiteEvent, Subscription};
use crate::limits::{StreamRefusal, StreamSlot};
use crate::service::lookup;
use crate::state::AppState;

/// What a client may send: `{"subscribe": [object ids]}`; an empty list means everything.
#[derive(Debug, Deserialize)]
struct ClientMessage {
    subscribe: Vec<i64>,
}

/// When a refused client should try again: streams last minutes, so soon is pointless.
const STREAM_RETRY_AFTER_S: u32 = 30;

/// This resource's routes.
pub fn router() -> Router<AppState> {
    Router::new().route("/api/v1/sites/{site}/stream", routing::get(stream))
}

#[utoipa::path(operation_id = "stream_stream", get, path = "/api/v1/sites/{site}/stream", tag = "stream", params(("site" = i64, Path)),
    responses((status = 101, description = "WebSocket of JSON events, location and frame: the latest of each object and camera, at most at the server's stream rate"),
              (status = 400, description = "Not a WebSocket upgrade", body = Problem),
              (status = 404, description = "No such site", body = Problem),
              (status = 429, description = "This address has as many streams open as it may", body = Problem),
              (status = 503, description = "The server has as many streams open as it serves", body = Problem)))]
pub async fn stream(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    peer: Option<Extension<ConnectInfo<Peer>>>,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> ApiResult<Response> {
    lookup::existing_site(&state, site_id).await?;
    let upgrade = upgrade.map_err(|rejection| {
        ApiError::BadRequest(format!(
            "a WebSocket upgrade is needed: {}",
            rejection.body_text()
        ))
    })?;
    let address = peer.map_or(IpAddr::V4(Ipv4Addr::LOCALHOST), |p| p.0.0.remote.ip());
    let slot = state
        .guard
        .streams
        .acquire(address)
        .map_err(|refusal| match refusal {
            StreamRefusal::PerAddress => ApiError::TooManyRequests {
                detail: "this address has as many streams open as it may; close one".to_owned(),
                retry_after_s: STREAM_RETRY_AFTER_S,
            },
            StreamRefusal::Global => ApiError::Unavailable {
                detail: "the server has as many streams open as it serves; retry later".to_owned(),
                retry_after_s: STREAM_RETRY_AFTER_S,
            },
        })?;
    // Subscribed before the handshake is answered, so that a client sees every event published
    // once it is connected, however late its thread gets to run (the stream threads yield to
    // requests when the cores are busy).
    let events = state.tracker.events().subscribe(site_id);
    let threads = state.streams.clone();
    Ok(upgrade.on_upgrade(move |socket| async move {
        threads.run(serve_client(state, events, socket, slot)).await;
    }))
}

/// Resolves once the server is stopping (or its state is gone).
async fn stopped(shutdown: &mut tokio::sync::watch::Receiver<bool>) {
    let _ = shutdown.wait_for(|stopping| *stopping).await.is_ok();
}

/// The slot is held for the connection's life and given back when it ends.
async fn serve_client(
    state: AppState,
    mut events: Subscription,
    socket: WebSocket,
    _slot: StreamSlot,
) {
    state.metrics.stream_opened();
    let mut shutdown = state.shutdown.clone();
    let (mut sink, mut incoming) = socket.split();
    let mut filter = HashSet::new();
    loop {
        let changes = tokio::select! {
            () = stopped(&mut shutdown) => {
                let close = CloseFrame { code: close_code::AWAY, reason: "server shutting down".into() };
                let _ = tokio::time::timeout(std::time::Duration::from_secs(1), sink.send(Message::Close(Some(close)))).await;
                break;
            }
            changes = events.next(&filter) => match changes {
                Some(changes) => changes,
                None => break,
            },
            message = incoming.next() => match message {
                Some(Ok(Message::Text(text))) => {
                    if let Ok(ClientMessage { subscribe }) = serde_json::from_str(&text) {
                        filter = subscribe.into_iter().collect();
                    }
                    continue;
                }
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => continue,
            },
        };
        state
            .metrics
            .stream_flushed(changes.events.len() as u64, changes.skipped);
        // A client that stops reading blocks this send; shutdown must still end it. Whatever
        // is published meanwhile waits as latest states, not as a queue.
        tokio::select! {
            sent = send_all(&mut sink, &changes.events) => if sent.is_err() { break },
            () = stopped(&mut shutdown) => break,
        }
    }
    state.metrics.stream_closed();
}

/// One text message per event, written out with one flush.
async fn send_all(
    sink: &mut futures_util::stream::SplitSink<WebSocket, Message>,
    events: &[Arc<SiteEvent>],
) -> Result<(), axum::Error> {
    for event in events {
        sink.feed(Message::Text(Utf8Bytes::from(event.json.as_ref())))
            .await?;
    }
    sink.flush().await
}
