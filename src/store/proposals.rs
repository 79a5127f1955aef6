//! Sample proposals: crops of live frames the service suggests as an object's positives, kept
//! (with their image) until an operator accepts or rejects them, newest few per object only.

use chrono::{DateTime, Utc};

use super::backend::{on_pool, on_tx};
use super::text::decode_text;
use super::{Store, StoreResult, time};
use crate::fusion::teaching::ProposedView;

/// Proposals kept per object; older ones go as new ones come, so an unattended camera cannot
/// fill the disk.
pub const PROPOSALS_KEPT_PER_OBJECT: i64 = 20;

/// A proposal to store: where on which frame, and the encoded crop.
#[derive(Debug, Clone)]
pub struct NewProposal {
    pub object_id: i64,
    pub camera_id: i64,
    pub frame_id: i64,
    pub view: ProposedView,
    /// The crop box on the frame, pixels: x, y, width, height.
    pub rect: [i64; 4],
    pub image: Vec<u8>,
    pub captured_at: DateTime<Utc>,
}

/// A stored proposal without its image.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredProposal {
    pub id: i64,
    pub object_id: i64,
    pub camera_id: i64,
    pub frame_id: i64,
    pub view: ProposedView,
    pub rect: [i64; 4],
    pub captured_at: DateTime<Utc>,
    pub created_at: DateTime<Utc>,
}

const PROPOSAL_COLUMNS: &str =
    "id, object_id, camera_id, frame_id, view, x, y, width, height, captured_at, created_at";

/// A proposal as stored, its view still text.
#[derive(sqlx::FromRow)]
struct ProposalRow {
    id: i64,
    object_id: i64,
    camera_id: i64,
    frame_id: i64,
    view: String,
    x: i64,
    y: i64,
    width: i64,
    height: i64,
    captured_at: DateTime<Utc>,
    created_at: DateTime<Utc>,
}

/// The same with its crop.
#[derive(sqlx::FromRow)]
struct ProposalWithImage {
    #[sqlx(flatten)]
    proposal: ProposalRow,
    image: Vec<u8>,
}

impl TryFrom<ProposalRow> for StoredProposal {
    type Error = super::StoreError;

    fn try_from(row: ProposalRow) -> StoreResult<Self> {
        Ok(StoredProposal {
            id: row.id,
            object_id: row.object_id,
            camera_id: row.camera_id,
            frame_id: row.frame_id,
            view: decode_text("sample_proposals", "view", row.view)?,
            rect: [row.x, row.y, row.width, row.height],
            captured_at: row.captured_at,
            created_at: row.created_at,
        })
    }
}

impl Store {
    /// Stores a proposal and drops the object's proposals beyond the newest
    /// [`PROPOSALS_KEPT_PER_OBJECT`]; returns the new id.
    pub async fn add_proposal(&self, proposal: &NewProposal) -> StoreResult<i64> {
        let mut tx = self.pool.begin().await?;
        let [x, y, width, height] = proposal.rect;
        let id: i64 = on_tx!(&mut tx, |conn| sqlx::query_scalar(
            "INSERT INTO sample_proposals
                 (object_id, camera_id, frame_id, view, x, y, width, height, image, captured_at,
                  created_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) RETURNING id",
        )
        .bind(proposal.object_id)
        .bind(proposal.camera_id)
        .bind(proposal.frame_id)
        .bind(proposal.view)
        .bind(x)
        .bind(y)
        .bind(width)
        .bind(height)
        .bind(&proposal.image)
        .bind(time::stored(proposal.captured_at))
        .bind(time::now())
        .fetch_one(conn)
        .await?);
        on_tx!(&mut tx, |conn| {
            sqlx::query(
                "DELETE FROM sample_proposals WHERE object_id = $1 AND id NOT IN
                     (SELECT id FROM sample_proposals WHERE object_id = $1
                      ORDER BY id DESC LIMIT $2)",
            )
            .bind(proposal.object_id)
            .bind(PROPOSALS_KEPT_PER_OBJECT)
            .execute(conn)
            .await?;
        });
        tx.commit().await?;
        Ok(id)
    }

    /// The object's pending proposals, newest first.
    pub async fn proposals(&self, object_id: i64) -> StoreResult<Vec<StoredProposal>> {
        let sql = format!(
            "SELECT {PROPOSAL_COLUMNS} FROM sample_proposals WHERE object_id = $1 ORDER BY id DESC"
        );
        on_pool!(self, |pool| sqlx::query_as::<_, ProposalRow>(&sql)
            .bind(object_id)
            .fetch_all(pool)
            .await?)
        .into_iter()
        .map(StoredProposal::try_from)
        .collect()
    }

    /// One of the object's proposals with its crop.
    pub async fn proposal(
        &self,
        object_id: i64,
        id: i64,
    ) -> StoreResult<Option<(StoredProposal, Vec<u8>)>> {
        let sql = format!(
            "SELECT {PROPOSAL_COLUMNS}, image FROM sample_proposals WHERE object_id = $1 AND id = $2"
        );
        let row = on_pool!(self, |pool| sqlx::query_as::<_, ProposalWithImage>(&sql)
            .bind(object_id)
            .bind(id)
            .fetch_optional(pool)
            .await?);
        row.map(|row| Ok((row.proposal.try_into()?, row.image)))
            .transpose()
    }

    /// Deletes one of the object's proposals; false when there was none.
    pub async fn delete_proposal(&self, object_id: i64, id: i64) -> StoreResult<bool> {
        let deleted = on_pool!(self, |pool| sqlx::query(
            "DELETE FROM sample_proposals WHERE object_id = $1 AND id = $2"
        )
        .bind(object_id)
        .bind(id)
        .execute(pool)
        .await?
        .rows_affected());
        Ok(deleted > 0)
    }
}
