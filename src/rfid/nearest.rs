//! The k nearest of a stream of scored points, kept in a bounded max-heap: one pass over the
//! survey (or the field's cells), no full sort, and ties broken by index so that any scan order
//! gives the same answer.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::LocateError;
use super::distance::Distance;

/// A candidate ordered by (distance, index): the deterministic tie-break.
#[derive(Clone, Copy, Debug)]
pub(super) struct Candidate {
    pub(super) distance: f64,
    pub(super) index: usize,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        self.distance
            .total_cmp(&other.distance)
            .then(self.index.cmp(&other.index))
    }
}

/// Collects the `k` nearest candidates offered to it.
pub(super) struct KNearest {
    k: usize,
    heap: BinaryHeap<Candidate>,
    considered: usize,
    /// The most readers any refused point shared with the query, for the error.
    best_shared: usize,
}

impl KNearest {
    pub(super) fn new(k: usize) -> Self {
        Self {
            k,
            heap: BinaryHeap::with_capacity(k),
            considered: 0,
            best_shared: 0,
        }
    }

    /// Considers point `index` at `distance`.
    pub(super) fn offer(&mut self, index: usize, distance: Distance) {
        self.considered += 1;
        let distance = match distance {
            Distance::Candidate(distance) => distance,
            Distance::TooFewShared(shared) => {
                self.best_shared = self.best_shared.max(shared);
                return;
            }
        };
        let candidate = Candidate { distance, index };
        if self.heap.len() < self.k {
            self.heap.push(candidate);
        } else if let Some(mut worst) = self.heap.peek_mut() {
            if candidate < *worst {
                *worst = candidate;
            }
        }
    }

    /// The nearest first; `EmptySurvey` when nothing was offered, and `TooFewSharedReaders`
    /// (with the `needed` count) when every point was refused.
    pub(super) fn into_sorted(self, needed: usize) -> Result<Vec<Candidate>, LocateError> {
        if self.considered == 0 {
            return Err(LocateError::EmptySurvey);
        }
        if self.heap.is_empty() {
            return Err(LocateError::TooFewSharedReaders {
                shared: self.best_shared,
                needed,
            });
        }
        Ok(self.heap.into_sorted_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_k_smallest_with_ties_by_index_in_any_order() {
        let distances = [5.0, 1.0, 3.0, 1.0, 9.0, 3.0, 0.5];
        let mut forward = KNearest::new(3);
        for (i, &d) in distances.iter().enumerate() {
            forward.offer(i, Distance::Candidate(d));
        }
        let mut backward = KNearest::new(3);
        for (i, &d) in distances.iter().enumerate().rev() {
            backward.offer(i, Distance::Candidate(d));
        }
        let indices = |nearest: KNearest| -> Vec<usize> {
            nearest
                .into_sorted(1)
                .unwrap()
                .iter()
                .map(|c| c.index)
                .collect()
        };
        assert_eq!(indices(forward), vec![6, 1, 3]);
        assert_eq!(indices(backward), vec![6, 1, 3]);
    }

    #[test]
    fn refusals_are_reported_with_the_best_share() {
        let mut nearest = KNearest::new(2);
        nearest.offer(0, Distance::TooFewShared(1));
        nearest.offer(1, Distance::TooFewShared(2));
        assert!(matches!(
            nearest.into_sorted(3),
            Err(LocateError::TooFewSharedReaders {
                shared: 2,
                needed: 3
            })
        ));
        assert!(matches!(
            KNearest::new(2).into_sorted(1),
            Err(LocateError::EmptySurvey)
        ));
    }
}
