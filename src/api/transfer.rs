//! GET /api/v1/sites/{site}/export and POST /api/v1/sites/import: a whole site as one JSON
//! document, to keep a copy of a site or move it to another server.

use std::collections::{BTreeMap, BTreeSet};

use axum::Router;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::StatusCode;
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::extract::{Json, Path};
use super::floorplans::FloorPlanDocument;
use super::problem::{ApiError, ApiResult, Problem};
use super::rules;
use super::validate;
use crate::geometry::floorplan;
use crate::rfid::{LocateMethod, Weighting};
use crate::service::transfer::{self, SiteSnapshot};
use crate::state::AppState;
use crate::store::{
    CameraIntrinsics, ImportedDetector, ImportedReference, MissingMode, NewCamera, NewDevice,
    NewFingerprint, NewObject, NewReader, NewSite, Site, SiteImport, WorldToCamera,
};

/// What the document's `format` says.
pub const FORMAT: &str = "tagsight-site";
/// The version of the document this server writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// A site of 20k fingerprints x 520 readers with a few trained detectors stays below this.
const IMPORT_BODY_LIMIT: usize = 128 * 1024 * 1024;
/// Device kinds, as `api::devices` takes them.
const DEVICE_KINDS: &[&str] = &["llrp", "impinj-iot"];

/// A site's settings as exported.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SiteSettings {
    #[schema(value_type = validate::Name)]
    pub name: String,
    #[schema(minimum = 0.1, maximum = 10000.0)]
    pub width_m: f64,
    #[schema(minimum = 0.1, maximum = 10000.0)]
    pub length_m: f64,
    #[schema(minimum = -120.0, maximum = 0.0)]
    pub default_rssi_dbm: f64,
    #[schema(minimum = 1, maximum = 100)]
    #[serde(deserialize_with = "validate::whole")]
    pub k: i64,
    pub weighting: Weighting,
    pub missing: MissingMode,
    #[schema(minimum = 1, maximum = 600000)]
    #[serde(deserialize_with = "validate::whole")]
    pub window_ms: i64,
    #[schema(minimum = 0.01, maximum = 10000.0)]
    pub delta_m: Option<f64>,
    /// Absent in documents exported before sites had a method: `wknn`. Not nullable: absent
    /// is the way to say "the default".
    #[serde(default)]
    pub method: LocateMethod,
    #[schema(minimum = 0.5, maximum = 30.0)]
    #[serde(default)]
    pub change_db: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReaderDocument {
    #[schema(value_type = validate::Name)]
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FingerprintDocument {
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub x: f64,
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub y: f64,
    pub z: f64,
    #[schema(value_type = validate::Name)]
    pub survey: String,
    /// Mean RSSI in dBm per reader name; null = not heard.
    #[schema(schema_with = validate::rssi_map)]
    pub rssi: BTreeMap<String, Option<f64>>,
    #[schema(schema_with = validate::rssi_std_map)]
    pub rssi_std: Option<BTreeMap<String, Option<f64>>>,
    #[schema(minimum = 0, maximum = 4294967295_i64)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub samples: Option<i64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WindowDocument {
    #[schema(minimum = 16, maximum = 512, multiple_of = 8)]
    #[serde(deserialize_with = "validate::whole")]
    pub width: u32,
    #[schema(minimum = 16, maximum = 512, multiple_of = 8)]
    #[serde(deserialize_with = "validate::whole")]
    pub height: u32,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectDocument {
    #[schema(value_type = validate::Name)]
    pub name: String,
    /// EPCs, hex.
    #[schema(schema_with = validate::epc_list)]
    pub tags: Vec<String>,
    #[schema(minimum = 0.01, maximum = 100.0)]
    pub width_m: f64,
    #[schema(minimum = 0.01, maximum = 100.0)]
    pub height_m: f64,
    pub window: WindowDocument,
    /// Where the object is fixed, if it is a reference tag.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceDocument>,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceDocument {
    pub x: f64,
    pub y: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraDocument {
    #[schema(value_type = validate::Name)]
    pub name: String,
    #[schema(minimum = 16, maximum = 4096)]
    #[serde(deserialize_with = "validate::whole")]
    pub width: u32,
    #[schema(minimum = 16, maximum = 4096)]
    #[serde(deserialize_with = "validate::whole")]
    pub height: u32,
    pub intrinsics: CameraIntrinsics,
    pub world_to_camera: WorldToCamera,
    #[schema(minimum = 0.000001, maximum = 1.0)]
    pub depth_scale_m: f64,
}

/// A device as exported: what it is and where, never a credential.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DeviceDocument {
    #[schema(value_type = validate::Name)]
    pub name: String,
    #[schema(pattern = "^(llrp|impinj-iot)$")]
    pub kind: String,
    #[schema(value_type = Option<validate::Name>)]
    pub host: Option<String>,
    #[schema(minimum = 1, maximum = 65535)]
    #[serde(deserialize_with = "validate::whole")]
    pub port: u16,
    /// Antenna id -> reader name.
    #[schema(value_type = BTreeMap<String, String>)]
    pub antennas: BTreeMap<String, String>,
    pub enabled: bool,
    /// The MQTT topic of an `impinj-iot` device in MQTT mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_length = 1, max_length = 256, pattern = "^[^+#]+$")]
    pub mqtt_topic: Option<String>,
}

/// An object's newest trained detector: the model as the detector service stores it.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DetectorDocument {
    /// The name of the object in `objects` it detects.
    pub object: String,
    #[schema(value_type = Object)]
    pub model: serde_json::Value,
    #[schema(value_type = Object)]
    pub summary: serde_json::Value,
}

/// One site and everything in it. Training images are not included: the trained detectors are.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SiteDocument {
    /// Always `tagsight-site`.
    #[schema(pattern = "^tagsight-site$")]
    pub format: String,
    #[schema(minimum = 1, maximum = 1)]
    #[serde(deserialize_with = "validate::whole")]
    pub version: u32,
    pub site: SiteSettings,
    #[serde(default)]
    pub readers: Vec<ReaderDocument>,
    #[serde(default)]
    pub fingerprints: Vec<FingerprintDocument>,
    #[serde(default)]
    pub objects: Vec<ObjectDocument>,
    #[serde(default)]
    pub cameras: Vec<CameraDocument>,
    #[serde(default)]
    pub devices: Vec<DeviceDocument>,
    #[serde(default)]
    pub detectors: Vec<DetectorDocument>,
    /// The site's floor plan (walls, zones, landmarks), when it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<FloorPlanDocument>)]
    pub floorplan: Option<serde_json::Value>,
}

