//! Who may call what: the Host and Origin checks, bearer tokens against one table of routes and
//! roles, and the rate limits. Every request passes [`guard`] before its handler.
//!
//! Page files (HTML, JS, CSS, manifest) are open to anyone; /healthz too. Every other route
//! needs a token once the database holds one (see `state::Guard::auth_required`).

use std::net::{IpAddr, SocketAddr};
use std::time::{Duration, Instant};

use axum::extract::connect_info::Connected;
use axum::extract::{ConnectInfo, FromRequestParts, MatchedPath, RawPathParams, Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, Uri, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::serve::IncomingStream;
use tokio::net::TcpListener;
use tower_http::cors::{AllowOrigin, CorsLayer};

use super::problem::ApiError;
use crate::auth::{Role, token_hash};
use crate::ingest::network::is_loopback;
use crate::state::AppState;
use crate::store::StoredToken;

/// Both ends of a connection: the client's address for limits, ours for the Host check.
#[derive(Debug, Clone, Copy)]
pub struct Peer {
    pub remote: SocketAddr,
    pub local: Option<SocketAddr>,
}

impl Connected<IncomingStream<'_, TcpListener>> for Peer {
    fn connect_info(stream: IncomingStream<'_, TcpListener>) -> Self {
        Self {
            remote: *stream.remote_addr(),
            local: stream.io().local_addr().ok(),
        }
    }
}

/// Who may use a route.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Who {
    /// No token needed, ever.
    Anyone,
    /// Any valid token (admin always may).
    AnyToken,
    /// Tokens of these roles, and admin's.
    Roles(&'static [Role]),
}

/// One row of the table: a method (`*` for any) and a path as the router spells it.
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    pub method: &'static str,
    pub path: &'static str,
    pub who: Who,
    /// Accepts the token as `?access_token=` too: browsers cannot set headers on a
    /// WebSocket, and readers cannot always set them on a webhook.
    pub query_token: bool,
}

use Role::{Device, Installer, Metrics, Viewer};

/// Reads: the dashboard's and the survey page's view of a site.
const READ: Who = Who::Roles(&[Installer, Viewer]);
/// Setting a site up: sites, readers, survey, cameras, objects, detectors, devices.
const SETUP: Who = Who::Roles(&[Installer]);
/// Feeding a site: readings, webhooks and frames. A device token only for its own site.
const FEED: Who = Who::Roles(&[Installer, Device]);

const fn rule(method: &'static str, path: &'static str, who: Who) -> Rule {
    Rule {
        method,
        path,
        who,
        query_token: false,
    }
}

const fn with_query_token(rule: Rule) -> Rule {
    Rule {
        query_token: true,
        ..rule
    }
}

