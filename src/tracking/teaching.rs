//! How often live frames may teach each object: at most one proposal and one negative frame per
//! object per interval of frame time, so a camera filming one still scene all day cannot flood
//! the operator or the store. Kept in memory: a restart only allows one more of each.

use std::collections::HashMap;
use std::sync::Mutex;

use super::lock;

/// What a frame teaches an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Lesson {
    /// A crop proposed as a positive.
    Proposal,
    /// The whole frame as a negative, the tag being heard elsewhere.
    Negative,
}

/// The frame time of each object's last lesson of each kind.
#[derive(Debug, Default)]
pub struct TeachingPace {
    last_ms: Mutex<HashMap<(i64, Lesson), i64>>,
}

impl TeachingPace {
    /// Takes the object's turn for `lesson` at frame time `at_ms` when none was taken within
    /// `interval_ms` of it (either side: replays may go back in time); false otherwise.
    pub fn try_take(&self, object_id: i64, lesson: Lesson, at_ms: i64, interval_ms: i64) -> bool {
        let mut last = lock(&self.last_ms);
        match last.get(&(object_id, lesson)) {
            Some(&then) if (at_ms - then).abs() < interval_ms => false,
            _ => {
                last.insert((object_id, lesson), at_ms);
                true
            }
        }
    }

    /// Gives a turn back (its lesson could not be stored), so the next frame may try again.
    pub fn give_back(&self, object_id: i64, lesson: Lesson, at_ms: i64) {
        let mut last = lock(&self.last_ms);
        if last.get(&(object_id, lesson)) == Some(&at_ms) {
            last.remove(&(object_id, lesson));
        }
    }

    /// Forgets a deleted object.
    pub fn forget(&self, object_id: i64) {
        lock(&self.last_ms).retain(|(id, _), _| *id != object_id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_lesson_of_each_kind_per_interval_per_object() {
        let pace = TeachingPace::default();
        assert!(pace.try_take(1, Lesson::Negative, 0, 60_000));
        assert!(!pace.try_take(1, Lesson::Negative, 59_999, 60_000));
        assert!(
            !pace.try_take(1, Lesson::Negative, -59_999, 60_000),
            "a replay"
        );
        assert!(
            pace.try_take(1, Lesson::Proposal, 1, 60_000),
            "another kind"
        );
        assert!(
            pace.try_take(2, Lesson::Negative, 1, 60_000),
            "another object"
        );
        assert!(pace.try_take(1, Lesson::Negative, 60_000, 60_000));
        pace.give_back(1, Lesson::Negative, 60_000);
        assert!(pace.try_take(1, Lesson::Negative, 60_001, 60_000));
        pace.forget(1);
        assert!(pace.try_take(1, Lesson::Negative, 60_002, 60_000));
    }
}
