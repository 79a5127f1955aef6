//! Device rules that need more than the request (the address allow-list and the cap), and a
//! device's status wherever its session runs.

use std::net::IpAddr;

use chrono::Utc;

use super::{ServiceError, ServiceResult};
use crate::state::AppState;
use crate::store::Device;
use crate::tracking::devices::DeviceStatus;

/// Most devices over all sites: each LLRP device holds a connection and a task, so the count
/// is bounded like any other resource a client can make the server hold.
pub const MAX_DEVICES: usize = 64;

/// Refuses a device past the cap.
pub async fn check_capacity(state: &AppState) -> ServiceResult<()> {
    if state.store.list_devices(None).await?.len() >= MAX_DEVICES {
        return Err(ServiceError::invalid(format!(
            "there are already {MAX_DEVICES} devices, the most tagsight keeps: delete one first"
        )));
    }
    Ok(())
}

/// Refuses an LLRP host outside the allowed device networks. A name must resolve, and only to
/// allowed addresses; the session checks again on every connect, since DNS answers change.
pub async fn check_llrp_host(state: &AppState, host: &str, port: u16) -> ServiceResult<()> {
    let networks = &state.guard.device_networks;
    let outside = || {
        ServiceError::invalid(format!(
            "host: {host:?} is outside the allowed device networks ({networks}); \
             allow its range with --device-network"
        ))
    };
    let addresses: Vec<IpAddr> = match host.parse::<IpAddr>() {
        Ok(address) => vec![address],
        Err(_) => tokio::net::lookup_host((host, port))
            .await
            .map_err(|_| ServiceError::invalid(format!("host: {host:?} does not resolve")))?
            .map(|a| a.ip())
            .collect(),
    };
    if addresses.is_empty() || !addresses.iter().all(|&a| networks.allows(a)) {
        return Err(outside());
    }
    Ok(())
}

/// The device's status as this instance knows it, or, for an LLRP device whose site another
/// instance of a cluster runs, as that owner shares it: only the owner holds the session.
pub async fn status(state: &AppState, device: &Device) -> DeviceStatus {
    let pushes = device.kind == "impinj-iot";
    let here = state.devices.status(
        device.id,
        device.enabled,
        pushes,
        Utc::now().timestamp_millis(),
    );
    match &state.cluster {
        Some(cluster) if !pushes && device.enabled && !cluster.owns(device.site_id) => cluster
            .shared_device_status(device.id)
            .await
            .unwrap_or(here),
        _ => here,
    }
}
