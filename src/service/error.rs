//! The service layer's error: what went wrong with a use case, in terms the HTTP layer maps to a
//! status without knowing which use case failed.

use crate::cluster::ClusterError;
use crate::store::StoreError;
use crate::vision::VisionError;
use crate::vision::codec::DecodeError;

/// A failed use case.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// What the caller named does not exist; the message says which.
    #[error("{0}")]
    NotFound(String),
    /// Well-formed but refused; the message says what to fix.
    #[error("{0}")]
    Invalid(String),
    /// The worker queue is full: the caller should retry after `retry_after_s` seconds.
    #[error("{detail}")]
    Busy { detail: String, retry_after_s: u32 },
    #[error(transparent)]
    Store(#[from] StoreError),
    /// An uploaded image that cannot be used.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// Detector training refused its samples.
    #[error("training failed: {0}")]
    Training(#[from] TrainingError),
    /// A fault of ours (a task that panicked, stored data that does not parse).
    #[error("internal error")]
    Internal(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The cluster could not carry the request to the instance that runs its site.
    #[error(transparent)]
    Cluster(#[from] ClusterError),
}

/// Why training stopped: a stored sample that no longer decodes, or a training set the SVM
/// refuses.
#[derive(Debug, thiserror::Error)]
pub enum TrainingError {
    #[error(transparent)]
    Decode(#[from] DecodeError),
    #[error(transparent)]
    Vision(#[from] VisionError),
}

impl ServiceError {
    pub fn not_found(what: &str, id: impl std::fmt::Display) -> Self {
        Self::NotFound(format!("{what} {id} does not exist"))
    }

    pub fn invalid(message: impl Into<String>) -> Self {
        Self::Invalid(message.into())
    }

    pub fn internal(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Internal(Box::new(error))
    }
}

impl From<tokio::task::JoinError> for ServiceError {
    fn from(error: tokio::task::JoinError) -> Self {
        Self::internal(error)
    }
}

pub type ServiceResult<T> = Result<T, ServiceError>;
