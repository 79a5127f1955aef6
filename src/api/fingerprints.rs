//! /api/v1/sites/{site}/fingerprints: the survey, single points, bulk import and its evaluation.

use std::collections::BTreeMap;

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::extract::{Json, Path, Query};
use super::problem::{ApiError, ApiResult, Problem};
use super::rules;
use super::settings::overridden_params;
use super::validate;
use crate::rfid::{self, Weighting};
use crate::service::{lookup, tuning};
use crate::state::AppState;
use crate::store::{DEFAULT_SURVEY, Fingerprint, NewFingerprint};
use crate::tracking::SiteRuntime;

/// Largest import accepted: 20k points x 520 readers as CSV is about 40 MiB.
const IMPORT_BODY_LIMIT: usize = 64 * 1024 * 1024;

#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FingerprintInput {
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub x: f64,
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub y: f64,
    pub z: Option<f64>,
    /// Several surveys of one site (e.g. one per tag orientation) are matched together.
    #[schema(value_type = Option<validate::Name>)]
    pub survey: Option<String>,
    /// Mean RSSI in dBm per reader name; null or absent = not heard.
    #[schema(schema_with = validate::rssi_map)]
    pub rssi: BTreeMap<String, Option<f64>>,
    #[schema(schema_with = validate::rssi_std_map)]
    pub rssi_std: Option<BTreeMap<String, Option<f64>>>,
    #[schema(minimum = 0, maximum = 4294967295_i64)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub samples: Option<i64>,
}

/// A fingerprint as the import takes it: `FingerprintInput`'s fields, and the `id`, `site_id`
/// and `created_at` of a listing, which are ignored, so that a listing imports as it is.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ImportedFingerprint {
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub x: f64,
    #[schema(minimum = -0.001, maximum = 10000.001)]
    pub y: f64,
    pub z: Option<f64>,
    #[schema(value_type = Option<validate::Name>)]
    pub survey: Option<String>,
    #[schema(schema_with = validate::rssi_map)]
    pub rssi: BTreeMap<String, Option<f64>>,
    #[schema(schema_with = validate::rssi_std_map)]
    pub rssi_std: Option<BTreeMap<String, Option<f64>>>,
    #[schema(minimum = 0, maximum = 4294967295_i64)]
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub samples: Option<i64>,
    /// Ignored.
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub id: Option<i64>,
    /// Ignored: the fingerprint goes to the site of the URL.
    #[serde(default, deserialize_with = "validate::whole_opt")]
    pub site_id: Option<i64>,
    /// Ignored.
    pub created_at: Option<chrono::DateTime<chrono::Utc>>,
}

/// The JSON import: one or more fingerprints.
pub struct FingerprintRows;

impl utoipa::PartialSchema for FingerprintRows {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        validate::non_empty_list("ImportedFingerprint")
    }
}

impl ToSchema for FingerprintRows {
    fn schemas(
        schemas: &mut Vec<(
            String,
            utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>,
        )>,
    ) {
        use utoipa::PartialSchema;
        schemas.push(("ImportedFingerprint".into(), ImportedFingerprint::schema()));
        <ImportedFingerprint as ToSchema>::schemas(schemas);
    }
}

impl From<ImportedFingerprint> for FingerprintInput {
    fn from(row: ImportedFingerprint) -> Self {
        Self {
            x: row.x,
            y: row.y,
            z: row.z,
            survey: row.survey,
            rssi: row.rssi,
            rssi_std: row.rssi_std,
            samples: row.samples,
        }
    }
}

#[derive(Debug, Serialize, ToSchema)]
pub struct ImportSummary {
    pub imported: usize,
}

#[derive(Debug, Deserialize, IntoParams)]
pub struct SurveyFilter {
    /// Only fingerprints of this survey.
    pub survey: Option<String>,
}

