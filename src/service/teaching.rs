//! Teaching from live frames: a box an operator draws on a kept frame, the crops proposed around
//! confident RFID fixes (listed, served, accepted or rejected), and whole frames kept as
//! negatives while an object's tag is heard out of the camera's view. Every sample goes through
//! [`detectors::add_samples`], as uploads do.

use std::io::Cursor;

use bytes::Bytes;
use chrono::{DateTime, Utc};
use serde::Serialize;
use utoipa::ToSchema;

use super::{ServiceError, ServiceResult, detectors, lookup};
use crate::fusion::pipeline::{RfidPrior, SearchRegion};
use crate::fusion::teaching::{self, ProposedView};
use crate::geometry::PixelRect;
use crate::state::AppState;
use crate::store::{NewProposal, SampleCounts, SampleLabel, SampleOrigin, StoredCamera};
use crate::tracking::teaching::Lesson;
use crate::tracking::vision::IMAGES_KEPT_PER_CAMERA;
use crate::vision::codec;

/// Frame time between two proposals of one object: a still scene gives the same crop frame
/// after frame, and the operator should see different ones.
pub const PROPOSAL_INTERVAL_MS: i64 = 5_000;
/// Frame time between two negative frames of one object.
pub const NEGATIVE_INTERVAL_MS: i64 = 60_000;
/// Negative frames kept per object from frames: whole scenes are large, and past a few dozen
/// rooms' worth they add little that mining does not find.
pub const MAX_FRAME_NEGATIVES_PER_OBJECT: i64 = 30;

/// A pixel box on a frame's RGB image, as requested (not yet checked against the frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
pub struct SampleBox {
    pub x: i64,
    pub y: i64,
    pub width: i64,
    pub height: i64,
}

/// What the pipeline was told of a target, kept until its frame's result comes back.
#[derive(Debug, Clone, Copy)]
pub struct TeachingTarget {
    pub object_id: i64,
    pub rfid: Option<RfidPrior>,
    /// When the object's tag was last heard, ms.
    pub heard_ms: Option<i64>,
    pub delta_m: f64,
    pub height_m: f64,
    /// The trained detector's window, when there is one.
    pub window: Option<(usize, usize)>,
}

/// A pending proposal as listed.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ProposalView {
    pub id: i64,
    pub object_id: i64,
    pub camera_id: i64,
    pub frame_id: i64,
    /// The view the crop's shape suggests; accepting stores it under this label unless told.
    pub view: ProposedView,
    #[serde(rename = "box")]
    pub rect: SampleBox,
    /// Where the crop is served (PNG).
    pub image_url: String,
    pub captured_at: DateTime<Utc>,
    pub created_at: DateTime<Utc>,
}

/// The label an accepted proposal is stored under.
fn positive_label(view: ProposedView) -> SampleLabel {
    match view {
        ProposedView::Frontal => SampleLabel::Frontal,
        ProposedView::Side => SampleLabel::Side,
    }
}

/// The part `rect` (inside the image) of an encoded `size` image, as PNG.
fn crop_png(image: &[u8], size: (u32, u32), rect: PixelRect) -> ServiceResult<Vec<u8>> {
    let rgb = codec::decode_rgb(image, size)?;
    let part = image::imageops::crop_imm(
        &rgb,
        rect.x as u32,
        rect.y as u32,
        rect.w as u32,
        rect.h as u32,
    )
    .to_image();
    let mut png = Vec::new();
    part.write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(ServiceError::internal)?;
    Ok(png)
}

/// Checks `rect` lies inside a `width` x `height` frame, naming `box` when it does not.
fn inside_frame(rect: SampleBox, (width, height): (u32, u32)) -> ServiceResult<PixelRect> {
    let inside = rect.x >= 0
        && rect.y >= 0
        && rect.x.saturating_add(rect.width) <= i64::from(width)
        && rect.y.saturating_add(rect.height) <= i64::from(height);
    if !inside {
        return Err(ServiceError::invalid(format!(
            "box: {}x{} at ({}, {}) is not inside the frame's {width}x{height} image",
            rect.width, rect.height, rect.x, rect.y
        )));
    }
    Ok(PixelRect::new(
        rect.x as i32,
        rect.y as i32,
        rect.width as i32,
        rect.height as i32,
    ))
}

