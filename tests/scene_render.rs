//! The RGB-D renderer: determinism, geometry against the camera model, Kinect-like depth.

use nalgebra::Point3;
use tagsight::geometry::{FloorSquare, depth_view::kinect_v1_depth_sigma_m};
use tagsight::sim::scene::{GuitarPlacement, Scene, SceneConfig, View};

/// No distractors and no noise: every depth is the exact Z_cam, rounded to the millimetre.
fn clean_config() -> SceneConfig {
    SceneConfig {
        distractors: (0, 0),
        depth_noise_per_m: 0.0,
        depth_dropout: 0.0,
        rgb_noise_levels: 0.0,
        ..SceneConfig::default()
    }
}

/// The guitar 2 m along the site's axis, front turned towards the camera (which is at -x).
fn facing_camera() -> GuitarPlacement {
    GuitarPlacement {
        x: 2.0,
        y: 1.2,
        yaw_rad: std::f64::consts::PI,
    }
}

#[test]
fn same_seed_same_frame_and_different_seeds_differ() {
    let config = SceneConfig::default();
    let a = Scene::random(&config, 42).render();
    let b = Scene::random(&config, 42).render();
    assert_eq!(a.rgb, b.rgb);
    assert_eq!(a.depth, b.depth);
    assert_eq!(a.truth, b.truth);
    let c = Scene::random(&config, 43).render();
    assert_ne!(a.rgb, c.rgb);
    assert_ne!(a.truth.position, c.truth.position);
}

#[test]
fn depth_is_z_along_the_optical_axis_where_the_camera_model_projects() {
    let scene = Scene::with_guitar(&clean_config(), facing_camera(), 1);
    let frame = scene.render();
    let camera = frame.camera;
    // Points on the guitar's front face (x = 2 - 0.05) and on the floor, chosen away from
    // edges and from the sound hole.
    let points = [
        Point3::new(1.95, 1.32, 0.2),
        Point3::new(1.95, 1.05, 0.25),
        Point3::new(1.95, 1.2, 0.6),
        Point3::new(1.0, 0.8, 0.0),
        Point3::new(2.9, 1.9, 0.0),
    ];
    for world in points {
        let pixel = camera.project_world(&world).unwrap();
        let (u, v) = (pixel.x.round() as u32, pixel.y.round() as u32);
        // The exact point at that pixel centre: the ray through (u, v) meets the same surface.
        let ray = camera.pixel_ray_world(f64::from(u), f64::from(v));
        let d = ray.direction.into_inner();
        let t = if world.z == 0.0 {
            -ray.origin.z / d.z
        } else {
            (world.x - ray.origin.x) / d.x
        };
        let expected_z = camera.pose.world_to_camera(&ray.at(t)).z;
        let measured = f64::from(frame.depth.get_pixel(u, v).0[0]) * frame.depth_scale_m;
        assert!(
            (measured - expected_z).abs() <= 0.0005 + 1e-9,
            "{world} at ({u}, {v}): {measured} vs {expected_z}"
        );
    }
}

