//! The report's figures, drawn with the image crate: errors per position on the floor map, error
//! CDFs, and an annotated example frame.

use image::{Rgb, RgbImage};
use nalgebra::Point3;

use super::canvas::{BLACK, BLUE, Canvas, GRAY, GREEN, LIGHT_GRAY, ORANGE, PURPLE, RED, WHITE};
use super::metrics::cdf;
use super::records::FrameRecord;
use crate::geometry::PixelRect;
use crate::sim::scene::Frame;
use crate::stats::rmse;

/// Floor map scale, pixels per metre.
const MAP_PX_PER_M: f64 = 130.0;

/// Map margin around the world window, pixels (room for the title and legend).
const MAP_MARGIN_PX: f64 = 30.0;

/// What the floor map shows besides the frames.
pub struct FloorMapScene {
    pub floor_m: (f64, f64),
    pub readers: Vec<(String, [f64; 3])>,
    pub camera_xy: (f64, f64),
}

/// Errors per position on the floor: for every Table II placement a red line from the true
/// position to the RFID fix and a green one to the fused fix; each position labelled with its
/// RFID and fused RMSE.
pub fn floor_map(scene: &FloorMapScene, records: &[FrameRecord]) -> RgbImage {
    let (floor_w, floor_l) = scene.floor_m;
    let x_min = scene.camera_xy.0.min(0.0) - 0.4;
    let x_max = floor_w + 0.4;
    let y_min = -0.5;
    let y_max = floor_l + 0.3;
    let width = ((x_max - x_min) * MAP_PX_PER_M + 2.0 * MAP_MARGIN_PX) as u32;
    let height = ((y_max - y_min) * MAP_PX_PER_M + 2.0 * MAP_MARGIN_PX + 20.0) as u32;
    let top = MAP_MARGIN_PX;
    let to_px = |x: f64, y: f64| {
        (
            MAP_MARGIN_PX + (x - x_min) * MAP_PX_PER_M,
            top + (y_max - y) * MAP_PX_PER_M,
        )
    };
    let mut canvas = Canvas::new(width, height, WHITE);
    canvas.text(
        MAP_MARGIN_PX as i64,
        8,
        "TABLE II: ERROR PER POSITION (R = RFID RMSE, F = RFID+RGB-D RMSE, M)",
        2,
        BLACK,
    );
    // Floor with its 0.4 m survey grid.
    let (fx0, fy0) = to_px(0.0, floor_l);
    let (fx1, fy1) = to_px(floor_w, 0.0);
    canvas.fill_rect(fx0 as i64, fy0 as i64, fx1 as i64, fy1 as i64, LIGHT_GRAY);
    let mut g = 0.0;
    while g <= floor_w + 1e-9 {
        let (x, _) = to_px(g, 0.0);
        canvas.line(x, fy0, x, fy1, 1.0, WHITE);
        g += 0.4;
    }
    let mut g = 0.0;
    while g <= floor_l + 1e-9 {
        let (_, y) = to_px(0.0, g);
        canvas.line(fx0, y, fx1, y, 1.0, WHITE);
        g += 0.4;
    }
    canvas.stroke_rect(
        fx0 as i64,
        fy0 as i64,
        fx1 as i64 + 1,
        fy1 as i64 + 1,
        2,
        GRAY,
    );
    // Antennas and the camera.
    for (name, position) in &scene.readers {
        let (x, y) = to_px(position[0], position[1]);
        canvas.fill_rect(x as i64 - 6, y as i64 - 6, x as i64 + 7, y as i64 + 7, BLUE);
        canvas.text(x as i64 + 10, y as i64 - 3, name, 1, BLUE);
    }
    let (cx, cy) = to_px(scene.camera_xy.0, scene.camera_xy.1);
    canvas.fill_rect(
        cx as i64 - 8,
        cy as i64 - 5,
        cx as i64 + 8,
        cy as i64 + 6,
        BLACK,
    );
    canvas.text(cx as i64 - 18, cy as i64 + 10, "KINECT", 1, BLACK);
    // Estimates, lines from the truth.
    for record in records {
        let (tx, ty) = to_px(record.x, record.y);
        if let Some(rfid) = record.rfid {
            let (ex, ey) = to_px(rfid.x, rfid.y);
            canvas.line(tx, ty, ex, ey, 1.0, RED);
            canvas.disc(ex, ey, 3.0, RED);
        }
        if let Some(found) = record.fused.found {
            let (ex, ey) = to_px(found.estimate.x, found.estimate.y);
            canvas.line(tx, ty, ex, ey, 2.0, GREEN);
            canvas.disc(ex, ey, 3.0, GREEN);
        }
    }
    // True positions with their RMSE labels.
    let mut positions: Vec<usize> = records.iter().map(|r| r.position).collect();
    positions.dedup();
    for position in positions {
        let of: Vec<&FrameRecord> = records.iter().filter(|r| r.position == position).collect();
        let (tx, ty) = to_px(of[0].x, of[0].y);
        canvas.disc(tx, ty, 5.0, BLACK);
        let rfid: Vec<f64> = of
            .iter()
            .filter_map(|r| r.rfid.map(|e| e.error_m))
            .collect();
        let fused: Vec<f64> = of
            .iter()
            .filter_map(|r| r.fused.found.map(|f| f.estimate.error_m))
            .collect();
        let label = |errors: &[f64]| {
            if errors.is_empty() {
                "-".to_owned()
            } else {
                format!("{:.2}", rmse(errors))
            }
        };
        canvas.text(
            tx as i64 + 7,
            ty as i64 - 16,
            &format!("R{}", label(&rfid)),
            1,
            RED,
        );
        canvas.text(
            tx as i64 + 7,
            ty as i64 + 8,
            &format!("F{}", label(&fused)),
            1,
            GREEN,
        );
    }
    let legend_y = height as i64 - 22;
    let mut x = MAP_MARGIN_PX as i64;
    for (name, colour) in [
        ("TRUE POSITION", BLACK),
        ("RFID FIX", RED),
        ("RFID+RGB-D FIX", GREEN),
        ("ANTENNA", BLUE),
    ] {
        canvas.disc(x as f64 + 5.0, legend_y as f64 + 6.0, 5.0, colour);
        canvas.text(x + 15, legend_y + 3, name, 1, BLACK);
        x += Canvas::text_width(name, 1) + 40;
    }
    canvas.image
}

