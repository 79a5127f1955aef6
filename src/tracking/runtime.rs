//! A site's immutable snapshot for the hot path: readers, survey, objects and parameters.

use std::collections::HashMap;
use std::sync::OnceLock;

use crate::fusion::tracker::ERROR_COVERAGE;
use crate::geometry::{FloorPlan, floorplan};
use crate::rfid::{
    self, FieldModel, LocateMethod, LocateParams, MissingReaders, ReferencePoint, Survey,
};
use crate::store::{Fingerprint, MissingMode, Reader, Site, Store, StoreError};

/// The RoS half-width used until a survey is large enough to derive one: the paper's
/// measured RFID error.
pub const PAPER_DELTA_M: f64 = 1.04;

/// An object as the tracker needs it.
#[derive(Debug, Clone)]
pub struct TrackedObject {
    pub name: String,
    pub tags: Vec<String>,
    pub width_m: f64,
    pub height_m: f64,
}

#[derive(Debug)]
pub struct SiteRuntime {
    pub site: Site,
    /// In fingerprint-dimension order.
    pub readers: Vec<Reader>,
    reader_index: HashMap<String, usize>,
    pub survey: Survey,
    pub params: LocateParams,
    pub objects: HashMap<i64, TrackedObject>,
    /// Walls, zones and landmarks, for naming where a fix is; `None` until a plan is sent.
    pub floorplan: Option<FloorPlan>,
    tag_owner: HashMap<String, i64>,
    /// Each reference tag's EPC -> what the survey predicts each reader hears from it.
    reference_rssi: HashMap<String, Vec<Option<f64>>>,
    /// The survey's leave-one-out, computed on first use.
    leave_one_out: OnceLock<rfid::Evaluation>,
    derived_delta_m: OnceLock<Option<f64>>,
    /// Fitted on first use by a `field` site; `None` when the survey cannot be fitted.
    field: OnceLock<Option<FieldModel>>,
}

/// The locate parameters a site's settings stand for; a stored k below one is corrupt data.
fn site_params(site: &Site) -> Result<LocateParams, StoreError> {
    let missing = match site.missing {
        MissingMode::Fill => MissingReaders::Fill {
            rssi_dbm: site.default_rssi_dbm,
        },
        MissingMode::Penalty => MissingReaders::default(),
    };
    let k = usize::try_from(site.k)
        .ok()
        .filter(|&k| k >= 1)
        .ok_or_else(|| StoreError::Corrupt {
            table: "sites",
            column: "k",
            value: site.k.to_string(),
        })?;
    Ok(LocateParams {
        k,
        weighting: site.weighting,
        missing,
    })
}

/// The survey of `fingerprints` over `readers`; a reader a fingerprint does not name was not heard.
pub fn build_survey(readers: &[Reader], fingerprints: &[Fingerprint]) -> Survey {
    let mut survey = Survey::new(readers.iter().map(|r| r.name.clone()).collect());
    for fp in fingerprints {
        let rssi_dbm = readers
            .iter()
            .map(|r| {
                fp.rssi
                    .get(&r.name)
                    .copied()
                    .flatten()
                    .map_or(f32::NAN, |v| v as f32)
            })
            .collect();
        survey
            .push(ReferencePoint {
                id: fp.id,
                x: fp.x,
                y: fp.y,
                z: fp.z,
                rssi_dbm,
            })
            .expect("one value per reader by construction");
    }
    survey
}