/// The site an import made.
#[derive(Debug, Serialize, ToSchema)]
pub struct ImportedView {
    pub id: i64,
    pub name: String,
    pub readers: usize,
    pub fingerprints: usize,
    pub objects: usize,
    pub cameras: usize,
    pub devices: usize,
    pub detectors: usize,
}

fn document(snapshot: SiteSnapshot) -> ApiResult<SiteDocument> {
    let SiteSnapshot {
        site,
        readers,
        fingerprints,
        objects,
        cameras,
        devices,
        detectors,
        references,
        floorplan,
    } = snapshot;
    let json = |text: &str| serde_json::from_str(text).map_err(ApiError::internal);
    Ok(SiteDocument {
        format: FORMAT.to_owned(),
        version: FORMAT_VERSION,
        site: SiteSettings {
            name: site.name,
            width_m: site.width_m,
            length_m: site.length_m,
            default_rssi_dbm: site.default_rssi_dbm,
            k: site.k,
            weighting: site.weighting,
            missing: site.missing,
            window_ms: site.window_ms,
            delta_m: site.delta_m,
            method: site.method,
            change_db: site.change_db,
        },
        readers: readers
            .into_iter()
            .map(|r| ReaderDocument {
                name: r.name,
                x: r.x,
                y: r.y,
                z: r.z,
            })
            .collect(),
        fingerprints: fingerprints
            .into_iter()
            .map(|f| FingerprintDocument {
                x: f.x,
                y: f.y,
                z: f.z,
                survey: f.survey,
                rssi: f.rssi,
                rssi_std: f.rssi_std,
                samples: f.samples,
            })
            .collect(),
        objects: objects
            .into_iter()
            .map(|o| ObjectDocument {
                name: o.name,
                tags: o.tags,
                width_m: o.width_m,
                height_m: o.height_m,
                window: WindowDocument {
                    width: o.window.width,
                    height: o.window.height,
                },
                reference: references
                    .iter()
                    .find(|r| r.object_id == o.id)
                    .map(|r| ReferenceDocument { x: r.x, y: r.y }),
            })
            .collect(),
        cameras: cameras
            .into_iter()
            .map(|c| CameraDocument {
                name: c.name,
                width: c.width,
                height: c.height,
                intrinsics: c.intrinsics,
                world_to_camera: c.world_to_camera,
                depth_scale_m: c.depth_scale_m,
            })
            .collect(),
        devices: devices
            .into_iter()
            .map(|d| DeviceDocument {
                name: d.name,
                kind: d.kind,
                host: d.host,
                port: d.port,
                antennas: d
                    .antennas
                    .into_iter()
                    .map(|(antenna, reader)| (antenna.to_string(), reader))
                    .collect(),
                enabled: d.enabled,
                mqtt_topic: d.mqtt_topic,
            })
            .collect(),
        detectors: detectors
            .into_iter()
            .map(|(object, stored)| {
                Ok(DetectorDocument {
                    object,
                    model: json(&stored.model_json)?,
                    summary: json(&stored.summary_json)?,
                })
            })
            .collect::<ApiResult<_>>()?,
        floorplan,
    })
}

