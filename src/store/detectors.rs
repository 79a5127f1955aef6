//! Detector training samples and trained models, versioned per object.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::backend::{Tx, on_pool, on_tx};
use super::text::decode_text;
use super::{Store, StoreError, StoreResult, time};

/// How often saving a detector takes the next version after losing a race for one.
const MAX_VERSION_RETRIES: u32 = 8;

/// What a training image shows: the object from the front or the side, or not the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SampleLabel {
    Frontal,
    Side,
    Negative,
}

impl SampleLabel {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Frontal => "frontal",
            Self::Side => "side",
            Self::Negative => "negative",
        }
    }
}

/// Where a training image came from: uploaded, or cut from a live frame (drawn by an operator,
/// an accepted proposal, or a whole frame in which the object's tag was heard out of view).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleOrigin {
    Upload,
    Drawn,
    Proposal,
    HeardElsewhere,
}

impl SampleOrigin {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Upload => "upload",
            Self::Drawn => "drawn",
            Self::Proposal => "proposal",
            Self::HeardElsewhere => "heard_elsewhere",
        }
    }
}

/// One uploaded training image.
#[derive(Debug, Clone)]
pub struct Sample {
    pub label: SampleLabel,
    pub image: Vec<u8>,
}

/// Sample counts of an object per label, and how many of them came from live frames.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct SampleCounts {
    pub frontal: i64,
    pub side: i64,
    pub negative: i64,
    pub from_frames: FrameSampleCounts,
}

/// Samples cut from live frames, by how (each is also counted under its label).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct FrameSampleCounts {
    /// Boxes an operator drew on a frame.
    pub drawn: i64,
    /// RFID-assisted proposals an operator accepted.
    pub proposal: i64,
    /// Whole frames taken as negatives while the object's tag was heard out of the camera's view.
    pub heard_elsewhere: i64,
}

/// A trained detector version as stored: the model and its summary are JSON documents of the
/// detector service.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct StoredDetector {
    pub version: i64,
    pub model_json: String,
    pub summary_json: String,
}

/// Inserts the object's next detector version in `tx` (its own, or an import's) and returns
/// its version number.
pub(super) async fn insert_detector(
    tx: &mut Tx,
    object_id: i64,
    model_json: &str,
    summary_json: &str,
) -> StoreResult<i64> {
    Ok(on_tx!(tx, |conn| {
        sqlx::query_scalar(
            "INSERT INTO detectors (object_id, version, model_json, summary_json, created_at)
             VALUES ($1, (SELECT COALESCE(MAX(version), 0) + 1 FROM detectors WHERE object_id = $1), $2, $3, $4)
             RETURNING version",
        )
        .bind(object_id)
        .bind(model_json)
        .bind(summary_json)
        .bind(time::now())
        .fetch_one(conn)
        .await?
    }))
}

impl Store {
    /// Stores the samples, all of one origin, in one transaction; `(label, width, height,
    /// encoded image)`.
    pub async fn add_samples(
        &self,
        object_id: i64,
        origin: SampleOrigin,
        samples: &[(SampleLabel, u32, u32, Vec<u8>)],
    ) -> StoreResult<()> {
        let mut tx = self.pool.begin().await?;
        let now = time::now();
        for (label, width, height, image) in samples {
            on_tx!(&mut tx, |conn| {
                sqlx::query(
                    "INSERT INTO detector_samples
                         (object_id, label, width, height, image, created_at, origin)
                     VALUES ($1, $2, $3, $4, $5, $6, $7)",
                )
                .bind(object_id)
                .bind(*label)
                .bind(i64::from(*width))
                .bind(i64::from(*height))
                .bind(image)
                .bind(now)
                .bind(origin)
                .execute(conn)
                .await?;
            });
        }
        tx.commit().await?;
        Ok(())
    }

    pub async fn sample_counts(&self, object_id: i64) -> StoreResult<SampleCounts> {
        let rows: Vec<(String, String, i64)> = on_pool!(self, |pool| {
            sqlx::query_as(
                "SELECT label, origin, COUNT(*) AS n FROM detector_samples WHERE object_id = $1
                 GROUP BY label, origin",
            )
            .bind(object_id)
            .fetch_all(pool)
            .await?
        });
        let mut counts = SampleCounts::default();
        for (label, origin, n) in rows {
            match decode_text("detector_samples", "label", label)? {
                SampleLabel::Frontal => counts.frontal += n,
                SampleLabel::Side => counts.side += n,
                SampleLabel::Negative => counts.negative += n,
            }
            let from_frames = &mut counts.from_frames;
            match decode_text("detector_samples", "origin", origin)? {
                SampleOrigin::Upload => {}
                SampleOrigin::Drawn => from_frames.drawn += n,
                SampleOrigin::Proposal => from_frames.proposal += n,
                SampleOrigin::HeardElsewhere => from_frames.heard_elsewhere += n,
            }
        }
        Ok(counts)
    }

