//! Where a site's floor lies and where its reader antennas stand.

use crate::sim::rssi::AntennaPose;

/// The paper's floor: 4.8 m x 2.4 m (section IV.A). x runs along the 4.8 m side.
pub const PAPER_FLOOR_WIDTH_M: f64 = 4.8;
pub const PAPER_FLOOR_LENGTH_M: f64 = 2.4;

/// "Each is mounted on a frame of height 1.0m" (paper, section IV.A).
pub const PAPER_ANTENNA_HEIGHT_M: f64 = 1.0;

/// Assumed: the antenna frames stand just outside the floor's edge; the paper does not give
/// their positions.
pub const ANTENNA_SETBACK_M: f64 = 0.2;

/// Reads per second per reader; real readers do roughly 50-130 (READERS.md).
pub const READ_RATE_PER_S: f64 = 100.0;

/// The surveyed rectangle, from the world origin at one corner: x along `width_m`, y along
/// `length_m`, z up with the floor at z = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    pub width_m: f64,
    pub length_m: f64,
}

impl Floor {
    pub fn paper() -> Self {
        Self {
            width_m: PAPER_FLOOR_WIDTH_M,
            length_m: PAPER_FLOOR_LENGTH_M,
        }
    }
}

/// One reader antenna; each has its own propagation and read rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimReader {
    pub name: String,
    pub antenna: AntennaPose,
    pub read_rate_per_s: f64,
}

/// Where antennas stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReaderLayout {
    /// Assumed reading of the paper's section IV.B: both antennas on one long side (y = 0), at
    /// a quarter and three quarters of its length, so the corners of the far side are the worst
    /// covered, as the paper reports. Two antennas in a line see no mirror ambiguity inside the
    /// floor (the mirror image of a point lies behind them).
    Paper,
    /// The paper's case 4: two antennas facing each other across the short sides.
    Opposite,
    /// The paper's suggestion: one antenna at the middle of each side.
    FourSides,
}

impl ReaderLayout {
    /// Antennas on frames at the paper's 1.0 m, set back from their side and aimed straight
    /// across the floor, at its middle line at tag height (the usual mounting, square to the
    /// side).
    pub fn readers(self, floor: &Floor, tag_height_m: f64) -> Vec<SimReader> {
        let (w, l) = (floor.width_m, floor.length_m);
        let s = ANTENNA_SETBACK_M;
        // (antenna x, y; aim x, y)
        let on_near_long = |x: f64| ([x, -s], [x, l / 2.0]);
        let on_far_long = |x: f64| ([x, l + s], [x, l / 2.0]);
        let on_near_short = |y: f64| ([-s, y], [w / 2.0, y]);
        let on_far_short = |y: f64| ([w + s, y], [w / 2.0, y]);
        let spots = match self {
            ReaderLayout::Paper => vec![on_near_long(w / 4.0), on_near_long(3.0 * w / 4.0)],
            ReaderLayout::Opposite => vec![on_near_short(l / 2.0), on_far_short(l / 2.0)],
            ReaderLayout::FourSides => vec![
                on_near_short(l / 2.0),
                on_near_long(w / 2.0),
                on_far_short(l / 2.0),
                on_far_long(w / 2.0),
            ],
        };
        spots
            .into_iter()
            .enumerate()
            .map(|(index, ([x, y], [aim_x, aim_y]))| SimReader {
                name: format!("antenna-{}", index + 1),
                antenna: AntennaPose::aimed_at(
                    [x, y, PAPER_ANTENNA_HEIGHT_M],
                    [aim_x, aim_y, tag_height_m],
                ),
                read_rate_per_s: READ_RATE_PER_S,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::room::SimSite;
    use super::*;
    use crate::sim::rssi::{norm, sub};

    #[test]
    fn layouts_place_antennas_on_frames_aimed_at_the_floor() {
        let cases = [
            (ReaderLayout::Paper, 2),
            (ReaderLayout::Opposite, 2),
            (ReaderLayout::FourSides, 4),
        ];
        for (layout, count) in cases {
            let site = SimSite::with_layout(layout, 1);
            assert_eq!(site.readers().len(), count, "{layout:?}");
            for reader in site.readers() {
                assert_eq!(reader.antenna.position_m[2], PAPER_ANTENNA_HEIGHT_M);
                // Square to its side: the boresight is along x or along y, tilted down to the
                // tag height at the middle line.
                let [bx, by, bz] = reader.antenna.boresight;
                assert!(
                    bx == 0.0 || by == 0.0,
                    "{layout:?} {}: {:?}",
                    reader.name,
                    reader.antenna
                );
                assert!(bz < 0.0);
            }
        }
        // Paper: at a quarter and three quarters of the y = 0 side.
        let paper = SimSite::paper(1);
        let expected = [
            [1.2, -ANTENNA_SETBACK_M, 1.0],
            [3.6, -ANTENNA_SETBACK_M, 1.0],
        ];
        for (reader, expected) in paper.readers().iter().zip(expected) {
            let error = norm(sub(reader.antenna.position_m, expected));
            assert!(
                error < 1e-12,
                "{} at {:?}",
                reader.name,
                reader.antenna.position_m
            );
        }
        let opposite = SimSite::with_layout(ReaderLayout::Opposite, 1);
        assert_eq!(
            opposite.readers()[0].antenna.position_m[0],
            -ANTENNA_SETBACK_M
        );
        assert_eq!(
            opposite.readers()[1].antenna.position_m[0],
            PAPER_FLOOR_WIDTH_M + ANTENNA_SETBACK_M
        );
    }
}