/// Refuses a name already used by an earlier item of the same list.
fn unique(seen: &mut BTreeSet<String>, field: &str, name: String) -> ApiResult<String> {
    if seen.insert(name.clone()) {
        Ok(name)
    } else {
        Err(ApiError::invalid(format!(
            "{field}: {name:?} is listed twice"
        )))
    }
}

fn check_site(settings: SiteSettings) -> ApiResult<NewSite> {
    let site = Site {
        id: 0,
        name: validate::name("site.name", &settings.name)?,
        width_m: settings.width_m,
        length_m: settings.length_m,
        default_rssi_dbm: settings.default_rssi_dbm,
        k: settings.k,
        weighting: settings.weighting,
        missing: settings.missing,
        window_ms: settings.window_ms,
        delta_m: settings.delta_m,
        method: settings.method,
        change_db: settings.change_db,
        // The document carries the fill it was exported with.
        fill_from_survey: false,
        created_at: chrono::Utc::now(),
    };
    rules::check_site(&site).map_err(|e| ApiError::invalid(format!("site.{e}")))?;
    Ok(NewSite {
        name: site.name,
        width_m: site.width_m,
        length_m: site.length_m,
        default_rssi_dbm: site.default_rssi_dbm,
        k: site.k,
        weighting: site.weighting,
        missing: site.missing,
        window_ms: site.window_ms,
        delta_m: site.delta_m,
        method: site.method,
        change_db: site.change_db,
        fill_from_survey: site.fill_from_survey,
    })
}

fn check_fingerprint(
    site: &NewSite,
    readers: &BTreeSet<String>,
    input: FingerprintDocument,
    at: &str,
) -> ApiResult<NewFingerprint> {
    rules::check_fingerprint_values(
        at,
        &input.rssi,
        input.rssi_std.as_ref(),
        input.samples,
        |reader| {
            (!readers.contains(reader)).then(|| format!("reader {reader:?} is not in readers"))
        },
    )?;
    Ok(NewFingerprint {
        x: rules::on_site(&format!("{at}x"), input.x, site.width_m)?,
        y: rules::on_site(&format!("{at}y"), input.y, site.length_m)?,
        z: validate::finite(&format!("{at}z"), input.z)?,
        survey: validate::name(&format!("{at}survey"), &input.survey)?,
        rssi: input.rssi,
        rssi_std: input.rssi_std,
        samples: input.samples,
    })
}