#[test]
fn ground_truth_box_matches_the_projected_silhouette() {
    let scene = Scene::with_guitar(&clean_config(), facing_camera(), 1);
    let frame = scene.render();
    let camera = frame.camera;
    let truth = frame.truth;
    assert_eq!(truth.view, View::Front);
    assert_eq!(truth.position, Point3::new(2.0, 1.2, 0.0));
    let bbox = truth.bbox.expect("visible");
    assert_eq!(truth.full_bbox, Some(bbox), "nothing occludes it");
    assert!((truth.visible_fraction - 1.0).abs() < 1e-12);
    // Extremes of the body (hand geometry of the model: 1 m tall, 0.4 m wide lower bout
    // centred at 0.19 m): the headstock's far top edge (its back at x = 2.01, seen from above),
    // the base of the front face, the lower bout's widest points.
    let top = camera.project_world(&Point3::new(2.01, 1.2, 1.0)).unwrap();
    let bottom = camera.project_world(&Point3::new(1.95, 1.2, 0.0)).unwrap();
    let left = camera.project_world(&Point3::new(1.95, 1.4, 0.19)).unwrap();
    let right = camera.project_world(&Point3::new(1.95, 1.0, 0.19)).unwrap();
    let close = |a: f64, b: i32| (a - f64::from(b)).abs() <= 2.0;
    assert!(close(top.y, bbox.y), "top {} vs {bbox:?}", top.y);
    assert!(
        close(bottom.y, bbox.bottom() - 1),
        "bottom {} vs {bbox:?}",
        bottom.y
    );
    assert!(close(left.x, bbox.x), "left {} vs {bbox:?}", left.x);
    assert!(
        close(right.x, bbox.right() - 1),
        "right {} vs {bbox:?}",
        right.x
    );
    // The front returns depth except at the sound hole.
    assert!(truth.depth_pixels as f64 > 0.9 * truth.visible_pixels as f64);
    // The box sits inside RoS1 of a delta-square around the true position.
    let ros1 = camera.ros1_volume(&FloorSquare::new(2.0, 1.2, 0.5), 1.0);
    assert_eq!(ros1.intersect(&bbox), bbox);
}

#[test]
fn black_back_returns_no_depth_and_range_is_limited() {
    let back = GuitarPlacement {
        yaw_rad: 0.0,
        ..facing_camera()
    };
    let frame = Scene::with_guitar(&clean_config(), back, 1).render();
    assert_eq!(frame.truth.view, View::Back);
    assert!(frame.truth.visible_pixels > 1000);
    // Only the rims and the headstock's top, seen from above, return depth.
    assert!(
        (frame.truth.depth_pixels as f64) < 0.1 * frame.truth.visible_pixels as f64,
        "{} of {}",
        frame.truth.depth_pixels,
        frame.truth.visible_pixels
    );
    // Nothing beyond 4 m or nearer than 0.8 m is measured.
    let (near, far) = (800u16, 4000u16);
    assert!(
        frame
            .depth
            .pixels()
            .all(|p| p.0[0] == 0 || (near..=far).contains(&p.0[0]))
    );
    // The far wall (x = 6 m, ~6.6 m away) is out of range: the middle of the top rows has no
    // depth (the side walls at the corners are nearer).
    let top_row_valid = (200..440)
        .filter(|&u| frame.depth.get_pixel(u, 5).0[0] != 0)
        .count();
    assert_eq!(top_row_valid, 0);
}

#[test]
fn depth_noise_follows_the_kinect_model() {
    let noisy = SceneConfig {
        distractors: (0, 0),
        depth_dropout: 0.0,
        ..SceneConfig::default()
    };
    let clean = clean_config();
    let placement = GuitarPlacement {
        x: 4.5,
        y: 0.3,
        yaw_rad: 0.0,
    };
    let a = Scene::with_guitar(&noisy, placement, 9).render();
    let b = Scene::with_guitar(&clean, placement, 9).render();
    // Floor pixels near the image centre-bottom: Z about 2 m.
    let mut residuals = Vec::new();
    let mut z_sum = 0.0;
    for v in 380..420 {
        for u in 250..390 {
            let (dn, dc) = (a.depth.get_pixel(u, v).0[0], b.depth.get_pixel(u, v).0[0]);
            if dn != 0 && dc != 0 {
                residuals.push(f64::from(dn) - f64::from(dc));
                z_sum += f64::from(dc) / 1000.0;
            }
        }
    }
    let n = residuals.len() as f64;
    assert!(n > 4000.0);
    let mean_z = z_sum / n;
    let std_mm = (residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    let expected_mm = kinect_v1_depth_sigma_m(mean_z) * 1000.0;
    // Rounding to the millimetre adds ~0.4 mm in quadrature.
    let expected_mm = expected_mm.hypot(1.0 / 12f64.sqrt() * 2f64.sqrt());
    assert!(
        (std_mm / expected_mm - 1.0).abs() < 0.15,
        "std {std_mm} mm vs {expected_mm} mm at {mean_z} m"
    );
}