impl SiteRuntime {
    pub async fn load(store: &Store, site_id: i64) -> Result<Option<Self>, StoreError> {
        let Some(site) = store.site(site_id).await? else {
            return Ok(None);
        };
        let readers = store.list_readers(site_id).await?;
        let fingerprints = store.list_fingerprints(site_id, None).await?;
        let objects = store.list_objects(site_id, None).await?;
        let references = store.list_reference_tags(site_id).await?;
        let survey = build_survey(&readers, &fingerprints);
        let mut reference_rssi = HashMap::new();
        for reference in &references {
            let Some(object) = objects.iter().find(|o| o.id == reference.object_id) else {
                continue;
            };
            let expected: Vec<Option<f64>> = (0..readers.len())
                .map(|reader| rfid::survey_rssi_at(&survey, reference.x, reference.y, reader))
                .collect();
            for epc in &object.tags {
                reference_rssi.insert(epc.clone(), expected.clone());
            }
        }
        let floorplan = match store.floorplan(site_id).await? {
            Some(geojson) => match floorplan::parse(&geojson) {
                Ok(plan) => Some(plan),
                Err(error) => {
                    // Validated when stored, so only a hand-edited database gets here.
                    tracing::warn!(site = site_id, %error, "ignoring a stored floor plan");
                    None
                }
            },
            None => None,
        };
        let mut tag_owner = HashMap::new();
        let objects = objects
            .into_iter()
            .map(|o| {
                for epc in &o.tags {
                    tag_owner.insert(epc.clone(), o.id);
                }
                let tracked = TrackedObject {
                    name: o.name,
                    tags: o.tags,
                    width_m: o.width_m,
                    height_m: o.height_m,
                };
                (o.id, tracked)
            })
            .collect();
        Ok(Some(Self {
            params: site_params(&site)?,
            reader_index: readers
                .iter()
                .enumerate()
                .map(|(i, r)| (r.name.clone(), i))
                .collect(),
            site,
            readers,
            survey,
            objects,
            floorplan,
            tag_owner,
            reference_rssi,
            leave_one_out: OnceLock::new(),
            derived_delta_m: OnceLock::new(),
            field: OnceLock::new(),
        }))
    }

    /// Where an RSSI vector (one value per reader, NaN = not heard) puts a tag, by the site's
    /// method; `None` when the survey cannot place it.
    pub fn locate(&self, rssi_dbm: &[f32]) -> Option<rfid::Fix> {
        match self.site.method {
            LocateMethod::Wknn => rfid::locate(&self.survey, rssi_dbm, &self.params).ok(),
            LocateMethod::Field => self
                .field
                .get_or_init(|| FieldModel::fit(&self.survey).ok())
                .as_ref()?
                .locate(rssi_dbm, &self.params)
                .ok(),
        }
    }

    /// The zone that holds (x, y) and the nearest landmark within 1.5 m, with its distance.
    pub fn place(&self, x: f64, y: f64) -> (Option<&str>, Option<(&str, f64)>) {
        let Some(plan) = &self.floorplan else {
            return (None, None);
        };
        (
            plan.zone_at(x, y).map(|z| z.name.as_str()),
            plan.near(x, y).map(|(l, d)| (l.name.as_str(), d)),
        )
    }

    pub fn reader_index(&self, name: &str) -> Option<usize> {
        self.reader_index.get(name).copied()
    }

    pub fn owner_of(&self, epc: &str) -> Option<i64> {
        self.tag_owner.get(epc).copied()
    }

    /// What the survey predicts `reader` hears from `epc`, if it is a reference tag's.
    pub fn reference_rssi(&self, epc: &str, reader: usize) -> Option<f64> {
        *self.reference_rssi.get(epc)?.get(reader)?
    }

    /// The RoS half-width derived from the survey: the leave-one-out p90 error, clamped to
    /// between the survey's grid cell and half the floor's diagonal; `None` with fewer than two
    /// positions.
    /// Costs a full leave-one-out the first time: call it off the async threads.
    pub fn derived_delta_m(&self) -> Option<f64> {
        *self.derived_delta_m.get_or_init(|| {
            let evaluation = self.leave_one_out();
            (!evaluation.points.is_empty()).then(|| {
                rfid::derive_delta_m(
                    evaluation,
                    &self.survey,
                    self.site.width_m,
                    self.site.length_m,
                )
            })
        })
    }

    /// The survey's leave-one-out under the site's parameters. Costs a full leave-one-out the
    /// first time: call it off the async threads.
    pub fn leave_one_out(&self) -> &rfid::Evaluation {
        self.leave_one_out
            .get_or_init(|| rfid::leave_one_out(&self.survey, &self.params))
    }

    /// What an RFID fix's claimed error is multiplied by so that it holds the object with the
    /// tracker's coverage probability, as the survey's held-out points say (1 when too few).
    pub fn error_scale(&self) -> f64 {
        rfid::error_scale(self.leave_one_out(), ERROR_COVERAGE)
    }

    /// The derived delta if it has been computed already.
    pub fn cached_derived_delta_m(&self) -> Option<Option<f64>> {
        self.derived_delta_m.get().copied()
    }

    /// The site's fixed delta, else the derived one, else the paper's.
    pub fn delta_m_or_default(&self) -> f64 {
        self.site
            .delta_m
            .or_else(|| self.derived_delta_m())
            .unwrap_or(PAPER_DELTA_M)
    }
}