fn check_device(
    readers: &BTreeSet<String>,
    input: DeviceDocument,
    at: &str,
) -> ApiResult<NewDevice> {
    let kind = validate::one_of(&format!("{at}kind"), &input.kind, DEVICE_KINDS)?.to_owned();
    let host = input
        .host
        .as_deref()
        .map(|h| validate::name(&format!("{at}host"), h))
        .transpose()?;
    if kind == "llrp" && host.is_none() {
        return Err(ApiError::invalid(format!(
            "{at}host is required for an llrp device"
        )));
    }
    if input.port == 0 {
        return Err(ApiError::invalid(format!("{at}port must be 1 to 65535")));
    }
    if input.antennas.is_empty() {
        return Err(ApiError::invalid(format!(
            "{at}antennas must map at least one antenna id to a reader name"
        )));
    }
    let mut antennas = BTreeMap::new();
    for (id, reader) in input.antennas {
        let antenna: u16 = id.parse().ok().filter(|&a| a >= 1).ok_or_else(|| {
            ApiError::invalid(format!(
                "{at}antennas: {id:?} is not an antenna id (1 to 65535)"
            ))
        })?;
        if !readers.contains(&reader) {
            return Err(ApiError::invalid(format!(
                "{at}antennas.{id}: reader {reader:?} is not in readers"
            )));
        }
        antennas.insert(antenna, reader);
    }
    let mqtt_topic = input
        .mqtt_topic
        .as_deref()
        .map(|topic| validate::mqtt_topic(&format!("{at}mqtt_topic"), topic))
        .transpose()?;
    if mqtt_topic.is_some() && kind != "impinj-iot" {
        return Err(ApiError::invalid(format!(
            "{at}mqtt_topic is for impinj-iot devices"
        )));
    }
    Ok(NewDevice {
        name: validate::name(&format!("{at}name"), &input.name)?,
        kind,
        host,
        port: input.port,
        antennas,
        enabled: input.enabled,
        mqtt_topic,
    })
}

/// Checks the whole document as the resources' own handlers would, naming each field by its
/// path in the document.
fn check_document(doc: SiteDocument) -> ApiResult<SiteImport> {
    if doc.format != FORMAT {
        return Err(ApiError::invalid(format!(
            "format must be {FORMAT:?}, got {:?}",
            doc.format
        )));
    }
    if doc.version != FORMAT_VERSION {
        return Err(ApiError::invalid(format!(
            "version {} is not one this server reads ({FORMAT_VERSION})",
            doc.version
        )));
    }
    let site = check_site(doc.site)?;
    let mut names = BTreeSet::new();
    let readers = doc
        .readers
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let at = format!("readers[{i}].");
            Ok(NewReader {
                name: unique(
                    &mut names,
                    &format!("{at}name"),
                    validate::name(&format!("{at}name"), &r.name)?,
                )?,
                x: validate::finite(&format!("{at}x"), r.x)?,
                y: validate::finite(&format!("{at}y"), r.y)?,
                z: validate::finite(&format!("{at}z"), r.z)?,
            })
        })
        .collect::<ApiResult<Vec<_>>>()?;
    let reader_names = names;
    let fingerprints = doc
        .fingerprints
        .into_iter()
        .enumerate()
        .map(|(i, f)| check_fingerprint(&site, &reader_names, f, &format!("fingerprints[{i}].")))
        .collect::<ApiResult<Vec<_>>>()?;
    let (mut names, mut epcs) = (BTreeSet::new(), BTreeSet::new());
    let mut references = Vec::new();
    let objects = doc
        .objects
        .into_iter()
        .enumerate()
        .map(|(i, o)| {
            let at = format!("objects[{i}].");
            if o.tags.is_empty() {
                return Err(ApiError::invalid(format!(
                    "{at}tags must name at least one EPC"
                )));
            }
            let tags = o
                .tags
                .iter()
                .enumerate()
                .map(|(j, epc)| {
                    let field = format!("{at}tags[{j}]");
                    unique(&mut epcs, &field, validate::epc(&field, epc)?)
                })
                .collect::<ApiResult<Vec<_>>>()?;
            if let Some(reference) = &o.reference {
                references.push(ImportedReference {
                    object: i,
                    x: rules::on_site(&format!("{at}reference.x"), reference.x, site.width_m)?,
                    y: rules::on_site(&format!("{at}reference.y"), reference.y, site.length_m)?,
                });
            }
            Ok(NewObject {
                name: unique(
                    &mut names,
                    &format!("{at}name"),
                    validate::name(&format!("{at}name"), &o.name)?,
                )?,
                tags,
                width_m: rules::object_side(&format!("{at}width_m"), o.width_m)?,
                height_m: rules::object_side(&format!("{at}height_m"), o.height_m)?,
                window: rules::window(o.window.width, o.window.height, &at)?,
            })
        })
        .collect::<ApiResult<Vec<_>>>()?;
    let mut names = BTreeSet::new();
    let cameras = doc
        .cameras
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            let at = format!("cameras[{i}].");
            let camera = NewCamera {
                name: unique(
                    &mut names,
                    &format!("{at}name"),
                    validate::name(&format!("{at}name"), &c.name)?,
                )?,
                width: rules::image_side(&format!("{at}width"), c.width)?,
                height: rules::image_side(&format!("{at}height"), c.height)?,
                intrinsics: c.intrinsics,
                world_to_camera: c.world_to_camera,
                depth_scale_m: rules::depth_scale(&format!("{at}depth_scale_m"), c.depth_scale_m)?,
            };
            camera
                .model()
                .map_err(|e| ApiError::invalid(format!("cameras[{i}]: {e}")))?;
            Ok(camera)
        })
        .collect::<ApiResult<Vec<_>>>()?;
    let mut names = BTreeSet::new();
    let devices = doc
        .devices
        .into_iter()
        .enumerate()
        .map(|(i, d)| {
            let at = format!("devices[{i}].");
            let device = check_device(&reader_names, d, &at)?;
            unique(&mut names, &format!("{at}name"), device.name.clone())?;
            Ok(device)
        })
        .collect::<ApiResult<Vec<_>>>()?;
    let mut trained = BTreeSet::new();
    let detectors = doc
        .detectors
        .into_iter()
        .enumerate()
        .map(|(i, d)| {
            let at = format!("detectors[{i}].object");
            let object = objects
                .iter()
                .position(|o| o.name == d.object)
                .ok_or_else(|| {
                    ApiError::invalid(format!("{at}: {:?} is not in objects", d.object))
                })?;
            unique(&mut trained, &at, d.object)?;
            Ok(ImportedDetector {
                object,
                model_json: d.model.to_string(),
                summary_json: d.summary.to_string(),
            })
        })
        .collect::<ApiResult<Vec<_>>>()?;
    let floorplan = doc
        .floorplan
        .map(|plan| {
            floorplan::parse(&plan)
                .and_then(|parsed| parsed.check_inside(site.width_m, site.length_m))
                .map_err(|error| ApiError::invalid(format!("floorplan: {error}")))?;
            Ok::<_, ApiError>(plan)
        })
        .transpose()?;
    Ok(SiteImport {
        site,
        readers,
        fingerprints,
        objects,
        cameras,
        devices,
        detectors,
        references,
        floorplan,
    })
}