    pub async fn samples(&self, object_id: i64) -> StoreResult<Vec<Sample>> {
        let rows: Vec<(String, Vec<u8>)> = on_pool!(self, |pool| sqlx::query_as(
            "SELECT label, image FROM detector_samples WHERE object_id = $1 ORDER BY id",
        )
        .bind(object_id)
        .fetch_all(pool)
        .await?);
        rows.into_iter()
            .map(|(label, image)| {
                Ok(Sample {
                    label: decode_text("detector_samples", "label", label)?,
                    image,
                })
            })
            .collect()
    }

    /// Stores a new version of the object's detector and returns its version number.
    pub async fn save_detector(
        &self,
        object_id: i64,
        model_json: &str,
        summary_json: &str,
    ) -> StoreResult<i64> {
        let mut retries = 0;
        loop {
            let mut tx = self.pool.begin().await?;
            match insert_detector(&mut tx, object_id, model_json, summary_json).await {
                Ok(version) => {
                    tx.commit().await?;
                    return Ok(version);
                }
                // Two trainings of one object can read the same newest version at once on
                // PostgreSQL (SQLite lets one writer in at a time): the second insert then
                // breaks the version's uniqueness, and takes the next version instead.
                Err(StoreError::Database(sqlx::Error::Database(db)))
                    if db.is_unique_violation() && retries < MAX_VERSION_RETRIES =>
                {
                    retries += 1;
                }
                Err(other) => return Err(other),
            }
        }
    }

    /// The newest detector of the object.
    pub async fn latest_detector(&self, object_id: i64) -> StoreResult<Option<StoredDetector>> {
        Ok(on_pool!(self, |pool| sqlx::query_as::<_, StoredDetector>(
            "SELECT version, model_json, summary_json FROM detectors
             WHERE object_id = $1 ORDER BY version DESC LIMIT 1",
        )
        .bind(object_id)
        .fetch_optional(pool)
        .await?))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_backends::{backend_tests, new_site};
    use super::super::{NewObject, Window};
    use super::*;

    async fn an_object(store: &Store) -> i64 {
        let site = store.create_site(&new_site("home")).await.unwrap().id;
        let object = NewObject {
            name: "guitar".into(),
            tags: vec![],
            width_m: 0.4,
            height_m: 1.0,
            window: Window {
                width: 32,
                height: 80,
            },
        };
        store.create_object(site, &object).await.unwrap().id
    }

    /// Every byte value, a NUL among them, and an empty image come back as sent.
    async fn sample_images_keep_every_byte(store: &Store) {
        let object = an_object(store).await;
        let every_byte: Vec<u8> = (0..=255).chain((0..=255).rev()).collect();
        store
            .add_samples(
                object,
                SampleOrigin::Upload,
                &[
                    (SampleLabel::Frontal, 32, 80, every_byte.clone()),
                    (SampleLabel::Negative, 1, 1, Vec::new()),
                    (SampleLabel::Side, 32, 80, vec![0; 3]),
                ],
            )
            .await
            .unwrap();
        store
            .add_samples(
                object,
                SampleOrigin::HeardElsewhere,
                &[(SampleLabel::Negative, 1, 1, vec![7])],
            )
            .await
            .unwrap();
        let samples = store.samples(object).await.unwrap();
        let got: Vec<(SampleLabel, Vec<u8>)> =
            samples.into_iter().map(|s| (s.label, s.image)).collect();
        assert_eq!(
            got,
            [
                (SampleLabel::Frontal, every_byte),
                (SampleLabel::Negative, Vec::new()),
                (SampleLabel::Side, vec![0; 3]),
                (SampleLabel::Negative, vec![7]),
            ]
        );
        assert_eq!(
            store.sample_counts(object).await.unwrap(),
            SampleCounts {
                frontal: 1,
                side: 1,
                negative: 2,
                from_frames: FrameSampleCounts {
                    drawn: 0,
                    proposal: 0,
                    heard_elsewhere: 1,
                },
            }
        );
    }

    async fn detector_versions_count_up_and_the_newest_is_used(store: &Store) {
        let object = an_object(store).await;
        assert!(store.latest_detector(object).await.unwrap().is_none());
        assert_eq!(
            store
                .save_detector(object, "{\"a\":1}", "{}")
                .await
                .unwrap(),
            1
        );
        assert_eq!(
            store
                .save_detector(object, "{\"a\":2}", "{\"s\":2}")
                .await
                .unwrap(),
            2
        );
        let latest = store.latest_detector(object).await.unwrap().unwrap();
        assert_eq!(
            (latest.version, &*latest.model_json, &*latest.summary_json),
            (2, "{\"a\":2}", "{\"s\":2}")
        );
    }

    /// Trainings of one object that finish together each get a version of their own.
    async fn detectors_saved_at_once_get_versions_of_their_own(store: &Store) {
        let object = an_object(store).await;
        let saves = (0..6).map(|i| {
            let store = store.clone();
            tokio::spawn(async move { store.save_detector(object, &format!("{i}"), "{}").await })
        });
        let mut versions = Vec::new();
        for save in saves.collect::<Vec<_>>() {
            versions.push(save.await.unwrap().unwrap());
        }
        versions.sort_unstable();
        assert_eq!(versions, [1, 2, 3, 4, 5, 6]);
    }

    backend_tests!(
        sample_images_keep_every_byte,
        detector_versions_count_up_and_the_newest_is_used,
        detectors_saved_at_once_get_versions_of_their_own
    );
}