#[derive(Debug, Deserialize, IntoParams)]
pub struct EvaluationParams {
    /// Neighbours; defaults to the site's k.
    #[param(minimum = 1, maximum = 100)]
    pub k: Option<usize>,
    /// `idw`, `uniform` or `paper`; defaults to the site's.
    #[param(value_type = Option<Weighting>)]
    pub weighting: Option<String>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct PointErrorView {
    pub id: i64,
    pub x: f64,
    pub y: f64,
    pub est_x: f64,
    pub est_y: f64,
    pub error_m: f64,
}

/// Leave-one-out over positions: each position is located with every fingerprint taken there
/// held out.
#[derive(Debug, Serialize, ToSchema)]
pub struct EvaluationView {
    pub rmse_m: f64,
    pub mean_m: f64,
    pub p50_m: f64,
    pub p90_m: f64,
    pub max_m: f64,
    /// Points that could not be located once held out (too few shared readers).
    pub unlocated: usize,
    pub points: Vec<PointErrorView>,
}

/// Checks one fingerprint against the site; `at` names it in messages ("" or "[3].").
fn check_fingerprint(
    runtime: &SiteRuntime,
    input: FingerprintInput,
    at: &str,
) -> ApiResult<NewFingerprint> {
    let site = &runtime.site;
    let x = rules::on_site(&format!("{at}x"), input.x, site.width_m)?;
    let y = rules::on_site(&format!("{at}y"), input.y, site.length_m)?;
    let z = validate::finite(&format!("{at}z"), input.z.unwrap_or(0.0))?;
    let survey = validate::name(
        &format!("{at}survey"),
        input.survey.as_deref().unwrap_or(DEFAULT_SURVEY),
    )?;
    rules::check_fingerprint_values(
        at,
        &input.rssi,
        input.rssi_std.as_ref(),
        input.samples,
        |reader| {
            runtime.reader_index(reader).is_none().then(|| {
                format!(
                    "unknown reader {reader:?}; create it first (POST /api/v1/sites/{}/readers)",
                    site.id
                )
            })
        },
    )?;
    Ok(NewFingerprint {
        x,
        y,
        z,
        survey,
        rssi: input.rssi,
        rssi_std: input.rssi_std,
        samples: input.samples,
    })
}

/// Parses the CSV import format: header `x,y,z,survey,<reader>,…`, an empty cell = not heard.
fn parse_csv(body: &[u8]) -> ApiResult<Vec<FingerprintInput>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(body);
    let header = reader
        .headers()
        .map_err(|e| ApiError::BadRequest(format!("CSV header: {e}")))?
        .clone();
    let fixed: Vec<&str> = header.iter().take(4).collect();
    if fixed != ["x", "y", "z", "survey"] || header.len() < 5 {
        return Err(ApiError::invalid(
            "CSV header must be x,y,z,survey followed by one column per reader name",
        ));
    }
    let readers: Vec<&str> = header.iter().skip(4).collect();
    let mut inputs = Vec::new();
    for (index, record) in reader.records().enumerate() {
        let line = index + 2;
        let record = record.map_err(|e| ApiError::BadRequest(format!("CSV line {line}: {e}")))?;
        let number = |column: usize, name: &str| -> ApiResult<Option<f64>> {
            let cell = record.get(column).unwrap_or("");
            if cell.is_empty() {
                return Ok(None);
            }
            cell.parse::<f64>().map(Some).map_err(|_| {
                ApiError::invalid(format!(
                    "CSV line {line}, column {name}: {cell:?} is not a number"
                ))
            })
        };
        let x = number(0, "x")?
            .ok_or_else(|| ApiError::invalid(format!("CSV line {line}: x is empty")))?;
        let y = number(1, "y")?
            .ok_or_else(|| ApiError::invalid(format!("CSV line {line}: y is empty")))?;
        let z = number(2, "z")?;
        let survey = record.get(3).filter(|s| !s.is_empty()).map(str::to_owned);
        let mut rssi = BTreeMap::new();
        for (offset, name) in readers.iter().enumerate() {
            rssi.insert((*name).to_owned(), number(4 + offset, name)?);
        }
        inputs.push(FingerprintInput {
            x,
            y,
            z,
            survey,
            rssi,
            rssi_std: None,
            samples: None,
        });
    }
    Ok(inputs)
}

/// This resource's routes; its upload route carries its own body limit.
pub fn router() -> Router<AppState> {
    Router::new()
        .route(
            "/api/v1/sites/{site}/fingerprints",
            routing::post(create).get(list),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints/import",
            routing::post(import).layer(DefaultBodyLimit::max(IMPORT_BODY_LIMIT)),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints/evaluation",
            routing::get(evaluation),
        )
        .route(
            "/api/v1/sites/{site}/fingerprints/{fingerprint}",
            routing::delete(delete),
        )
}