/// Cuts `rect` (already checked for a positive size) out of a kept frame of `camera_id` and
/// stores it as the object's sample under `label`; returns the object's sample counts.
pub async fn sample_from_frame(
    state: &AppState,
    camera_id: i64,
    frame_id: i64,
    object_id: i64,
    label: SampleLabel,
    rect: SampleBox,
) -> ServiceResult<SampleCounts> {
    let camera = lookup::existing_camera(state, camera_id).await?;
    if state.store.frame(camera_id, frame_id).await?.is_none() {
        return Err(ServiceError::not_found("frame", frame_id));
    }
    let object = lookup::existing_object(state, object_id).await?;
    if object.site_id != camera.site_id {
        return Err(ServiceError::invalid(format!(
            "object: object {object_id} is on site {}, camera {camera_id} on site {}",
            object.site_id, camera.site_id
        )));
    }
    let size = (camera.width, camera.height);
    let rect = inside_frame(rect, size)?;
    let image = state.vision.image(camera_id, frame_id).ok_or_else(|| {
        ServiceError::invalid(format!(
            "frame: the images of frame {frame_id} are gone (only the latest \
             {IMAGES_KEPT_PER_CAMERA} of a camera are kept); draw on a newer frame"
        ))
    })?;
    let crop = tokio::task::spawn_blocking(move || crop_png(&image, size, rect)).await??;
    detectors::add_samples(
        state,
        object_id,
        label,
        SampleOrigin::Drawn,
        vec![Bytes::from(crop)],
    )
    .await
}

fn proposal_view(stored: crate::store::StoredProposal) -> ProposalView {
    let [x, y, width, height] = stored.rect;
    ProposalView {
        image_url: format!(
            "/api/v1/objects/{}/proposals/{}/image",
            stored.object_id, stored.id
        ),
        id: stored.id,
        object_id: stored.object_id,
        camera_id: stored.camera_id,
        frame_id: stored.frame_id,
        view: stored.view,
        rect: SampleBox {
            x,
            y,
            width,
            height,
        },
        captured_at: stored.captured_at,
        created_at: stored.created_at,
    }
}

/// The object's pending proposals, newest first.
pub async fn proposals(state: &AppState, object_id: i64) -> ServiceResult<Vec<ProposalView>> {
    lookup::existing_object(state, object_id).await?;
    Ok(state
        .store
        .proposals(object_id)
        .await?
        .into_iter()
        .map(proposal_view)
        .collect())
}

/// One of the object's proposals and its crop (PNG).
async fn existing_proposal(
    state: &AppState,
    object_id: i64,
    proposal_id: i64,
) -> ServiceResult<(crate::store::StoredProposal, Vec<u8>)> {
    lookup::existing_object(state, object_id).await?;
    state
        .store
        .proposal(object_id, proposal_id)
        .await?
        .ok_or_else(|| ServiceError::not_found("proposal", proposal_id))
}

/// The crop of one of the object's proposals, PNG.
pub async fn proposal_image(
    state: &AppState,
    object_id: i64,
    proposal_id: i64,
) -> ServiceResult<Vec<u8>> {
    Ok(existing_proposal(state, object_id, proposal_id).await?.1)
}

/// Stores a proposal as the object's positive, under `view` or the one it suggested, and
/// removes it; returns the object's sample counts. Claimed before it is stored, so two clicks
/// store it once.
pub async fn accept(
    state: &AppState,
    object_id: i64,
    proposal_id: i64,
    view: Option<ProposedView>,
) -> ServiceResult<SampleCounts> {
    let (stored, image) = existing_proposal(state, object_id, proposal_id).await?;
    if !state.store.delete_proposal(object_id, proposal_id).await? {
        return Err(ServiceError::not_found("proposal", proposal_id));
    }
    let label = positive_label(view.unwrap_or(stored.view));
    detectors::add_samples(
        state,
        object_id,
        label,
        SampleOrigin::Proposal,
        vec![Bytes::from(image)],
    )
    .await
}

/// Rejects (deletes) one of the object's proposals.
pub async fn reject(state: &AppState, object_id: i64, proposal_id: i64) -> ServiceResult<()> {
    lookup::existing_object(state, object_id).await?;
    if !state.store.delete_proposal(object_id, proposal_id).await? {
        return Err(ServiceError::not_found("proposal", proposal_id));
    }
    Ok(())
}