/// Every route and the roles that may use it; admin may use all of them. A route missing from
/// the table needs admin (the unit test below keeps the table complete).
pub const ROUTES: &[Rule] = &[
    rule("GET", "/healthz", Who::Anyone),
    rule("GET", "/metrics", Who::Roles(&[Metrics])),
    rule("GET", "/", Who::Anyone),
    rule("GET", "/survey", Who::Anyone),
    rule("GET", "/find", Who::Anyone),
    rule("POST", "/api/v1/sites", SETUP),
    rule("GET", "/api/v1/sites", READ),
    // A site's whole setup, out and in: an installer's tool (devices go without credentials).
    rule("POST", "/api/v1/sites/import", SETUP),
    rule("GET", "/api/v1/sites/{site}/export", SETUP),
    rule("GET", "/api/v1/sites/{site}", READ),
    rule("PATCH", "/api/v1/sites/{site}", SETUP),
    rule("DELETE", "/api/v1/sites/{site}", SETUP),
    rule("POST", "/api/v1/sites/{site}/tune", SETUP),
    rule("PUT", "/api/v1/sites/{site}/floorplan", SETUP),
    rule("GET", "/api/v1/sites/{site}/floorplan", READ),
    rule("POST", "/api/v1/sites/{site}/readers", SETUP),
    rule("GET", "/api/v1/sites/{site}/readers", READ),
    rule("DELETE", "/api/v1/sites/{site}/readers/{reader}", SETUP),
    rule("POST", "/api/v1/sites/{site}/fingerprints", SETUP),
    rule("GET", "/api/v1/sites/{site}/fingerprints", READ),
    rule("POST", "/api/v1/sites/{site}/fingerprints/import", SETUP),
    rule("GET", "/api/v1/sites/{site}/fingerprints/evaluation", READ),
    rule(
        "DELETE",
        "/api/v1/sites/{site}/fingerprints/{fingerprint}",
        SETUP,
    ),
    rule("POST", "/api/v1/sites/{site}/locate", READ),
    rule("POST", "/api/v1/sites/{site}/captures", SETUP),
    rule("GET", "/api/v1/sites/{site}/captures/{capture}", SETUP),
    rule("POST", "/api/v1/sites/{site}/readings", FEED),
    with_query_token(rule("POST", "/api/v1/sites/{site}/readings/impinj", FEED)),
    with_query_token(rule("POST", "/api/v1/devices/{device}/impinj", FEED)),
    rule("POST", "/api/v1/sites/{site}/cameras", SETUP),
    rule("GET", "/api/v1/sites/{site}/cameras", READ),
    rule("GET", "/api/v1/cameras/{camera}", READ),
    rule("DELETE", "/api/v1/cameras/{camera}", SETUP),
    rule("POST", "/api/v1/cameras/{camera}/frames", FEED),
    rule("GET", "/api/v1/cameras/{camera}/frames/latest", READ),
    rule("GET", "/api/v1/cameras/{camera}/frames/{frame}", READ),
    rule("GET", "/api/v1/cameras/{camera}/frames/{frame}/rgb", READ),
    rule("POST", "/api/v1/sites/{site}/devices", SETUP),
    rule("GET", "/api/v1/sites/{site}/devices", READ),
    rule("GET", "/api/v1/devices/{device}", READ),
    rule("DELETE", "/api/v1/devices/{device}", SETUP),
    rule("POST", "/api/v1/sites/{site}/objects", SETUP),
    rule("GET", "/api/v1/sites/{site}/objects", READ),
    // Every READ role sees every site, so a search by name spans them all.
    rule("GET", "/api/v1/objects", READ),
    rule("GET", "/api/v1/objects/{object}", READ),
    rule("DELETE", "/api/v1/objects/{object}", SETUP),
    rule("GET", "/api/v1/objects/{object}/location", READ),
    rule("PUT", "/api/v1/objects/{object}/reference", SETUP),
    rule("GET", "/api/v1/objects/{object}/reference", READ),
    rule("DELETE", "/api/v1/objects/{object}/reference", SETUP),
    rule("POST", "/api/v1/objects/{object}/samples", SETUP),
    rule("POST", "/api/v1/objects/{object}/detector/train", SETUP),
    rule("GET", "/api/v1/objects/{object}/detector", READ),
    rule(
        "POST",
        "/api/v1/cameras/{camera}/frames/{frame}/samples",
        SETUP,
    ),
    rule("GET", "/api/v1/objects/{object}/proposals", SETUP),
    rule(
        "DELETE",
        "/api/v1/objects/{object}/proposals/{proposal}",
        SETUP,
    ),
    rule(
        "GET",
        "/api/v1/objects/{object}/proposals/{proposal}/image",
        SETUP,
    ),
    rule(
        "POST",
        "/api/v1/objects/{object}/proposals/{proposal}/accept",
        SETUP,
    ),
    with_query_token(rule("GET", "/api/v1/sites/{site}/stream", READ)),
    // Unknown API paths answer 404, but only to a caller with a token: no route map for free.
    rule("*", "/api/{*rest}", Who::AnyToken),
];

/// The rule for a request; a path the table lacks for this method needs admin.
pub fn rule_for(method: &Method, path: &str) -> Rule {
    ROUTES
        .iter()
        .find(|r| r.path == path && (r.method == "*" || r.method == method.as_str()))
        .copied()
        .unwrap_or(Rule {
            method: "*",
            path: "",
            who: Who::Roles(&[]),
            query_token: false,
        })
}

/// Whether a token of `role` may use a route open to `who`.
pub fn allows(who: Who, role: Role) -> bool {
    match who {
        Who::Anyone | Who::AnyToken => true,
        Who::Roles(roles) => role == Role::Admin || roles.contains(&role),
    }
}