#[utoipa::path(operation_id = "fingerprints_create", post, path = "/api/v1/sites/{site}/fingerprints", tag = "fingerprints", params(("site" = i64, Path)),
    request_body = FingerprintInput,
    responses((status = 201, description = "Fingerprint stored", body = Fingerprint),
              (status = 404, description = "No such site", body = Problem),
              (status = 422, description = "Invalid field or unknown reader", body = Problem)))]
pub async fn create(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Json(body): Json<FingerprintInput>,
) -> ApiResult<(StatusCode, Json<Fingerprint>)> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let fingerprint = check_fingerprint(&runtime, body, "")?;
    let mut stored = state
        .store
        .insert_fingerprints(site_id, &[fingerprint])
        .await?;
    state.tracker.invalidate(site_id);
    Ok((StatusCode::CREATED, Json(stored.remove(0))))
}

#[utoipa::path(operation_id = "fingerprints_import", post, path = "/api/v1/sites/{site}/fingerprints/import", tag = "fingerprints", params(("site" = i64, Path)),
    request_body(content((FingerprintRows = "application/json"), (String = "text/csv")),
        description = "A JSON array of fingerprints, or CSV with header x,y,z,survey,<reader>,…"),
    responses((status = 201, description = "All rows imported", body = ImportSummary),
              (status = 400, description = "Malformed body", body = Problem),
              (status = 404, description = "No such site", body = Problem),
              (status = 413, description = "Body too large", body = Problem),
              (status = 415, description = "Neither JSON nor CSV", body = Problem),
              (status = 422, description = "A row is invalid; nothing was imported", body = Problem)))]
pub async fn import(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    headers: HeaderMap,
    body: Bytes,
) -> ApiResult<(StatusCode, Json<ImportSummary>)> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    let inputs = match content_type.as_str() {
        "application/json" => serde_json::from_slice::<Vec<ImportedFingerprint>>(&body)
            .map_err(|e| {
                if e.is_syntax() || e.is_eof() {
                    ApiError::BadRequest(format!("malformed JSON: {e}"))
                } else {
                    ApiError::invalid(format!("JSON array of fingerprints expected: {e}"))
                }
            })?
            .into_iter()
            .map(FingerprintInput::from)
            .collect(),
        "text/csv" => parse_csv(&body)?,
        other => {
            return Err(ApiError::UnsupportedMediaType(format!(
                "send application/json or text/csv, not {other:?}"
            )));
        }
    };
    if inputs.is_empty() {
        return Err(ApiError::invalid("the import holds no fingerprints"));
    }
    let fingerprints = inputs
        .into_iter()
        .enumerate()
        .map(|(i, input)| check_fingerprint(&runtime, input, &format!("[{i}].")))
        .collect::<ApiResult<Vec<_>>>()?;
    let stored = state
        .store
        .insert_fingerprints(site_id, &fingerprints)
        .await?;
    state.tracker.invalidate(site_id);
    tuning::fill_from_survey(&state, site_id).await?;
    Ok((
        StatusCode::CREATED,
        Json(ImportSummary {
            imported: stored.len(),
        }),
    ))
}

/// The survey as the CSV import takes it: the site's readers as columns, in creation order.
fn to_csv(readers: &[String], fingerprints: &[Fingerprint]) -> Vec<u8> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    let header = ["x", "y", "z", "survey"]
        .into_iter()
        .chain(readers.iter().map(String::as_str));
    writer
        .write_record(header)
        .expect("writing to memory cannot fail");
    for fp in fingerprints {
        let mut record = vec![
            fp.x.to_string(),
            fp.y.to_string(),
            fp.z.to_string(),
            fp.survey.clone(),
        ];
        record.extend(readers.iter().map(|reader| {
            fp.rssi
                .get(reader)
                .copied()
                .flatten()
                .map_or_else(String::new, |v| v.to_string())
        }));
        writer
            .write_record(&record)
            .expect("writing to memory cannot fail");
    }
    writer.into_inner().expect("writing to memory cannot fail")
}

/// Whether the client asked for CSV rather than JSON.
fn wants_csv(headers: &HeaderMap) -> bool {
    headers
        .get(header::ACCEPT)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|accept| {
            accept
                .split(',')
                .any(|range| range.split(';').next().unwrap_or("").trim() == CSV)
        })
}

const CSV: &str = "text/csv";

