//! The vision side of live tracking: the bounded worker pool that runs frames and training,
//! each object's newest detector, and the latest image per camera for the dashboard.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use bytes::Bytes;
use tokio::sync::oneshot;

use super::lock;
use super::pool::{QueueFull, WorkerPool};
use crate::fusion::pipeline::{
    self, FrameData, FrameOutcome, Mode, ObjectDetector, PipelineOptions, RfidPrior, Scratch,
    Target,
};
use crate::geometry::{Camera, DepthView};
use crate::vision::codec::{self, DecodeError};
use crate::vision::depth::ObjectSize;
use crate::vision::{ImageRef, VisionError};

/// Frames waiting per worker beyond the one it runs: at 30 fps and ~5 ms a frame a queue this
/// long is never full unless the workers are swamped, and then 503 tells the sender to slow down.
pub const QUEUE_PER_WORKER: usize = 4;
/// Images kept per camera for GET …/frames/{frame}/rgb.
pub const IMAGES_KEPT_PER_CAMERA: usize = 8;

/// A target as a worker needs it: owned, so the job can outlive the request.
#[derive(Debug, Clone)]
pub struct OwnedTarget {
    pub object_id: i64,
    pub size: ObjectSize,
    pub rfid: Option<RfidPrior>,
    pub delta_m: f64,
    pub detector: Option<Arc<ObjectDetector>>,
}

/// An uploaded frame, still encoded.
pub struct FrameJob {
    pub camera: Camera,
    pub depth_scale_m: f64,
    pub rgb: Bytes,
    pub depth: Option<Bytes>,
    pub mode: Mode,
    pub targets: Vec<OwnedTarget>,
}

#[derive(Debug, Clone, Default)]
pub struct FrameComputed {
    pub outcome: FrameOutcome,
    pub decode_ms: f64,
    pub total_ms: f64,
}

/// Why a frame job gave no result.
#[derive(Debug, thiserror::Error)]
pub enum FrameJobError {
    #[error(transparent)]
    Decode(#[from] DecodeError),
    #[error("the pipeline failed: {0}")]
    Vision(#[from] VisionError),
    #[error("the depth image does not fit the camera: {0}")]
    Geometry(#[from] crate::geometry::GeometryError),
    #[error("the worker stopped before finishing")]
    WorkerGone,
}

/// Two answers from a worker: once the images decoded (or not), then the result.
pub struct FrameTicket {
    pub decoded: oneshot::Receiver<Result<(), DecodeError>>,
    pub done: oneshot::Receiver<Result<FrameComputed, FrameJobError>>,
}

pub struct VisionWorkers {
    pool: WorkerPool<Scratch>,
    detectors: Mutex<HashMap<i64, Option<Arc<ObjectDetector>>>>,
    images: Mutex<HashMap<i64, Vec<(i64, Bytes)>>>,
}

impl VisionWorkers {
    pub fn new(workers: usize, queue_per_worker: usize) -> Self {
        Self {
            pool: WorkerPool::new(workers, workers.max(1) * queue_per_worker),
            detectors: Mutex::default(),
            images: Mutex::default(),
        }
    }

    /// Queues a frame, or refuses when the queue is full.
    pub fn submit_frame(&self, job: FrameJob) -> Result<FrameTicket, QueueFull> {
        let (decoded_tx, decoded) = oneshot::channel();
        let (done_tx, done) = oneshot::channel();
        self.pool.try_submit(move |scratch: &mut Scratch| {
            let _ = done_tx.send(run_frame(job, decoded_tx, scratch));
        })?;
        Ok(FrameTicket { decoded, done })
    }

    /// Runs any CPU-heavy closure (detector training) on the pool.
    pub fn submit<T: Send + 'static>(
        &self,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<oneshot::Receiver<T>, QueueFull> {
        let (tx, rx) = oneshot::channel();
        self.pool.try_submit(move |_: &mut Scratch| {
            let _ = tx.send(work());
        })?;
        Ok(rx)
    }

    /// The cached detector of an object: `None` inside means "known to have none".
    pub fn cached_detector(&self, object_id: i64) -> Option<Option<Arc<ObjectDetector>>> {
        lock(&self.detectors).get(&object_id).cloned()
    }

    pub fn cache_detector(&self, object_id: i64, detector: Option<Arc<ObjectDetector>>) {
        lock(&self.detectors).insert(object_id, detector);
    }

    /// Keeps the uploaded image of a frame for the dashboard, dropping the oldest.
    pub fn keep_image(&self, camera_id: i64, frame_id: i64, image: Bytes) {
        let mut images = lock(&self.images);
        let kept = images.entry(camera_id).or_default();
        kept.push((frame_id, image));
        if kept.len() > IMAGES_KEPT_PER_CAMERA {
            kept.remove(0);
        }
    }

    pub fn image(&self, camera_id: i64, frame_id: i64) -> Option<Bytes> {
        lock(&self.images)
            .get(&camera_id)?
            .iter()
            .find(|(id, _)| *id == frame_id)
            .map(|(_, b)| b.clone())
    }
}

fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

fn run_frame(
    job: FrameJob,
    decoded: oneshot::Sender<Result<(), DecodeError>>,
    scratch: &mut Scratch,
) -> Result<FrameComputed, FrameJobError> {
    let started = Instant::now();
    let size = (job.camera.width, job.camera.height);
    let images = codec::decode_rgb(&job.rgb, size).and_then(|rgb| {
        Ok((
            rgb,
            job.depth
                .as_deref()
                .map(|d| codec::decode_depth(d, size))
                .transpose()?,
        ))
    });
    let (rgb, depth) = match images {
        Ok(images) => {
            let _ = decoded.send(Ok(()));
            images
        }
        Err(error) => {
            let _ = decoded.send(Err(error.clone()));
            return Err(error.into());
        }
    };
    let decode_ms = elapsed_ms(started);
    let rgb_view = ImageRef::new(size.0 as usize, size.1 as usize, 3, rgb.as_raw())?;
    let depth_view = match &depth {
        Some(depth) => Some(DepthView::new(size.0, size.1, depth, job.depth_scale_m)?),
        None => None,
    };
    let targets: Vec<Target<'_>> = job
        .targets
        .iter()
        .map(|t| Target {
            object_id: t.object_id,
            size: t.size,
            rfid: t.rfid,
            delta_m: t.delta_m,
            detector: t.detector.as_deref(),
        })
        .collect();
    let frame = FrameData {
        rgb: rgb_view,
        depth: depth_view,
    };
    let outcome = pipeline::process_frame(
        &job.camera,
        &frame,
        &targets,
        job.mode,
        &PipelineOptions::default(),
        scratch,
    )?;
    Ok(FrameComputed {
        outcome,
        decode_ms,
        total_ms: elapsed_ms(started),
    })
}
