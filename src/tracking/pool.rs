//! A bounded pool of worker threads for CPU-heavy frames and training, fed by a bounded queue.
//!
//! Part of the shell, not the fusion core: it owns threads and a queue. Each worker owns a scratch value (buffers reused across frames) that its jobs borrow, so a
//! frame allocates once per worker rather than once per request. A full queue is refused at
//! once instead of growing: the HTTP layer turns that into 503 with Retry-After.

use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

type Job<S> = Box<dyn FnOnce(&mut S) + Send + 'static>;

/// The queue was full; the job was not taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("all {workers} workers are busy and {queued} frames are queued")]
pub struct QueueFull {
    pub workers: usize,
    pub queued: usize,
}

pub struct WorkerPool<S> {
    sender: Option<SyncSender<Job<S>>>,
    workers: Vec<JoinHandle<()>>,
    capacity: usize,
}

impl<S: Default + 'static> WorkerPool<S> {
    /// `workers` threads (at least one) sharing a queue of `queue_capacity` waiting jobs.
    pub fn new(workers: usize, queue_capacity: usize) -> Self {
        let workers = workers.max(1);
        let (sender, receiver) = mpsc::sync_channel::<Job<S>>(queue_capacity);
        let receiver = Arc::new(Mutex::new(receiver));
        let handles = (0..workers)
            .map(|index| {
                let receiver = Arc::clone(&receiver);
                std::thread::Builder::new()
                    .name(format!("tagsight-worker-{index}"))
                    .spawn(move || {
                        let mut scratch = S::default();
                        loop {
                            let job = {
                                let receiver = receiver.lock().unwrap_or_else(|p| p.into_inner());
                                receiver.recv()
                            };
                            let Ok(job) = job else { break };
                            job(&mut scratch);
                        }
                    })
                    .expect("the OS starts a worker thread")
            })
            .collect();
        Self {
            sender: Some(sender),
            workers: handles,
            capacity: queue_capacity,
        }
    }
}

impl<S> WorkerPool<S> {
    /// Queues `job`, or refuses at once when every worker is busy and the queue is full.
    pub fn try_submit(&self, job: impl FnOnce(&mut S) + Send + 'static) -> Result<(), QueueFull> {
        let sender = self
            .sender
            .as_ref()
            .expect("the pool is running until dropped");
        sender.try_send(Box::new(job)).map_err(
            |(TrySendError::Full(_) | TrySendError::Disconnected(_))| QueueFull {
                workers: self.workers.len(),
                queued: self.capacity,
            },
        )
    }
}

impl<S> Drop for WorkerPool<S> {
    /// Lets queued jobs finish, then joins the workers.
    fn drop(&mut self) {
        self.sender.take();
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Barrier;
    use std::sync::mpsc::channel;

    #[test]
    fn jobs_run_with_their_worker_scratch() {
        let pool: WorkerPool<Vec<u8>> = WorkerPool::new(2, 4);
        let (done, results) = channel();
        for i in 0..4u8 {
            let done = done.clone();
            pool.try_submit(move |scratch: &mut Vec<u8>| {
                scratch.push(i);
                done.send(i).unwrap();
            })
            .unwrap();
        }
        let mut seen: Vec<u8> = (0..4).map(|_| results.recv().unwrap()).collect();
        seen.sort_unstable();
        assert_eq!(seen, [0, 1, 2, 3]);
    }

    #[test]
    fn a_full_queue_refuses_instead_of_growing() {
        let pool: WorkerPool<()> = WorkerPool::new(1, 1);
        let gate = Arc::new(Barrier::new(2));
        let started = Arc::new(Barrier::new(2));
        {
            let (gate, started) = (gate.clone(), started.clone());
            pool.try_submit(move |_| {
                started.wait();
                gate.wait();
            })
            .unwrap();
        }
        started.wait(); // the worker is busy
        pool.try_submit(|_| {}).unwrap(); // one waits in the queue
        let refused = pool.try_submit(|_| {}).unwrap_err();
        assert_eq!(
            refused,
            QueueFull {
                workers: 1,
                queued: 1
            }
        );
        gate.wait();
    }
}