/// The CORS layer for the configured origins; none at all by default.
pub fn cors(origins: &[String]) -> Option<CorsLayer> {
    if origins.is_empty() {
        return None;
    }
    let origins: Vec<HeaderValue> = origins
        .iter()
        .filter_map(|o| HeaderValue::from_str(o.trim_end_matches('/')).ok())
        .collect();
    Some(
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(origins))
            .allow_methods([Method::GET, Method::POST, Method::PATCH, Method::DELETE])
            .allow_headers([header::AUTHORIZATION, header::CONTENT_TYPE, header::ACCEPT])
            .max_age(Duration::from_secs(600)),
    )
}

/// The URI with any `access_token` value masked, for logs.
pub fn redacted_uri(uri: &Uri) -> String {
    let Some(query) = uri.query() else {
        return uri.path().to_owned();
    };
    let masked: Vec<String> = query
        .split('&')
        .map(|pair| match pair.split_once('=') {
            Some(("access_token", _)) => "access_token=REDACTED".to_owned(),
            _ => pair.to_owned(),
        })
        .collect();
    format!("{}?{}", uri.path(), masked.join("&"))
}

/// The host part of a Host header or an origin's authority, lower case, without the port.
fn host_name(authority: &str) -> String {
    let authority = authority.trim().to_ascii_lowercase();
    if let Some(rest) = authority.strip_prefix('[') {
        // [v6]:port
        return rest.split(']').next().unwrap_or("").to_owned();
    }
    match authority.rsplit_once(':') {
        Some((host, port)) if port.chars().all(|c| c.is_ascii_digit()) => host.to_owned(),
        _ => authority,
    }
}

/// Loopback names are always this machine, whatever DNS says.
fn is_loopback_name(host: &str) -> bool {
    host == "localhost"
        || host.ends_with(".localhost")
        || host.parse::<IpAddr>().is_ok_and(is_loopback)
}

/// Whether the Host header names this server: a loopback name, the address the connection came
/// in on, or a configured name. Anything else is a page from another name that DNS pointed at
/// us (rebinding).
fn host_allowed(state: &AppState, host: &str, peer: Option<&Peer>) -> bool {
    let name = host_name(host);
    if is_loopback_name(&name) || state.guard.allowed_hosts.contains(&name) {
        return true;
    }
    let local = peer.and_then(|p| p.local).map(|a| a.ip());
    name.parse::<IpAddr>()
        .is_ok_and(|ip| Some(ip) == local || local.is_some_and(|l| is_mapped_same(l, ip)))
}

/// `::ffff:10.0.0.2` and `10.0.0.2` are the same address.
fn is_mapped_same(a: IpAddr, b: IpAddr) -> bool {
    let canonical = |ip: IpAddr| match ip {
        IpAddr::V6(v6) => v6.to_ipv4_mapped().map_or(IpAddr::V6(v6), IpAddr::V4),
        v4 => v4,
    };
    canonical(a) == canonical(b)
}

/// Whether a browser's Origin may drive this server: the page's own origin (same host and
/// port as the request's Host) or one on the CORS list.
fn origin_allowed(state: &AppState, origin: &str, host: Option<&str>) -> bool {
    let origin = origin.trim_end_matches('/');
    if state
        .guard
        .cors_origins
        .iter()
        .any(|o| o.trim_end_matches('/') == origin)
    {
        return true;
    }
    let authority = origin.split_once("://").map(|(_, rest)| rest);
    match (authority, host) {
        (Some(authority), Some(host)) => authority.eq_ignore_ascii_case(host.trim()),
        _ => false,
    }
}

fn is_websocket_upgrade(headers: &HeaderMap) -> bool {
    headers
        .get(header::UPGRADE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.eq_ignore_ascii_case("websocket"))
}

/// The bearer token of the request: the Authorization header, or `?access_token=` where the
/// route takes it.
fn presented_token(request: &Request, query_token: bool) -> Option<String> {
    if let Some(value) = request.headers().get(header::AUTHORIZATION) {
        let text = value.to_str().ok()?;
        let (scheme, token) = text.split_once(' ')?;
        return scheme
            .eq_ignore_ascii_case("bearer")
            .then(|| token.trim().to_owned());
    }
    if !query_token {
        return None;
    }
    request.uri().query()?.split('&').find_map(|pair| {
        let (key, value) = pair.split_once('=')?;
        (key == "access_token").then(|| value.to_owned())
    })
}

fn retry_after_s(wait: Duration) -> u32 {
    u32::try_from(wait.as_secs_f64().ceil() as u64)
        .unwrap_or(u32::MAX)
        .max(1)
}

