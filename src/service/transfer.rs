//! A whole site read out for export, and a new site made from an import.

use super::{ServiceError, ServiceResult, lookup};
use crate::state::AppState;
use crate::store::{
    Device, Fingerprint, Object, Reader, ReferenceTag, Site, SiteImport, StoredCamera,
    StoredDetector,
};
use crate::vision::ObjectDetector;

/// Everything a site holds that an import can recreate.
#[derive(Debug, Clone)]
pub struct SiteSnapshot {
    pub site: Site,
    pub readers: Vec<Reader>,
    pub fingerprints: Vec<Fingerprint>,
    pub objects: Vec<Object>,
    pub cameras: Vec<StoredCamera>,
    pub devices: Vec<Device>,
    /// The newest detector of each object that has one, by the object's name.
    pub detectors: Vec<(String, StoredDetector)>,
    pub references: Vec<ReferenceTag>,
    pub floorplan: Option<serde_json::Value>,
}

pub async fn snapshot(state: &AppState, site_id: i64) -> ServiceResult<SiteSnapshot> {
    let site = lookup::existing_site(state, site_id).await?;
    let objects = state.store.list_objects(site_id, None).await?;
    let mut detectors = Vec::new();
    for object in &objects {
        if let Some(detector) = state.store.latest_detector(object.id).await? {
            detectors.push((object.name.clone(), detector));
        }
    }
    Ok(SiteSnapshot {
        readers: state.store.list_readers(site_id).await?,
        fingerprints: state.store.list_fingerprints(site_id, None).await?,
        cameras: state.store.list_cameras(site_id).await?,
        devices: state.store.list_devices(Some(site_id)).await?,
        references: state.store.list_reference_tags(site_id).await?,
        floorplan: state.store.floorplan(site_id).await?,
        site,
        objects,
        detectors,
    })
}

/// Creates the site in one transaction, then connects its enabled LLRP devices. Each detector
/// model must load, or nothing is imported.
pub async fn import(state: &AppState, import: &SiteImport) -> ServiceResult<Site> {
    for (index, detector) in import.detectors.iter().enumerate() {
        serde_json::from_str::<ObjectDetector>(&detector.model_json).map_err(|error| {
            ServiceError::invalid(format!(
                "detectors[{index}].model is not a detector model: {error}"
            ))
        })?;
    }
    let imported = state.store.import_site(import).await?;
    for device in &imported.devices {
        state.device_added(device);
    }
    Ok(imported.site)
}