/// What a processed frame teaches, for each target whose RFID fix was confident: a proposal
/// when its search region held exactly one object of its size, or the whole frame as a
/// negative when the fix put the object out of view. Paced per object
/// ([`PROPOSAL_INTERVAL_MS`], [`NEGATIVE_INTERVAL_MS`]); a lesson that cannot be stored is
/// logged, never the frame's failure.
pub async fn learn_from_frame(
    state: &AppState,
    camera: &StoredCamera,
    frame_id: i64,
    captured_at: DateTime<Utc>,
    rgb: &Bytes,
    targets: &[TeachingTarget],
    regions: &[SearchRegion],
) {
    let Ok(model) = camera.model() else {
        return;
    };
    let at_ms = captured_at.timestamp_millis();
    for target in targets {
        let (Some(prior), Some(heard_ms)) = (target.rfid, target.heard_ms) else {
            continue;
        };
        if !teaching::rfid_confident(prior.error_m, at_ms - heard_ms) {
            continue;
        }
        let object_id = target.object_id;
        let region = regions.iter().find(|r| r.object_id == object_id);
        let lesson = if let Some(region) = region {
            let Some(proposal) =
                teaching::proposal(region, target.window, (camera.width, camera.height))
            else {
                continue;
            };
            if !state
                .teaching
                .try_take(object_id, Lesson::Proposal, at_ms, PROPOSAL_INTERVAL_MS)
            {
                continue;
            }
            (
                Lesson::Proposal,
                propose(
                    state,
                    camera,
                    frame_id,
                    captured_at,
                    rgb,
                    object_id,
                    proposal,
                )
                .await,
            )
        } else if teaching::out_of_view(&model, &prior, target.delta_m, target.height_m) {
            if !state
                .teaching
                .try_take(object_id, Lesson::Negative, at_ms, NEGATIVE_INTERVAL_MS)
            {
                continue;
            }
            (Lesson::Negative, negative(state, object_id, rgb).await)
        } else {
            continue;
        };
        if let (kind, Err(error)) = lesson {
            state.teaching.give_back(object_id, kind, at_ms);
            tracing::warn!(frame = frame_id, object = object_id, lesson = ?kind, error = %error,
                "a frame's lesson could not be stored");
        }
    }
}

/// Crops a proposal out of the frame and stores it with its crop.
async fn propose(
    state: &AppState,
    camera: &StoredCamera,
    frame_id: i64,
    captured_at: DateTime<Utc>,
    rgb: &Bytes,
    object_id: i64,
    proposal: teaching::Proposal,
) -> ServiceResult<()> {
    let (image, size, rect) = (rgb.clone(), (camera.width, camera.height), proposal.rect);
    let crop = tokio::task::spawn_blocking(move || crop_png(&image, size, rect)).await??;
    state
        .store
        .add_proposal(&NewProposal {
            object_id,
            camera_id: camera.id,
            frame_id,
            view: proposal.view,
            rect: [rect.x, rect.y, rect.w, rect.h].map(i64::from),
            image: crop,
            captured_at,
        })
        .await?;
    Ok(())
}

/// Stores the whole frame as the object's negative, unless it has its fill of them.
async fn negative(state: &AppState, object_id: i64, rgb: &Bytes) -> ServiceResult<()> {
    let counts = state.store.sample_counts(object_id).await?;
    if counts.from_frames.heard_elsewhere >= MAX_FRAME_NEGATIVES_PER_OBJECT {
        return Ok(());
    }
    detectors::add_samples(
        state,
        object_id,
        SampleLabel::Negative,
        SampleOrigin::HeardElsewhere,
        vec![rgb.clone()],
    )
    .await?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_must_lie_inside_the_frame() {
        let size = (640, 480);
        let inside = SampleBox {
            x: 600,
            y: 400,
            width: 40,
            height: 80,
        };
        assert_eq!(
            inside_frame(inside, size).unwrap(),
            PixelRect::new(600, 400, 40, 80)
        );
        for outside in [
            SampleBox { x: 601, ..inside },
            SampleBox { y: -1, ..inside },
            SampleBox {
                x: i64::MAX,
                ..inside
            },
        ] {
            let error = inside_frame(outside, size).unwrap_err().to_string();
            assert!(error.starts_with("box: "), "{error}");
        }
    }

    #[test]
    fn a_crop_is_the_png_of_the_box() {
        let rgb = image::RgbImage::from_fn(20, 10, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let mut png = Vec::new();
        rgb.write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let crop = crop_png(&png, (20, 10), PixelRect::new(5, 2, 6, 4)).unwrap();
        let back = image::load_from_memory(&crop).unwrap().to_rgb8();
        assert_eq!(back.dimensions(), (6, 4));
        assert_eq!(back.get_pixel(0, 0).0, [5, 2, 7]);
        assert_eq!(back.get_pixel(5, 3).0, [10, 5, 7]);
    }
}
