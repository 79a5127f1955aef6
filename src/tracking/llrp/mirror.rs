//! A device task's window onto the device registry, closed for good when the task is retired.

use std::sync::{Arc, Mutex};

use crate::ingest::llrp::session::{SessionState, SessionStatus};
use crate::tracking::devices::{ConnectionState, DeviceRegistry};
use crate::tracking::lock;

/// What a device's status says of any failed connection; the server log has the cause.
pub const DEVICE_ERROR: &str =
    "the reader cannot be reached, or does not answer as an LLRP reader: see the server log";

/// One device's window onto the registry, closed for good by `retire`.
pub(super) struct Mirror {
    pub(super) registry: Arc<DeviceRegistry>,
    pub(super) device_id: i64,
    pub(super) live: Mutex<bool>,
}

impl Mirror {
    pub(super) fn write(&self, change: impl FnOnce(&DeviceRegistry, i64)) {
        let live = lock(&self.live);
        if *live {
            change(&self.registry, self.device_id);
        }
    }

    pub(super) fn retire(&self) {
        *lock(&self.live) = false;
    }

    pub(super) fn session_state(&self, status: &SessionStatus) {
        let state = match status.state {
            SessionState::Connecting => ConnectionState::Connecting,
            SessionState::Connected => ConnectionState::Connected,
            SessionState::Error => ConnectionState::Error,
            SessionState::Stopped => return,
        };
        // The cause goes to the log only: told to the client, "refused" against "timed out"
        // would let anyone who may create devices scan ports through the server.
        let error = if state == ConnectionState::Error {
            if let Some(cause) = &status.last_error {
                tracing::warn!(device = self.device_id, error = %cause, "LLRP connection failed");
            }
            Some(DEVICE_ERROR.to_owned())
        } else {
            None
        };
        self.write(|registry, id| registry.set_state(id, state, error));
    }
}
