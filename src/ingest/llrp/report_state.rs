//! Per-connection report state: LLRP 1.0.1 section 13.2.3 lets a reader omit an enabled field
//! whose value equals the last one it reported, so a client must carry the last AntennaID,
//! PeakRSSI, ChannelIndex and timestamp forward. One `ReportState` per connection; a new
//! connection starts empty.

use super::LlrpError;
use super::reader_message::{Epc, TagReport};
use super::types::{IMPINJ_DOPPLER_UNITS_PER_HZ, IMPINJ_PHASE_UNITS_PER_TURN};

/// One tag sighting with every field resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct TagRead {
    pub epc: Epc,
    pub antenna_id: u16,
    /// Impinj's centi-dBm value when sent, else PeakRSSI's whole dBm.
    pub rssi_dbm: f64,
    /// LastSeen, else FirstSeen, in UTC microseconds; `None` if the reader never sent one (the
    /// caller then stamps the read with its own clock).
    pub timestamp_utc_us: Option<u64>,
    pub channel_index: Option<u16>,
    /// How many sightings the reader merged into this one (TagSeenCount, 1 if absent).
    pub seen_count: u16,
    /// Impinj's RF phase angle in radians, [0, 2π); per read, never carried forward.
    pub phase_rad: Option<f64>,
    /// Impinj's Doppler frequency in hertz; per read, never carried forward.
    pub doppler_hz: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReportState {
    antenna_id: Option<u16>,
    rssi_dbm: Option<f64>,
    channel_index: Option<u16>,
    timestamp_utc_us: Option<u64>,
}

impl ReportState {
    /// Fills the absent fields of `report` from earlier reports and remembers its own. Fails
    /// when a field needed for a read (AntennaID, RSSI) was never sent on this connection.
    pub fn resolve(&mut self, report: &TagReport) -> Result<TagRead, LlrpError> {
        let rssi_dbm = report
            .impinj_peak_rssi_cdbm
            .map(|cdbm| f64::from(cdbm) / 100.0)
            .or(report.peak_rssi_dbm.map(f64::from));
        remember(&mut self.antenna_id, report.antenna_id);
        remember(&mut self.rssi_dbm, rssi_dbm);
        remember(&mut self.channel_index, report.channel_index);
        remember(
            &mut self.timestamp_utc_us,
            report.last_seen_utc_us.or(report.first_seen_utc_us),
        );
        Ok(TagRead {
            epc: report.epc.clone(),
            antenna_id: self
                .antenna_id
                .ok_or(LlrpError::MissingField { field: "AntennaID" })?,
            rssi_dbm: self
                .rssi_dbm
                .ok_or(LlrpError::MissingField { field: "PeakRSSI" })?,
            timestamp_utc_us: self.timestamp_utc_us,
            channel_index: self.channel_index,
            seen_count: report.tag_seen_count.unwrap_or(1),
            phase_rad: report.impinj_phase_angle.map(|units| {
                (f64::from(units) / IMPINJ_PHASE_UNITS_PER_TURN).fract() * std::f64::consts::TAU
            }),
            doppler_hz: report
                .impinj_doppler
                .map(|units| f64::from(units) / IMPINJ_DOPPLER_UNITS_PER_HZ),
        })
    }
}

fn remember<T>(slot: &mut Option<T>, value: Option<T>) {
    if value.is_some() {
        *slot = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(
        antenna_id: Option<u16>,
        peak_rssi_dbm: Option<i8>,
        impinj: Option<i16>,
    ) -> TagReport {
        TagReport {
            antenna_id,
            peak_rssi_dbm,
            impinj_peak_rssi_cdbm: impinj,
            ..TagReport::new(Epc::from_bytes(&[0xE2, 0x00]))
        }
    }

    #[test]
    fn absent_fields_take_the_last_value() {
        let mut state = ReportState::default();
        // (antenna, PeakRSSI, Impinj cdBm) -> expected (antenna, rssi): LLRP 13.2.3.
        let cases = [
            ((Some(1), Some(-60), None), (1, -60.0)),
            ((None, None, None), (1, -60.0)),
            ((Some(2), None, None), (2, -60.0)),
            ((None, Some(-71), None), (2, -71.0)),
            // Impinj's value wins over PeakRSSI: -7125 cdBm = -71.25 dBm.
            ((None, Some(-71), Some(-7125)), (2, -71.25)),
            ((None, None, None), (2, -71.25)),
        ];
        for ((antenna, peak, impinj), (expected_antenna, expected_rssi)) in cases {
            let read = state.resolve(&report(antenna, peak, impinj)).unwrap();
            assert_eq!(
                (read.antenna_id, read.rssi_dbm),
                (expected_antenna, expected_rssi)
            );
        }
    }

    #[test]
    fn a_field_never_sent_is_an_error_not_a_guess() {
        let mut state = ReportState::default();
        assert_eq!(
            state.resolve(&report(None, Some(-60), None)),
            Err(LlrpError::MissingField { field: "AntennaID" })
        );
        // The RSSI of the failed read is remembered, so an antenna now completes the pair.
        assert_eq!(
            state
                .resolve(&report(Some(1), None, None))
                .map(|r| r.rssi_dbm),
            Ok(-60.0)
        );
        let mut fresh = ReportState::default();
        assert_eq!(
            fresh.resolve(&report(Some(1), None, None)),
            Err(LlrpError::MissingField { field: "PeakRSSI" })
        );
    }

    #[test]
    fn timestamps_prefer_last_seen_and_carry_forward() {
        let mut state = ReportState::default();
        let mut first = report(Some(1), Some(-60), None);
        first.first_seen_utc_us = Some(100);
        assert_eq!(state.resolve(&first).unwrap().timestamp_utc_us, Some(100));
        let mut both = first.clone();
        both.last_seen_utc_us = Some(250);
        assert_eq!(state.resolve(&both).unwrap().timestamp_utc_us, Some(250));
        let none = report(None, None, None);
        let read = state.resolve(&none).unwrap();
        assert_eq!((read.timestamp_utc_us, read.seen_count), (Some(250), 1));
    }

    #[test]
    fn impinj_phase_and_doppler_are_converted_per_read() {
        let mut state = ReportState::default();
        let mut moving = report(Some(1), Some(-60), None);
        moving.impinj_phase_angle = Some(1024);
        moving.impinj_doppler = Some(-40);
        let read = state.resolve(&moving).unwrap();
        assert!((read.phase_rad.unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(read.doppler_hz, Some(-2.5));
        let next = state.resolve(&report(None, None, None)).unwrap();
        assert_eq!((next.phase_rad, next.doppler_hz), (None, None));
    }
}
