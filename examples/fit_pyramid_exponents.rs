//! Fits the fast pyramid's power-law exponents (`vision::pyramid::fast::LAMBDA_DOWN`, `_UP`) on
//! our own images: simulator frames of the development seeds 1-10 (gray and RGB) and the
//! repository's photo fixtures, as Dollár et al. (2014) fit theirs. Prints the mean feature ratio
//! per scale ratio and the fitted exponents.
//!
//! `cargo run --release --example fit_pyramid_exponents`

use std::path::Path;

use tagsight::sim::scene::{Scene, SceneConfig};
use tagsight::vision::hog::HogParams;
use tagsight::vision::pyramid::{OPENCV_SCALE_STEP, fast};
use tagsight::vision::{ImageBuf, ImageRef, LoadedImage};

fn main() {
    let mut owned: Vec<ImageBuf> = Vec::new();
    for seed in 1..=10 {
        let config = SceneConfig::for_seed(seed);
        let frame = Scene::random(&config, seed).render();
        let (w, h) = (frame.rgb.width() as usize, frame.rgb.height() as usize);
        let rgb = frame.rgb.into_raw();
        let gray: Vec<u8> = rgb
            .chunks_exact(3)
            .map(|p| {
                ((u32::from(p[0]) * 299 + u32::from(p[1]) * 587 + u32::from(p[2]) * 114 + 500)
                    / 1000) as u8
            })
            .collect();
        for (channels, data) in [(3, rgb), (1, gray)] {
            let mut image = ImageBuf::default();
            image.reshape(w, h, channels);
            image.data_mut().copy_from_slice(&data);
            owned.push(image);
        }
    }
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hog");
    let photos: Vec<LoadedImage> = ["gray", "rgb"]
        .iter()
        .map(|c| LoadedImage::open(&fixtures.join(format!("motorcycle_640x480_{c}.png"))).unwrap())
        .collect();
    let mut images: Vec<ImageRef<'_>> = owned.iter().map(ImageBuf::view).collect();
    images.extend(photos.iter().map(LoadedImage::view));
    let ratios = fast::scale_ratios(&images, &HogParams::PAPER, OPENCV_SCALE_STEP)
        .expect("the paper's layout is valid");
    println!("scale ratio  exact / resampled mean feature");
    for (r, m) in &ratios {
        println!("{r:11.4}  {m:.5}");
    }
    let (down, up) = fast::fit_exponents(&ratios);
    println!("LAMBDA_DOWN = {down:.4}\nLAMBDA_UP = {up:.4}");
}
