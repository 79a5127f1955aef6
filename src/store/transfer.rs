//! A site moved whole: the import in one transaction, and a consistent copy of the database.

use std::path::Path;
use std::str::FromStr;

use sqlx::sqlite::SqliteConnectOptions;
use sqlx::{ConnectOptions, Connection};

use super::{
    Device, NewCamera, NewDevice, NewFingerprint, NewObject, NewReader, NewSite, Site, Store,
    StoreResult, cameras, detectors, devices, fingerprints, floorplans, objects, readers,
    references, sites,
};

/// A trained detector to import, for the object at `object` in `SiteImport::objects`.
#[derive(Debug, Clone)]
pub struct ImportedDetector {
    pub object: usize,
    pub model_json: String,
    pub summary_json: String,
}

/// Everything a new site is made of, validated by the caller.
#[derive(Debug, Clone)]
pub struct SiteImport {
    pub site: NewSite,
    pub readers: Vec<NewReader>,
    pub fingerprints: Vec<NewFingerprint>,
    pub objects: Vec<NewObject>,
    pub cameras: Vec<NewCamera>,
    pub devices: Vec<NewDevice>,
    pub detectors: Vec<ImportedDetector>,
    pub references: Vec<ImportedReference>,
    /// The site's floor plan, as validated GeoJSON.
    pub floorplan: Option<serde_json::Value>,
}

/// A reference-tag mark to import, for the object at `object` in `SiteImport::objects`.
#[derive(Debug, Clone)]
pub struct ImportedReference {
    pub object: usize,
    pub x: f64,
    pub y: f64,
}

/// The new site and its devices, which the caller starts.
#[derive(Debug, Clone)]
pub struct ImportedSite {
    pub site: Site,
    pub devices: Vec<Device>,
}

impl Store {
    /// Creates the site and everything in it in one transaction: all of it lands, or none.
    pub async fn import_site(&self, import: &SiteImport) -> StoreResult<ImportedSite> {
        let mut tx = self.pool.begin().await?;
        let site = sites::insert_site(&mut tx, &import.site).await?;
        for reader in &import.readers {
            readers::insert_reader(&mut tx, site.id, reader).await?;
        }
        fingerprints::insert_all(&mut tx, site.id, &import.fingerprints).await?;
        let mut object_ids = Vec::with_capacity(import.objects.len());
        for object in &import.objects {
            object_ids.push(objects::insert_object(&mut tx, site.id, object).await?.id);
        }
        for camera in &import.cameras {
            cameras::insert_camera(&mut tx, site.id, camera).await?;
        }
        let mut created = Vec::with_capacity(import.devices.len());
        for device in &import.devices {
            created.push(devices::insert_device(&mut tx, site.id, device).await?);
        }
        for detector in &import.detectors {
            detectors::insert_detector(
                &mut tx,
                object_ids[detector.object],
                &detector.model_json,
                &detector.summary_json,
            )
            .await?;
        }
        for reference in &import.references {
            references::upsert_reference_tag(
                &mut tx,
                object_ids[reference.object],
                reference.x,
                reference.y,
            )
            .await?;
        }
        if let Some(plan) = &import.floorplan {
            floorplans::upsert_floorplan(&mut tx, site.id, plan).await?;
        }
        tx.commit().await?;
        Ok(ImportedSite {
            site,
            devices: created,
        })
    }
}

/// Writes a consistent copy of the database at `database` to `out` with `VACUUM INTO`, which
/// reads one snapshot while a live server goes on writing. `out` must not exist yet.
pub async fn backup(database: &Path, out: &Path) -> StoreResult<()> {
    let options = SqliteConnectOptions::from_str(&format!("sqlite://{}", database.display()))?
        .create_if_missing(false)
        .busy_timeout(std::time::Duration::from_secs(5));
    let mut conn = options.connect().await?;
    sqlx::query("VACUUM INTO $1")
        .bind(out.to_string_lossy().into_owned())
        .execute(&mut conn)
        .await?;
    conn.close().await?;
    Ok(())
}
