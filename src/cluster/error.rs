//! The cluster layer's one error type.

use crate::store::StoreError;

type Cause = Box<dyn std::error::Error + Send + Sync>;

#[derive(Debug, thiserror::Error)]
pub enum ClusterError {
    /// `--nats-url` is not a NATS URL.
    #[error("{0:?} is not a NATS URL: nats://host[:port] or tls://host[:port]")]
    BadUrl(String),
    /// The server could not be reached, or JetStream refused a request: the cluster is
    /// unavailable for now.
    #[error("NATS {what}")]
    Nats {
        what: &'static str,
        #[source]
        cause: Cause,
    },
    /// A message on a cluster subject that tagsight did not write.
    #[error("a cluster message is malformed: {0}")]
    Malformed(String),
    /// More than the NATS server takes in one message.
    #[error("{0}")]
    TooLarge(String),
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl ClusterError {
    pub fn nats(what: &'static str, cause: impl Into<Cause>) -> Self {
        Self::Nats {
            what,
            cause: cause.into(),
        }
    }
}
