//! Timestamps as the store keeps them: to the microsecond, which is all PostgreSQL's
//! `timestamptz` holds. SQLite could keep nanoseconds, but then a time would read back
//! differently on the two backends; cut to microseconds on both, it reads back as written.

use chrono::{DateTime, SubsecRound, Utc};

/// `time` as it will read back from either backend.
pub(super) fn stored(time: DateTime<Utc>) -> DateTime<Utc> {
    time.trunc_subsecs(6)
}

/// The current time, as it will read back.
pub(super) fn now() -> DateTime<Utc> {
    stored(Utc::now())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nanoseconds_are_cut_to_microseconds() {
        let time = DateTime::parse_from_rfc3339("2026-03-04T05:06:07.123456789Z")
            .unwrap()
            .with_timezone(&Utc);
        assert_eq!(
            stored(time).to_rfc3339(),
            "2026-03-04T05:06:07.123456+00:00"
        );
        assert_eq!(now().timestamp_subsec_nanos() % 1000, 0);
    }

    #[test]
    fn a_time_before_1970_is_cut_towards_the_earlier_microsecond_too() {
        let time = DateTime::parse_from_rfc3339("1969-12-31T23:59:59.999999999Z")
            .unwrap()
            .with_timezone(&Utc);
        assert_eq!(
            stored(time).to_rfc3339(),
            "1969-12-31T23:59:59.999999+00:00"
        );
    }
}