/// This resource's routes; the import carries its own body limit.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/api/v1/sites/{site}/export", routing::get(export))
        .route(
            "/api/v1/sites/import",
            routing::post(import).layer(DefaultBodyLimit::max(IMPORT_BODY_LIMIT)),
        )
}

#[utoipa::path(operation_id = "sites_export", get, path = "/api/v1/sites/{site}/export", tag = "sites", params(("site" = i64, Path)),
    responses((status = 200, description = "The site and everything in it, as POST /api/v1/sites/import takes it", body = SiteDocument),
              (status = 400, description = "The site id is not an integer", body = Problem),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn export(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
) -> ApiResult<Json<SiteDocument>> {
    Ok(Json(document(transfer::snapshot(&state, site_id).await?)?))
}

#[utoipa::path(operation_id = "sites_import", post, path = "/api/v1/sites/import", tag = "sites", request_body = SiteDocument,
    responses((status = 201, description = "A new site made from the document", body = ImportedView),
              (status = 400, description = "Malformed JSON", body = Problem),
              (status = 409, description = "A site of this name exists; nothing was imported", body = Problem),
              (status = 413, description = "Body too large", body = Problem),
              (status = 415, description = "Not JSON", body = Problem),
              (status = 422, description = "An invalid item, named by its path; nothing was imported", body = Problem)))]
pub async fn import(
    State(state): State<AppState>,
    Json(doc): Json<SiteDocument>,
) -> ApiResult<(StatusCode, Json<ImportedView>)> {
    let import = check_document(doc)?;
    let site = transfer::import(&state, &import).await?;
    Ok((
        StatusCode::CREATED,
        Json(ImportedView {
            id: site.id,
            name: site.name,
            readers: import.readers.len(),
            fingerprints: import.fingerprints.len(),
            objects: import.objects.len(),
            cameras: import.cameras.len(),
            devices: import.devices.len(),
            detectors: import.detectors.len(),
        }),
    ))
}
