//! Golden-image comparison in the style of wgpu's test harness: a per-test tolerance, and on
//! failure `NAME-actual.png` and `NAME-difference.png` written beside the reference.
//! Set `LAGOON_UPDATE_GOLDEN=1` to (re)write the references instead.

use std::path::Path;

use super::error::RenderError;
use super::image_io::{encode_png, read_png, write_atomic};

/// Environment variable that turns comparisons into reference updates.
pub const UPDATE_ENV: &str = "LAGOON_UPDATE_GOLDEN";

/// How different an image may be from its reference.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// A channel differing by more than this (0–255) makes its pixel an outlier.
    pub channel_threshold: u8,
    /// Largest accepted fraction of outlier pixels.
    pub max_outlier_fraction: f32,
}

/// What a comparison found.
#[derive(Clone, Debug, PartialEq)]
pub enum GoldenOutcome {
    /// Within tolerance; the fraction of outlier pixels.
    Match(f32),
    /// The reference was (re)written.
    Updated,
    /// Out of tolerance or missing; a description for the test failure.
    Mismatch(String),
}

/// Compares `actual` with `dir/NAME.png`.
pub fn compare(
    dir: &Path,
    name: &str,
    actual: &image::DynamicImage,
    tol: Tolerance,
) -> Result<GoldenOutcome, RenderError> {
    let reference_path = dir.join(format!("{name}.png"));
    if std::env::var(UPDATE_ENV).is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(dir).map_err(|e| RenderError::io(dir, e))?;
        write_atomic(&reference_path, &encode_png(actual, &reference_path)?)?;
        return Ok(GoldenOutcome::Updated);
    }
    let write_actual = || -> Result<(), RenderError> {
        let p = dir.join(format!("{name}-actual.png"));
        write_atomic(&p, &encode_png(actual, &p)?)
    };
    if !reference_path.exists() {
        write_actual()?;
        return Ok(GoldenOutcome::Mismatch(format!(
            "no reference {}; run with {UPDATE_ENV}=1 to create it",
            reference_path.display()
        )));
    }
    let reference = read_png(&reference_path)?.to_rgb8();
    let got = actual.to_rgb8();
    if reference.dimensions() != got.dimensions() {
        write_actual()?;
        return Ok(GoldenOutcome::Mismatch(format!(
            "size {:?} differs from the reference's {:?}",
            got.dimensions(),
            reference.dimensions()
        )));
    }
    let mut diff = image::RgbImage::new(got.width(), got.height());
    let mut outliers = 0u64;
    for ((a, b), d) in got.pixels().zip(reference.pixels()).zip(diff.pixels_mut()) {
        let delta = [0, 1, 2].map(|c| a[c].abs_diff(b[c]));
        if delta.iter().any(|&x| x > tol.channel_threshold) {
            outliers += 1;
        }
        *d = image::Rgb(delta.map(|x| x.saturating_mul(4)));
    }
    let fraction = outliers as f32 / (got.width() * got.height()) as f32;
    if fraction <= tol.max_outlier_fraction {
        return Ok(GoldenOutcome::Match(fraction));
    }
    write_actual()?;
    let p = dir.join(format!("{name}-difference.png"));
    write_atomic(&p, &encode_png(&image::DynamicImage::ImageRgb8(diff), &p)?)?;
    Ok(GoldenOutcome::Mismatch(format!(
        "{name}: {:.3} % of pixels differ by more than {} (allowed {:.3} %); see {name}-actual.png and {name}-difference.png in {}",
        fraction * 100.0,
        tol.channel_threshold,
        tol.max_outlier_fraction * 100.0,
        dir.display()
    )))
}
