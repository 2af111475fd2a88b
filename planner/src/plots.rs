//! PNG plots for benchmark reports, drawn with `plotters` into memory and encoded with
//! `image`. The workspace's plotters build has no font backend, so plots carry no text:
//! colours follow [`PALETTE`] by method order, and reports list the legend beside them.

use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use plotters::prelude::*;
use thiserror::Error;

/// A plot could not be drawn or encoded.
#[derive(Debug, Error)]
#[error("plot: {0}")]
pub struct PlotError(String);

/// Line colours, by series index (wrapping).
pub const PALETTE: [(u8, u8, u8); 8] = [
    (228, 26, 28),
    (55, 126, 184),
    (77, 175, 74),
    (152, 78, 163),
    (255, 127, 0),
    (166, 86, 40),
    (247, 129, 191),
    (90, 90, 90),
];

/// Colour `i` of [`PALETTE`].
pub fn colour(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// One line: a colour index and (x, y) points.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Index into [`PALETTE`].
    pub colour: usize,
    /// Points in data units.
    pub points: Vec<(f64, f64)>,
}

fn err(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

fn png(buffer: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    PngEncoder::new(&mut out)
        .write_image(buffer, w, h, image::ExtendedColorType::Rgb8)
        .map_err(err)?;
    Ok(out)
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

/// Panels of line series laid out `columns` wide, each panel framed and scaled to its data.
pub fn line_panels(
    panels: &[Vec<Series>],
    columns: usize,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let mut buffer = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let rows = panels.len().div_ceil(columns.max(1));
        for (area, series) in root.split_evenly((rows, columns.max(1))).iter().zip(panels) {
            let (x0, x1) = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
            let (y0, y1) = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            chart
                .plotting_area()
                .draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)))
                .map_err(err)?;
            for s in series {
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        colour(s.colour).stroke_width(2),
                    ))
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    png(&buffer, size)
}

/// Grouped bars: `groups[g][k]` is bar `g` (colour `g`) of cluster `k`, e.g. uptime per
/// aMussel `k` per method `g`. A zero baseline and a frame; no text.
pub fn grouped_bars(groups: &[Vec<f64>], size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let mut buffer = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let clusters = groups.iter().map(Vec::len).max().unwrap_or(0);
        let width = groups.len() + 1;
        let (_, top) = bounds(groups.iter().flatten().copied().chain([0.0]));
        let x1 = (clusters * width) as f64;
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .build_cartesian_2d(0.0..x1.max(1.0), 0.0..top)
            .map_err(err)?;
        chart
            .plotting_area()
            .draw(&Rectangle::new(
                [(0.0, 0.0), (x1, top)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        for (g, values) in groups.iter().enumerate() {
            chart
                .draw_series(values.iter().enumerate().map(|(k, &v)| {
                    let x = (k * width + g) as f64;
                    Rectangle::new([(x, 0.0), (x + 1.0, v)], colour(g).filled())
                }))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    png(&buffer, size)
}

/// Radar chart of scaled scores in [0, 100]: one closed polygon per entry (colour by index),
/// axes at equal angles starting upwards, rings at 25, 50, 75 and 100.
pub fn radar(scores: &[Vec<f64>], size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let mut buffer = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let axes = scores.iter().map(Vec::len).max().unwrap_or(0).max(3);
        let (cx, cy) = (size.0 as f64 / 2.0, size.1 as f64 / 2.0);
        let radius = cx.min(cy) * 0.85;
        let at = |axis: usize, v: f64| {
            let a = std::f64::consts::TAU * axis as f64 / axes as f64 - std::f64::consts::FRAC_PI_2;
            let r = radius * v.clamp(0.0, 100.0) / 100.0;
            (
                (cx + r * a.cos()).round() as i32,
                (cy + r * a.sin()).round() as i32,
            )
        };
        let grey = RGBColor(200, 200, 200);
        for ring in [25.0, 50.0, 75.0, 100.0] {
            let pts: Vec<_> = (0..=axes).map(|k| at(k % axes, ring)).collect();
            root.draw(&PathElement::new(pts, grey.stroke_width(1)))
                .map_err(err)?;
        }
        for k in 0..axes {
            root.draw(&PathElement::new(
                vec![at(k, 0.0), at(k, 100.0)],
                grey.stroke_width(1),
            ))
            .map_err(err)?;
        }
        for (i, s) in scores.iter().enumerate() {
            let pts: Vec<_> = (0..=s.len())
                .map(|k| at(k % s.len().max(1), s[k % s.len().max(1)]))
                .collect();
            root.draw(&PathElement::new(pts, colour(i).stroke_width(3)))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    png(&buffer, size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_encode_as_png() {
        let line = Series {
            colour: 0,
            points: vec![(0.0, 1.0), (1.0, 3.0)],
        };
        let png = line_panels(&[vec![line.clone()], vec![line]], 2, (200, 100)).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert_eq!(
            &grouped_bars(&[vec![1.0, 2.0], vec![3.0]], (100, 50)).unwrap()[1..4],
            b"PNG"
        );
        assert_eq!(
            &radar(&[vec![10.0, 50.0, 100.0, 0.0]], (80, 80)).unwrap()[1..4],
            b"PNG"
        );
    }
}
