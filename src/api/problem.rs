//! The API's error type, written as RFC 9457 problem+json.

use axum::extract::multipart::{MultipartError, MultipartRejection};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::cluster::ClusterError;
use crate::geometry::GeometryError;
use crate::rfid::LocateError;
use crate::service::ServiceError;
use crate::store::{StoreError, UnknownText};
use crate::vision::codec::DecodeError;

/// What went wrong with a request, mapped to one HTTP status each.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    #[error("{0}")]
    BadRequest(String),
    /// No token, or one that is unknown or revoked: answered with `WWW-Authenticate: Bearer`.
    #[error("{detail}")]
    Unauthorized { detail: String, invalid_token: bool },
    /// A token whose role may not do this, or a foreign Origin or Host.
    #[error("{0}")]
    Forbidden(String),
    #[error("{0}")]
    NotFound(String),
    #[error("{0}")]
    Conflict(String),
    #[error("{0}")]
    PayloadTooLarge(String),
    #[error("{0}")]
    UnsupportedMediaType(String),
    /// Well-formed but invalid: names the field and says what to fix.
    #[error("{0}")]
    Unprocessable(String),
    #[error("{detail}")]
    TooManyRequests { detail: String, retry_after_s: u32 },
    #[error("{detail}")]
    Unavailable { detail: String, retry_after_s: u32 },
    /// A fault of ours. The cause is logged; the client only sees a generic title.
    #[error("internal error")]
    Internal(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// RFC 9457 problem details.
#[derive(Debug, Serialize, ToSchema)]
pub struct Problem {
    #[serde(rename = "type")]
    pub problem_type: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
}

impl ApiError {
    pub fn not_found(what: &str, id: impl std::fmt::Display) -> Self {
        Self::NotFound(format!("{what} {id} does not exist"))
    }

    pub fn invalid(message: impl Into<String>) -> Self {
        Self::Unprocessable(message.into())
    }

    pub fn internal(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Internal(Box::new(error))
    }

    pub fn status(&self) -> StatusCode {
        match self {
            Self::BadRequest(_) => StatusCode::BAD_REQUEST,
            Self::Unauthorized { .. } => StatusCode::UNAUTHORIZED,
            Self::Forbidden(_) => StatusCode::FORBIDDEN,
            Self::NotFound(_) => StatusCode::NOT_FOUND,
            Self::Conflict(_) => StatusCode::CONFLICT,
            Self::PayloadTooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            Self::UnsupportedMediaType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Self::Unprocessable(_) => StatusCode::UNPROCESSABLE_ENTITY,
            Self::TooManyRequests { .. } => StatusCode::TOO_MANY_REQUESTS,
            Self::Unavailable { .. } => StatusCode::SERVICE_UNAVAILABLE,
            Self::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(error: StoreError) -> Self {
        match error {
            StoreError::Conflict(message) => Self::Conflict(message.to_owned()),
            other => Self::internal(other),
        }
    }
}

impl From<ServiceError> for ApiError {
    fn from(error: ServiceError) -> Self {
        match error {
            ServiceError::NotFound(message) => Self::NotFound(message),
            ServiceError::Invalid(message) => Self::Unprocessable(message),
            ServiceError::Busy {
                detail,
                retry_after_s,
            } => Self::Unavailable {
                detail,
                retry_after_s,
            },
            ServiceError::Store(error) => error.into(),
            ServiceError::Decode(error) => error.into(),
            training @ ServiceError::Training(_) => Self::Unprocessable(training.to_string()),
            ServiceError::Internal(cause) => Self::Internal(cause),
            ServiceError::Cluster(error) => error.into(),
        }
    }
}

/// What the cluster could not carry: too large for NATS is the client's to fix; the rest is
/// the cluster being unreachable for now.
impl From<ClusterError> for ApiError {
    fn from(error: ClusterError) -> Self {
        match error {
            ClusterError::TooLarge(message) => Self::PayloadTooLarge(message),
            ClusterError::Store(error) => error.into(),
            ClusterError::Malformed(_) => Self::internal(error),
            other => {
                tracing::warn!(error = %other, "the cluster is unavailable");
                Self::Unavailable {
                    detail: format!("the cluster is unavailable: {other}; retry shortly"),
                    retry_after_s: 1,
                }
            }
        }
    }
}

/// An uploaded image that is not PNG or JPEG is the wrong media type; any other problem with
/// it (size, depth format, truncation) is an invalid upload.
impl From<DecodeError> for ApiError {
    fn from(error: DecodeError) -> Self {
        match error {
            DecodeError::UnsupportedFormat { .. } => Self::UnsupportedMediaType(error.to_string()),
            other => Self::invalid(other.to_string()),
        }
    }
}

/// The core's refusal to locate, in words the caller can act on.
impl From<LocateError> for ApiError {
    fn from(error: LocateError) -> Self {
        match error {
            LocateError::EmptySurvey => {
                Self::invalid("the site has no fingerprints yet: survey it first")
            }
            other => Self::invalid(format!("location unknown: {other}")),
        }
    }
}

/// A calibration the geometry layer refuses: the request's intrinsics or pose are invalid.
impl From<GeometryError> for ApiError {
    fn from(error: GeometryError) -> Self {
        Self::invalid(error.to_string())
    }
}

/// A request field naming a value the field does not take.
impl From<UnknownText> for ApiError {
    fn from(error: UnknownText) -> Self {
        Self::invalid(error.to_string())
    }
}

/// A blocking task that panicked or was cancelled.
impl From<tokio::task::JoinError> for ApiError {
    fn from(error: tokio::task::JoinError) -> Self {
        Self::internal(error)
    }
}

/// A body that is not multipart/form-data.
impl From<MultipartRejection> for ApiError {
    fn from(rejection: MultipartRejection) -> Self {
        Self::UnsupportedMediaType(format!(
            "send multipart/form-data: {}",
            rejection.body_text()
        ))
    }
}

/// A multipart body that breaks off or does not parse.
impl From<MultipartError> for ApiError {
    fn from(error: MultipartError) -> Self {
        Self::BadRequest(format!("malformed multipart body: {}", error.body_text()))
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        let detail = if let Self::Internal(cause) = &self {
            let mut chain = cause.to_string();
            let mut source = cause.source();
            while let Some(inner) = source {
                chain.push_str(": ");
                chain.push_str(&inner.to_string());
                source = inner.source();
            }
            tracing::error!(error = %chain, "request failed");
            "the server failed to handle the request; it has been logged".to_owned()
        } else {
            self.to_string()
        };
        let problem = Problem {
            problem_type: "about:blank".to_owned(),
            title: status.canonical_reason().unwrap_or("Error").to_owned(),
            status: status.as_u16(),
            detail,
        };
        let mut response = (status, axum::Json(problem)).into_response();
        response.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        match self {
            Self::Unavailable { retry_after_s, .. }
            | Self::TooManyRequests { retry_after_s, .. } => {
                response
                    .headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from(retry_after_s));
            }
            Self::Unauthorized { invalid_token, .. } => {
                // RFC 6750: a bad token is named as such; a missing one gets the bare challenge.
                let challenge = if invalid_token {
                    r#"Bearer error="invalid_token""#
                } else {
                    "Bearer"
                };
                response.headers_mut().insert(
                    header::WWW_AUTHENTICATE,
                    HeaderValue::from_static(challenge),
                );
            }
            _ => {}
        }
        response
    }
}

pub type ApiResult<T> = Result<T, ApiError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn internal_errors_hide_their_cause() {
        let error = ApiError::internal(std::io::Error::other("disk on fire"));
        let response = error.into_response();
        assert_eq!(response.status(), StatusCode::INTERNAL_SERVER_ERROR);
        let body = axum::body::to_bytes(response.into_body(), 1 << 16)
            .await
            .unwrap();
        let text = String::from_utf8(body.to_vec()).unwrap();
        assert!(!text.contains("disk on fire"), "{text}");
    }

    #[tokio::test]
    async fn unavailable_carries_retry_after() {
        let response = ApiError::Unavailable {
            detail: "busy".into(),
            retry_after_s: 2,
        }
        .into_response();
        assert_eq!(response.headers()[header::RETRY_AFTER], "2");
        assert_eq!(
            response.headers()[header::CONTENT_TYPE],
            "application/problem+json"
        );
    }
}