/// The site a request acts on, from its `{site}` or `{camera}` path parameter; None when it
/// names neither, or a camera that does not exist.
async fn target_site(state: &AppState, params: &RawPathParams) -> Result<Option<i64>, ApiError> {
    for (key, value) in params {
        match key {
            "site" => return Ok(value.parse().ok()),
            "camera" => {
                let Ok(id) = value.parse::<i64>() else {
                    return Ok(None);
                };
                return Ok(state.store.camera(id).await?.map(|c| c.site_id));
            }
            _ => {}
        }
    }
    Ok(None)
}

/// Checks a token against the route: its role, and a device's site.
async fn authorize(
    state: &AppState,
    token: &StoredToken,
    who: Who,
    request: Request,
) -> Result<Request, ApiError> {
    if !allows(who, token.role) {
        return Err(ApiError::Forbidden(format!(
            "a {} token may not {} {}",
            token.role.as_str(),
            request.method(),
            request.uri().path()
        )));
    }
    if token.role != Device {
        return Ok(request);
    }
    let (mut parts, body) = request.into_parts();
    let params = RawPathParams::from_request_parts(&mut parts, state)
        .await
        .map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let site = target_site(state, &params).await?;
    if site.is_none() || site != token.site_id {
        return Err(ApiError::Forbidden(
            "a device token may only feed its own site".to_owned(),
        ));
    }
    Ok(Request::from_parts(parts, body))
}

/// The access layer: Host, Origin, address rate limit, token and role, token rate limit.
pub async fn guard(State(state): State<AppState>, request: Request, next: Next) -> Response {
    match check(&state, request).await {
        Ok(request) => next.run(request).await,
        Err(refusal) => refusal.into_response(),
    }
}

async fn check(state: &AppState, request: Request) -> Result<Request, ApiError> {
    let peer = request.extensions().get::<ConnectInfo<Peer>>().map(|c| c.0);
    let host = request
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .map(str::to_owned)
        .or_else(|| request.uri().authority().map(|a| a.to_string()));
    if let Some(host) = &host {
        if !host_allowed(state, host, peer.as_ref()) {
            return Err(ApiError::Forbidden(format!(
                "Host {host:?} is not a name of this server: add it with --allowed-host"
            )));
        }
    }
    let changes_state = !matches!(
        *request.method(),
        Method::GET | Method::HEAD | Method::OPTIONS
    );
    if changes_state || is_websocket_upgrade(request.headers()) {
        if let Some(origin) = request.headers().get(header::ORIGIN) {
            let origin = origin.to_str().unwrap_or("");
            if !origin_allowed(state, origin, host.as_deref()) {
                return Err(ApiError::Forbidden(format!(
                    "requests from pages of {origin:?} are not allowed: add it with --cors-origin"
                )));
            }
        }
    }
    if let Some(peer) = peer {
        state
            .guard
            .by_address
            .check(&peer.remote.ip(), Instant::now())
            .map_err(|wait| ApiError::TooManyRequests {
                detail: "too many requests from this address; slow down".to_owned(),
                retry_after_s: retry_after_s(wait),
            })?;
    }
    let Some(path) = request.extensions().get::<MatchedPath>() else {
        // Page files: the router's fallback serves them to anyone.
        return Ok(request);
    };
    let rule = rule_for(request.method(), path.as_str());
    if rule.who == Who::Anyone || !state.guard.auth_required(&state.store).await? {
        return Ok(request);
    }
    let Some(presented) = presented_token(&request, rule.query_token) else {
        return Err(ApiError::Unauthorized {
            detail: "this server needs a token: send Authorization: Bearer <token>".to_owned(),
            invalid_token: false,
        });
    };
    let Some(token) = state.store.active_token(&token_hash(&presented)).await? else {
        return Err(ApiError::Unauthorized {
            detail: "the token is unknown or revoked".to_owned(),
            invalid_token: true,
        });
    };
    let request = authorize(state, &token, rule.who, request).await?;
    state
        .guard
        .by_token
        .check(&token.id, Instant::now())
        .map_err(|wait| ApiError::TooManyRequests {
            detail: format!("too many requests with token {:?}; slow down", token.name),
            retry_after_s: retry_after_s(wait),
        })?;
    Ok(request)
}

