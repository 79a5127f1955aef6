//! Self-tuning a site's matching: search the settings on its own surveys, apply the best, and
//! keep the "not heard" fill following the survey until a client sets it.

use std::collections::BTreeMap;

use serde::Serialize;
use utoipa::ToSchema;

use super::{ServiceError, ServiceResult, lookup};
use crate::rfid::{
    self, LocateMethod, MatchSettings, MissingReaders, Survey, TuneScore, Weighting,
};
use crate::state::AppState;
use crate::store::{MissingMode, Site};
use crate::tracking::build_survey;

/// The settings `tune` applied.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct AppliedSettings {
    pub method: LocateMethod,
    pub k: i64,
    pub weighting: Weighting,
    pub missing: MissingMode,
    pub default_rssi_dbm: f64,
    /// The tracker's RSSI change threshold, dB.
    pub change_db: f64,
}

/// One setting's score on the site's surveys.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct ScoreView {
    /// Mean error, an unlocated point counting as half the survey's extent, m.
    pub mean_m: f64,
    /// Median error of the located points, m.
    /// Null when no point could be located.
    pub p50_m: Option<f64>,
    pub located: usize,
    pub total: usize,
}

impl From<TuneScore> for ScoreView {
    fn from(score: TuneScore) -> Self {
        Self {
            mean_m: score.mean_m,
            p50_m: score.p50_m.is_finite().then_some(score.p50_m),
            located: score.located,
            total: score.total,
        }
    }
}

/// What `POST /sites/{site}/tune` answers.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TuneReport {
    pub applied: AppliedSettings,
    /// The site's settings before, scored the same way.
    pub before: ScoreView,
    pub after: ScoreView,
    /// `cross_survey` (two or more surveys: train on one, test on the others) or
    /// `leave_one_out`.
    pub validation: &'static str,
    /// How many settings were scored.
    pub candidates: usize,
}

/// The site's fingerprints as one survey per survey name, in name order.
async fn surveys(state: &AppState, site_id: i64) -> ServiceResult<Vec<Survey>> {
    let readers = state.store.list_readers(site_id).await?;
    let fingerprints = state.store.list_fingerprints(site_id, None).await?;
    let mut by_name: BTreeMap<&str, Vec<_>> = BTreeMap::new();
    for fingerprint in &fingerprints {
        by_name
            .entry(fingerprint.survey.as_str())
            .or_default()
            .push(fingerprint.clone());
    }
    Ok(by_name
        .values()
        .map(|group| build_survey(&readers, group))
        .collect())
}

/// Searches the site's matching settings on its surveys, applies the best and reports both.
pub async fn tune(state: &AppState, site_id: i64) -> ServiceResult<TuneReport> {
    let runtime = lookup::site_runtime(state, site_id).await?;
    let mut site = runtime.site.clone();
    let surveys = surveys(state, site_id).await?;
    if surveys.iter().all(Survey::is_empty) {
        return Err(ServiceError::Invalid(format!(
            "site {site_id} has no fingerprints to tune on: import a survey first"
        )));
    }
    let current = MatchSettings {
        method: site.method,
        params: runtime.params,
    };
    let outcome = tokio::task::spawn_blocking(move || rfid::tune(&surveys, &current))
        .await?
        .map_err(|e| ServiceError::Invalid(format!("cannot tune on this survey: {e}")))?;
    apply(&mut site, &outcome.best, outcome.change_db);
    let site = state.store.update_site(&site).await?;
    state.tracker.invalidate(site_id);
    Ok(TuneReport {
        applied: AppliedSettings {
            method: site.method,
            k: site.k,
            weighting: site.weighting,
            missing: site.missing,
            default_rssi_dbm: site.default_rssi_dbm,
            change_db: outcome.change_db,
        },
        before: outcome.current_score.into(),
        after: outcome.best_score.into(),
        validation: outcome.validation,
        candidates: outcome.candidates,
    })
}

/// Writes `best` into the site's columns.
fn apply(site: &mut Site, best: &MatchSettings, change_db: f64) {
    site.method = best.method;
    site.k = best.params.k as i64;
    site.weighting = best.params.weighting;
    match best.params.missing {
        MissingReaders::Fill { rssi_dbm } => {
            site.missing = MissingMode::Fill;
            site.default_rssi_dbm = rssi_dbm;
        }
        MissingReaders::Penalty { .. } => site.missing = MissingMode::Penalty,
    }
    site.change_db = Some(change_db);
}

/// After an import: a site whose fill follows its survey takes the survey's weakest reading
/// less a margin, so `fill` mode works on WiFi floors (-100 dBm and below) as on RFID ones.
pub async fn fill_from_survey(state: &AppState, site_id: i64) -> ServiceResult<()> {
    let runtime = lookup::site_runtime(state, site_id).await?;
    let mut site = runtime.site.clone();
    if !site.fill_from_survey || runtime.survey.is_empty() {
        return Ok(());
    }
    let fill = rfid::survey_fill_dbm(&runtime.survey).clamp(rfid::RSSI_MIN_DBM, rfid::RSSI_MAX_DBM);
    if fill != site.default_rssi_dbm {
        site.default_rssi_dbm = fill;
        state.store.update_site(&site).await?;
        state.tracker.invalidate(site_id);
    }
    Ok(())
}