/// One curve of a CDF plot.
pub struct Series<'a> {
    pub name: &'a str,
    pub colour: Rgb<u8>,
    pub errors: &'a [f64],
}

/// Empirical CDFs of errors (metres) on shared axes.
pub fn cdf_plot(title: &str, series: &[Series<'_>]) -> RgbImage {
    let (width, height) = (720u32, 460u32);
    let (left, right, top, bottom) = (70.0, 20.0, 56.0, 80.0);
    let plot_w = f64::from(width) - left - right;
    let plot_h = f64::from(height) - top - bottom;
    let largest = series
        .iter()
        .flat_map(|s| s.errors.iter().copied())
        .fold(0.0f64, f64::max);
    let x_max = nice_ceiling(largest.max(0.1));
    let to_px = |e: f64, share: f64| (left + e / x_max * plot_w, top + (1.0 - share) * plot_h);
    let mut canvas = Canvas::new(width, height, WHITE);
    canvas.text(left as i64, 8, title, 2, BLACK);
    // Grid and ticks.
    let ticks = 5;
    for i in 0..=ticks {
        let e = x_max * i as f64 / ticks as f64;
        let (x, _) = to_px(e, 0.0);
        canvas.line(x, top, x, top + plot_h, 1.0, LIGHT_GRAY);
        let label = format!("{e:.2}");
        canvas.text(
            x as i64 - Canvas::text_width(&label, 1) / 2,
            (top + plot_h) as i64 + 8,
            &label,
            1,
            BLACK,
        );
        let share = i as f64 / ticks as f64;
        let (_, y) = to_px(0.0, share);
        canvas.line(left, y, left + plot_w, y, 1.0, LIGHT_GRAY);
        let label = format!("{share:.1}");
        canvas.text(left as i64 - 30, y as i64 - 3, &label, 1, BLACK);
    }
    canvas.line(left, top, left, top + plot_h, 2.0, BLACK);
    canvas.line(left, top + plot_h, left + plot_w, top + plot_h, 2.0, BLACK);
    canvas.text(
        (left + plot_w / 2.0) as i64 - 40,
        (top + plot_h) as i64 + 24,
        "ERROR (M)",
        1,
        BLACK,
    );
    canvas.text(8, (top - 18.0) as i64, "SHARE OF ERRORS UP TO X", 1, BLACK);
    // Curves: steps of the empirical CDF.
    for s in series {
        let mut previous = to_px(0.0, 0.0);
        for (e, share) in cdf(s.errors) {
            let rise_from = to_px(e, 0.0).0;
            canvas.line(previous.0, previous.1, rise_from, previous.1, 2.0, s.colour);
            let next = to_px(e, share);
            canvas.line(rise_from, previous.1, next.0, next.1, 2.0, s.colour);
            previous = next;
        }
        canvas.line(
            previous.0,
            previous.1,
            left + plot_w,
            previous.1,
            2.0,
            s.colour,
        );
    }
    let mut x = left as i64;
    let legend_y = i64::from(height) - 28;
    for s in series {
        canvas.fill_rect(x, legend_y, x + 14, legend_y + 8, s.colour);
        let label = format!("{} (N={})", s.name, s.errors.len());
        canvas.text(x + 20, legend_y, &label, 1, BLACK);
        x += Canvas::text_width(&label, 1) + 44;
    }
    canvas.image
}

/// The smallest of 1, 2, 2.5, 5 times a power of ten that is at least `value`.
fn nice_ceiling(value: f64) -> f64 {
    let power = 10f64.powf(value.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&v| v >= value - 1e-12)
        .unwrap_or(10.0 * power)
}

/// The frame with its ground truth (white), the fused RoS1 (orange) and RoS2 (purple), the fused
/// detection (green), the RGB-only detection (blue) and the RFID fix on the floor (red).
pub fn annotate_frame(frame: &Frame, record: &FrameRecord) -> RgbImage {
    let mut canvas = Canvas::from_image(frame.rgb.clone());
    let outline = |canvas: &mut Canvas, rect: &PixelRect, colour| {
        canvas.stroke_rect(
            i64::from(rect.x),
            i64::from(rect.y),
            i64::from(rect.right()),
            i64::from(rect.bottom()),
            2,
            colour,
        );
    };
    if let Some(truth) = record.truth_bbox {
        outline(&mut canvas, &truth, WHITE);
    }
    if let Some(found) = record.fused.found {
        outline(&mut canvas, &found.ros1, ORANGE);
        if let Some(ros2) = found.ros2 {
            outline(&mut canvas, &ros2, PURPLE);
        }
        outline(&mut canvas, &found.bbox, GREEN);
    }
    if let Some(found) = record.rgb.found {
        outline(&mut canvas, &found.bbox, BLUE);
    }
    let rfid_pixel = record.rfid.and_then(|rfid| {
        frame
            .camera
            .project_world(&Point3::new(rfid.x, rfid.y, 0.0))
    });
    if let Some(pixel) = rfid_pixel {
        canvas.disc(pixel.x, pixel.y, 6.0, RED);
    }
    let legend = [
        ("TRUTH", WHITE),
        ("ROS1", ORANGE),
        ("ROS2", PURPLE),
        ("FUSED", GREEN),
        ("RGB ONLY", BLUE),
        ("RFID", RED),
    ];
    canvas.fill_rect(0, 0, 640, 18, BLACK);
    let mut x = 6;
    for (name, colour) in legend {
        canvas.text(x, 5, name, 1, colour);
        x += Canvas::text_width(name, 1) + 16;
    }
    canvas.image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ceilings() {
        // Hand table: the next of 1, 2, 2.5, 5 x 10^k.
        for (value, expected) in [
            (0.13, 0.2),
            (0.2, 0.2),
            (1.7, 2.0),
            (2.2, 2.5),
            (3.1, 5.0),
            (7.0, 10.0),
        ] {
            assert!((nice_ceiling(value) - expected).abs() < 1e-12, "{value}");
        }
    }

    #[test]
    fn cdf_plot_draws_each_curve() {
        let errors = [0.1, 0.2, 0.3];
        let image = cdf_plot(
            "T",
            &[Series {
                name: "A",
                colour: RED,
                errors: &errors,
            }],
        );
        assert_eq!(image.dimensions(), (720, 460));
        assert!(image.pixels().any(|p| *p == RED));
    }
}