/// Writes the table into the OpenAPI document: the bearer scheme, and on every operation that
/// needs a token its security requirement and the 401, 403 and 429 answers.
pub struct SecurityDocs;

impl utoipa::Modify for SecurityDocs {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement};
        use utoipa::openapi::{ContentBuilder, Ref, ResponseBuilder};
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            BEARER_SCHEME,
            utoipa::openapi::security::SecurityScheme::Http(
                HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build(),
            ),
        );
        let problem = |description: &str| {
            ResponseBuilder::new()
                .description(description)
                .content(
                    "application/problem+json",
                    ContentBuilder::new()
                        .schema(Some(Ref::from_schema_name("Problem")))
                        .build(),
                )
                .build()
        };
        for (path, item) in openapi.paths.paths.iter_mut() {
            for (method, operation) in [
                (Method::GET, &mut item.get),
                (Method::PUT, &mut item.put),
                (Method::POST, &mut item.post),
                (Method::PATCH, &mut item.patch),
                (Method::DELETE, &mut item.delete),
            ] {
                let Some(operation) = operation.as_mut() else {
                    continue;
                };
                let rule = rule_for(&method, path);
                if rule.who == Who::Anyone {
                    continue;
                }
                operation.security = Some(vec![SecurityRequirement::new(
                    BEARER_SCHEME,
                    Vec::<String>::new(),
                )]);
                let responses = &mut operation.responses.responses;
                for (status, description) in [
                    (
                        "401",
                        "No token, or an unknown or revoked one (once any token exists)",
                    ),
                    (
                        "403",
                        "The token's role may not do this, a device token for another site, or a foreign Origin or Host",
                    ),
                    (
                        "429",
                        "Too many requests from this address or token; retry after Retry-After seconds",
                    ),
                ] {
                    responses
                        .entry(status.to_owned())
                        .or_insert_with(|| problem(description).into());
                }
            }
        }
    }
}

/// The name of the bearer security scheme in the OpenAPI document.
const BEARER_SCHEME: &str = "bearer";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_documented_operation_has_a_rule() {
        use utoipa::OpenApi;
        let spec = super::super::openapi::ApiDoc::openapi();
        for (path, item) in &spec.paths.paths {
            for (method, operation) in [
                ("GET", &item.get),
                ("POST", &item.post),
                ("PATCH", &item.patch),
                ("DELETE", &item.delete),
                ("PUT", &item.put),
            ] {
                if operation.is_some() {
                    assert!(
                        ROUTES.iter().any(|r| r.path == path && r.method == method),
                        "{method} {path} is missing from access::ROUTES"
                    );
                }
            }
        }
    }

    #[test]
    fn roles_get_what_the_table_gives_and_admin_everything() {
        let post_sites = rule_for(&Method::POST, "/api/v1/sites").who;
        assert!(allows(post_sites, Role::Installer));
        assert!(allows(post_sites, Role::Admin));
        assert!(!allows(post_sites, Role::Viewer));
        assert!(!allows(post_sites, Role::Device));
        let metrics = rule_for(&Method::GET, "/metrics").who;
        assert!(allows(metrics, Role::Metrics) && allows(metrics, Role::Admin));
        assert!(!allows(metrics, Role::Viewer));
        let list = rule_for(&Method::GET, "/api/v1/sites").who;
        assert!(!allows(list, Role::Metrics), "metrics reads /metrics only");
        let unknown = rule_for(&Method::PUT, "/api/v1/sites").who;
        assert!(allows(unknown, Role::Admin) && !allows(unknown, Role::Installer));
    }

    #[test]
    fn host_names_lose_their_port_and_case() {
        assert_eq!(host_name("Example.LAN:8080"), "example.lan");
        assert_eq!(host_name("[::1]:8080"), "::1");
        assert_eq!(host_name("10.0.0.2"), "10.0.0.2");
        assert!(is_loopback_name("localhost") && is_loopback_name("127.0.0.9"));
        assert!(!is_loopback_name("localhost.evil.com"));
    }

    #[test]
    fn access_tokens_are_masked_in_logs() {
        let uri: Uri = "/api/v1/sites/1/stream?x=1&access_token=tsk_secret"
            .parse()
            .unwrap();
        let shown = redacted_uri(&uri);
        assert!(!shown.contains("tsk_secret"), "{shown}");
        assert!(shown.contains("x=1"));
    }
}