#[utoipa::path(operation_id = "fingerprints_list", get, path = "/api/v1/sites/{site}/fingerprints", tag = "fingerprints", params(("site" = i64, Path), SurveyFilter),
    responses((status = 200, description = "The survey: JSON, or with `Accept: text/csv` the CSV that the import takes back; both import as they are",
                content(([Fingerprint] = "application/json"), (String = "text/csv"))),
              (status = 404, description = "No such site", body = Problem)))]
pub async fn list(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Query(filter): Query<SurveyFilter>,
    headers: HeaderMap,
) -> ApiResult<Response> {
    lookup::existing_site(&state, site_id).await?;
    let fingerprints = state
        .store
        .list_fingerprints(site_id, filter.survey.as_deref())
        .await?;
    if !wants_csv(&headers) {
        return Ok(Json(fingerprints).into_response());
    }
    let readers: Vec<String> = state
        .store
        .list_readers(site_id)
        .await?
        .into_iter()
        .map(|r| r.name)
        .collect();
    Ok((
        [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
        to_csv(&readers, &fingerprints),
    )
        .into_response())
}

#[utoipa::path(operation_id = "fingerprints_delete", delete, path = "/api/v1/sites/{site}/fingerprints/{fingerprint}", tag = "fingerprints",
    params(("site" = i64, Path), ("fingerprint" = i64, Path)),
    responses((status = 204, description = "Deleted"),
              (status = 404, description = "No such site or fingerprint", body = Problem)))]
pub async fn delete(
    State(state): State<AppState>,
    Path((site_id, id)): Path<(i64, i64)>,
) -> ApiResult<StatusCode> {
    lookup::existing_site(&state, site_id).await?;
    if !state.store.delete_fingerprint(site_id, id).await? {
        return Err(ApiError::not_found("fingerprint", id));
    }
    state.tracker.invalidate(site_id);
    Ok(StatusCode::NO_CONTENT)
}

#[utoipa::path(operation_id = "fingerprints_evaluation", get, path = "/api/v1/sites/{site}/fingerprints/evaluation", tag = "fingerprints",
    params(("site" = i64, Path), EvaluationParams),
    responses((status = 200, description = "Leave-one-out errors", body = EvaluationView),
              (status = 404, description = "No such site", body = Problem),
              (status = 422, description = "Invalid parameter or too few positions", body = Problem)))]
pub async fn evaluation(
    State(state): State<AppState>,
    Path(site_id): Path<i64>,
    Query(query): Query<EvaluationParams>,
) -> ApiResult<Json<EvaluationView>> {
    let runtime = lookup::site_runtime(&state, site_id).await?;
    let params = overridden_params(&runtime, query.k, query.weighting.as_deref())?;
    let evaluation =
        tokio::task::spawn_blocking(move || rfid::leave_one_out(&runtime.survey, &params)).await?;
    if evaluation.points.is_empty() {
        return Err(ApiError::invalid(
            "leave-one-out needs fingerprints at two or more positions that share readers",
        ));
    }
    Ok(Json(EvaluationView {
        rmse_m: evaluation.rmse_m,
        mean_m: evaluation.mean_m,
        p50_m: evaluation.p50_m,
        p90_m: evaluation.p90_m,
        max_m: evaluation.max_m,
        unlocated: evaluation.skipped,
        points: evaluation
            .points
            .iter()
            .map(|p| PointErrorView {
                id: p.id,
                x: p.x,
                y: p.y,
                est_x: p.est_x,
                est_y: p.est_y,
                error_m: p.error_m,
            })
            .collect(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_empty_cells_means_not_heard() {
        let csv = b"x,y,z,survey,r1,r2\n1.0,2.0,0,north,-50,\n";
        let rows = parse_csv(csv).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].rssi["r1"], Some(-50.0));
        assert_eq!(rows[0].rssi["r2"], None);
        assert_eq!(rows[0].survey.as_deref(), Some("north"));
    }

    #[test]
    fn csv_bad_cell_names_line_and_column() {
        let csv = b"x,y,z,survey,r1\n1,2,0,a,-50\n1,2,0,a,loud\n";
        let error = parse_csv(csv).unwrap_err().to_string();
        assert!(error.contains("line 3") && error.contains("r1"), "{error}");
    }

    #[test]
    fn csv_header_must_lead_with_position() {
        assert!(parse_csv(b"a,b,c,d,e\n").is_err());
    }
}
