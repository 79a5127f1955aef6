//! Devices: physical readers whose antennas map onto a site's readers.

use std::collections::BTreeMap;

use chrono::{DateTime, Utc};
use sqlx::{Row, SqliteConnection};

use super::error::corrupt_json;
use super::{Store, StoreResult};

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

fn device_from_row(row: &sqlx::sqlite::SqliteRow) -> StoreResult<Device> {
    Ok(Device {
        id: row.try_get("id")?,
        site_id: row.try_get("site_id")?,
        name: row.try_get("name")?,
        kind: row.try_get("kind")?,
        host: row.try_get("host")?,
        port: row.try_get::<i64, _>("port")? as u16,
        antennas: serde_json::from_str(row.try_get("antennas_json")?)
            .map_err(corrupt_json("devices", "antennas_json"))?,
        enabled: row.try_get("enabled")?,
        mqtt_topic: row.try_get("mqtt_topic")?,
        created_at: row.try_get("created_at")?,
    })
}

/// Inserts a device on `conn` (the pool's, or an import's transaction).
pub(super) async fn insert_device(
    conn: &mut SqliteConnection,
    site_id: i64,
    device: &NewDevice,
) -> StoreResult<Device> {
    let row = sqlx::query(&format!(
        "INSERT INTO devices
                 (site_id, name, kind, host, port, antennas_json, enabled, mqtt_topic, created_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) RETURNING {DEVICE_COLUMNS}"
    ))
    .bind(site_id)
    .bind(&device.name)
    .bind(&device.kind)
    .bind(&device.host)
    .bind(i64::from(device.port))
    .bind(serde_json::to_string(&device.antennas).expect("a map of numbers to names serialises"))
    .bind(device.enabled)
    .bind(&device.mqtt_topic)
    .bind(Utc::now())
    .fetch_one(conn)
    .await?;
    device_from_row(&row)
}

impl Store {
    pub async fn create_device(&self, site_id: i64, device: &NewDevice) -> StoreResult<Device> {
        insert_device(&mut *self.pool.acquire().await?, site_id, device).await
    }

    /// Devices of one site, or of every site with `None`.
    pub async fn list_devices(&self, site_id: Option<i64>) -> StoreResult<Vec<Device>> {
        let rows = sqlx::query(&format!(
            "SELECT {DEVICE_COLUMNS} FROM devices WHERE ($1 IS NULL OR site_id = $1) ORDER BY id"
        ))
        .bind(site_id)
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(device_from_row).collect()
    }

    pub async fn device(&self, id: i64) -> StoreResult<Option<Device>> {
        let row = sqlx::query(&format!(
            "SELECT {DEVICE_COLUMNS} FROM devices WHERE id = $1"
        ))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(device_from_row).transpose()
    }

    pub async fn delete_device(&self, id: i64) -> StoreResult<bool> {
        let result = sqlx::query("DELETE FROM devices WHERE id = $1")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(result.rows_affected() > 0)
    }
}
