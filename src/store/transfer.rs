//! A site moved whole: the import in one transaction, and a consistent copy of the database.

use std::path::Path;
use std::str::FromStr;

use sqlx::sqlite::SqliteConnectOptions;
use sqlx::{ConnectOptions, Connection};

use super::{
    Database, Device, NewCamera, NewDevice, NewFingerprint, NewObject, NewReader, NewSite, Site,
    Store, StoreError, StoreResult, cameras, detectors, devices, fingerprints, floorplans, objects,
    readers, references, sites,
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

/// Writes a consistent copy of the SQLite database at `database` to `out` with `VACUUM INTO`,
/// which reads one snapshot while a live server goes on writing. `out` must not exist yet.
/// PostgreSQL has its own tool for this, `pg_dump`, which reads one snapshot too.
pub async fn backup(database: &Database, out: &Path) -> StoreResult<()> {
    let Database::Sqlite(database) = database else {
        return Err(StoreError::Unsupported(
            "tagsight backup copies SQLite files; back a PostgreSQL database up with pg_dump",
        ));
    };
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

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::super::test_backends::{backend_tests, new_site};
    use super::super::{CameraIntrinsics, StoreError, Window, WorldToCamera};
    use super::*;

    fn import(name: &str, cameras: &[&str]) -> SiteImport {
        SiteImport {
            site: new_site(name),
            readers: vec![NewReader {
                name: "r1".into(),
                x: 0.0,
                y: 0.0,
                z: 1.0,
            }],
            fingerprints: vec![NewFingerprint {
                x: 1.0,
                y: 1.0,
                z: 0.0,
                survey: "default".into(),
                rssi: BTreeMap::from([("r1".to_owned(), Some(-50.0))]),
                rssi_std: None,
                samples: None,
            }],
            objects: vec![NewObject {
                name: "guitar".into(),
                tags: vec!["E1".into()],
                width_m: 0.4,
                height_m: 1.0,
                window: Window {
                    width: 32,
                    height: 80,
                },
            }],
            cameras: cameras
                .iter()
                .map(|name| NewCamera {
                    name: (*name).into(),
                    width: 640,
                    height: 480,
                    intrinsics: CameraIntrinsics {
                        fx: 525.0,
                        fy: 525.0,
                        cx: 319.5,
                        cy: 239.5,
                        distortion: None,
                    },
                    world_to_camera: WorldToCamera {
                        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                        translation: [0.0, 0.0, 0.0],
                    },
                    depth_scale_m: 0.001,
                })
                .collect(),
            devices: vec![NewDevice {
                name: "dock".into(),
                kind: "impinj-iot".into(),
                host: Some("dock".into()),
                port: 5084,
                antennas: BTreeMap::from([(1, "r1".to_owned())]),
                enabled: false,
                mqtt_topic: Some(format!("readers/{name}/dock")),
            }],
            detectors: vec![ImportedDetector {
                object: 0,
                model_json: "{}".into(),
                summary_json: "{}".into(),
            }],
            references: vec![ImportedReference {
                object: 0,
                x: 1.5,
                y: 0.5,
            }],
            floorplan: Some(serde_json::json!({"type": "FeatureCollection", "features": []})),
        }
    }

    async fn an_import_lands_whole(store: &Store) {
        let imported = store.import_site(&import("hall", &["cam"])).await.unwrap();
        let site = imported.site.id;
        assert_eq!(imported.devices.len(), 1);
        assert_eq!(store.list_readers(site).await.unwrap().len(), 1);
        assert_eq!(store.list_fingerprints(site, None).await.unwrap().len(), 1);
        assert_eq!(store.list_cameras(site).await.unwrap().len(), 1);
        let objects = store.list_objects(site, None).await.unwrap();
        assert_eq!(objects[0].tags, ["E1"]);
        let object = objects[0].id;
        assert_eq!(
            store
                .latest_detector(object)
                .await
                .unwrap()
                .unwrap()
                .version,
            1
        );
        assert_eq!(store.list_reference_tags(site).await.unwrap()[0].x, 1.5);
        assert_eq!(
            imported.devices[0].mqtt_topic.as_deref(),
            Some("readers/hall/dock")
        );
        assert_eq!(
            store.floorplan(site).await.unwrap(),
            Some(serde_json::json!({"type": "FeatureCollection", "features": []}))
        );
    }

    /// A conflict late in the import (two cameras of one name) rolls back all that came
    /// before it, the site itself included.
    async fn a_failed_import_leaves_nothing(store: &Store) {
        let refused = store
            .import_site(&import("hall", &["cam", "cam"]))
            .await
            .unwrap_err();
        assert!(matches!(refused, StoreError::Conflict(_)), "{refused:?}");
        assert!(store.list_sites().await.unwrap().is_empty());
        assert!(store.list_devices(None).await.unwrap().is_empty());
        assert!(store.objects_named(None).await.unwrap().is_empty());
        store.import_site(&import("hall", &["cam"])).await.unwrap();
    }

    backend_tests!(an_import_lands_whole, a_failed_import_leaves_nothing);
}
