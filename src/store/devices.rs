//! Devices: physical readers whose antennas map onto a site's readers.

use std::collections::BTreeMap;

use chrono::{DateTime, Utc};

use super::backend::{Tx, on_pool, on_tx};
use super::error::corrupt_json;
use super::{Store, StoreResult, time};

#[derive(Debug, Clone, PartialEq)]
pub struct Device {
    pub id: i64,
    pub site_id: i64,
    pub name: String,
    /// `llrp` or `impinj-iot`.
    pub kind: String,
    pub host: Option<String>,
    pub port: u16,
    /// Antenna id (as the reader numbers it) to reader name.
    pub antennas: BTreeMap<u16, String>,
    pub enabled: bool,
    /// For an `impinj-iot` device in MQTT mode: the topic its events are published on.
    pub mqtt_topic: Option<String>,
    pub created_at: DateTime<Utc>,
}

#[derive(Debug, Clone)]
pub struct NewDevice {
    pub name: String,
    pub kind: String,
    pub host: Option<String>,
    pub port: u16,
    pub antennas: BTreeMap<u16, String>,
    pub enabled: bool,
    pub mqtt_topic: Option<String>,
}

const DEVICE_COLUMNS: &str =
    "id, site_id, name, kind, host, port, antennas_json, enabled, mqtt_topic, created_at";

/// A device as stored, its antenna map still JSON.
#[derive(sqlx::FromRow)]
struct DeviceRow {
    id: i64,
    site_id: i64,
    name: String,
    kind: String,
    host: Option<String>,
    port: i64,
    antennas_json: String,
    enabled: bool,
    mqtt_topic: Option<String>,
    created_at: DateTime<Utc>,
}

impl TryFrom<DeviceRow> for Device {
    type Error = super::StoreError;

    fn try_from(row: DeviceRow) -> StoreResult<Self> {
        Ok(Device {
            id: row.id,
            site_id: row.site_id,
            name: row.name,
            kind: row.kind,
            host: row.host,
            port: row.port as u16,
            antennas: serde_json::from_str(&row.antennas_json)
                .map_err(corrupt_json("devices", "antennas_json"))?,
            enabled: row.enabled,
            mqtt_topic: row.mqtt_topic,
            created_at: row.created_at,
        })
    }
}

/// Inserts a device in `tx` (its own, or an import's).
pub(super) async fn insert_device(
    tx: &mut Tx,
    site_id: i64,
    device: &NewDevice,
) -> StoreResult<Device> {
    let sql = format!(
        "INSERT INTO devices
             (site_id, name, kind, host, port, antennas_json, enabled, mqtt_topic, created_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING {DEVICE_COLUMNS}"
    );
    let row = on_tx!(tx, |conn| sqlx::query_as::<_, DeviceRow>(&sql)
        .bind(site_id)
        .bind(&device.name)
        .bind(&device.kind)
        .bind(&device.host)
        .bind(i64::from(device.port))
        .bind(
            serde_json::to_string(&device.antennas).expect("a map of numbers to names serialises")
        )
        .bind(device.enabled)
        .bind(&device.mqtt_topic)
        .bind(time::now())
        .fetch_one(conn)
        .await?);
    row.try_into()
}

impl Store {
    pub async fn create_device(&self, site_id: i64, device: &NewDevice) -> StoreResult<Device> {
        let mut tx = self.pool.begin().await?;
        let device = insert_device(&mut tx, site_id, device).await?;
        tx.commit().await?;
        Ok(device)
    }

    /// Devices of one site, or of every site with `None`.
    pub async fn list_devices(&self, site_id: Option<i64>) -> StoreResult<Vec<Device>> {
        let sql = format!(
            "SELECT {DEVICE_COLUMNS} FROM devices WHERE ($1 IS NULL OR site_id = $1) ORDER BY id"
        );
        on_pool!(self, |pool| sqlx::query_as::<_, DeviceRow>(&sql)
            .bind(site_id)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(Device::try_from)
        .collect()
    }

    pub async fn device(&self, id: i64) -> StoreResult<Option<Device>> {
        let sql = format!("SELECT {DEVICE_COLUMNS} FROM devices WHERE id = $1");
        on_pool!(self, |pool| sqlx::query_as::<_, DeviceRow>(&sql)
            .bind(id)
            .fetch_optional(pool)
            .await?)
        .map(Device::try_from)
        .transpose()
    }

    pub async fn delete_device(&self, id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM devices WHERE id = $1"
        )
        .bind(id)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(deleted > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::StoreError;
    use super::super::test_backends::{backend_tests, new_site};
    use super::*;

    fn new_device(name: &str, enabled: bool, host: Option<&str>) -> NewDevice {
        NewDevice {
            name: name.into(),
            kind: if host.is_some() { "llrp" } else { "impinj-iot" }.into(),
            host: host.map(str::to_owned),
            port: u16::MAX,
            antennas: BTreeMap::from([(1, "r1".to_owned()), (4, "r4".to_owned())]),
            enabled,
            mqtt_topic: None,
        }
    }

    async fn devices_read_back_with_their_flags_and_antennas(store: &Store) {
        let home = store.create_site(&new_site("home")).await.unwrap().id;
        let shop = store.create_site(&new_site("shop")).await.unwrap().id;
        let on = store
            .create_device(home, &new_device("dock", true, Some("10.0.0.5")))
            .await
            .unwrap();
        let off = store
            .create_device(shop, &new_device("hook", false, None))
            .await
            .unwrap();
        assert!(on.enabled && !off.enabled);
        assert_eq!(off.host, None);
        assert_eq!(on.port, u16::MAX);
        assert_eq!(store.device(on.id).await.unwrap(), Some(on.clone()));
        assert_eq!(
            store.list_devices(None).await.unwrap(),
            [on.clone(), off.clone()]
        );
        assert_eq!(store.list_devices(Some(shop)).await.unwrap(), [off]);
        assert!(matches!(
            store
                .create_device(home, &new_device("dock", true, None))
                .await,
            Err(StoreError::Conflict(
                "a device with this name already exists in the site"
            ))
        ));
    }

    backend_tests!(devices_read_back_with_their_flags_and_antennas);
}
