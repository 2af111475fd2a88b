//! The run's plots, drawn from its samples: the top view of the paths, and the image offsets
//! and distance over time. Axis labels, captions and legends when [`font::available`];
//! otherwise the same plots in colour alone (the README lists the colours).

use std::ops::Range;

use image::{Rgb, RgbImage};
use lagoon_camera::render::Sensor;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{
    DETECTOR_COLOUR, DockLogError, TRACKED_COLOUR, font, phase_colour, phase_name, threshold_colour,
};
use crate::closed_loop::LoopSample;
use lagoon_vessels::docking::Phase;

/// Plot sizes (px).
pub const TRAJECTORY_PX: (u32, u32) = (900, 900);
pub const OFFSETS_PX: (u32, u32) = (1200, 1000);

/// Colour of the aMussel's path.
pub const AMUSSEL_COLOUR: RGBColor = RGBColor(110, 110, 110);

/// A chart's mapping from data coordinates to pixels.
pub(crate) type Coords = Cartesian2d<RangedCoordf64, RangedCoordf64>;

pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Coords>;

/// A drawn plot and, for each of its panels, where its data lands in the image.
pub struct Plot {
    pub image: RgbImage,
    panels: Vec<Coords>,
}

impl Plot {
    /// The pixel `(column, row)` at which `point` (in panel `panel`'s data units) is drawn;
    /// `None` outside that panel's plotting area or for a panel the plot does not have.
    pub fn pixel(&self, panel: usize, point: (f64, f64)) -> Option<(u32, u32)> {
        let coords = self.panels.get(panel)?;
        let (x, y) = coords.translate(&point);
        let (xs, ys) = (
            coords.get_x_axis_pixel_range(),
            coords.get_y_axis_pixel_range(),
        );
        let inside = (xs.start.min(xs.end)..=xs.start.max(xs.end)).contains(&x)
            && (ys.start.min(ys.end)..=ys.start.max(ys.end)).contains(&y);
        (inside && x >= 0 && y >= 0).then_some((x as u32, y as u32))
    }

    /// The number of panels.
    pub fn panels(&self) -> usize {
        self.panels.len()
    }
}

/// Top view in world metres (x east, y north, equal scales): the aPad's path coloured by
/// phase, the nearest aMussel's path dashed (ground truth), starts as dots, ends as a
/// triangle (aPad) and a cross (aMussel). One panel.
pub fn trajectory(samples: &[LoopSample]) -> Result<Plot, DockLogError> {
    draw(TRAJECTORY_PX, |root| {
        let apad: Vec<(f64, f64)> = samples
            .iter()
            .map(|s| (f64::from(s.truth.apad_m[0]), f64::from(s.truth.apad_m[1])))
            .collect();
        let amussel: Vec<(f64, f64)> = samples
            .iter()
            .map(|s| s.truth.nearest_amussel_m.map(f64::from))
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .map(|[x, y]| (x, y))
            .collect();
        let (x, y) = square_bounds(apad.iter().chain(&amussel), 0.5);
        let mut chart = chart(
            root,
            "Top view: aPad by phase, aMussel (ground truth)",
            x,
            y,
            ("x (m, east)", "y (m, north)"),
        )?;
        chart
            .draw_series(DashedLineSeries::new(
                amussel.iter().copied(),
                8,
                5,
                AMUSSEL_COLOUR.stroke_width(2),
            ))
            .map_err(DockLogError::plot)?
            .label("aMussel")
            .legend(|(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], AMUSSEL_COLOUR.stroke_width(2))
            });
        let mut labelled = Vec::new();
        for (phase, run) in phase_runs(samples) {
            let colour = phase_colour(phase);
            let end = (run.end + 1).min(apad.len());
            let series = chart
                .draw_series(LineSeries::new(
                    apad[run.start..end].iter().copied(),
                    colour.stroke_width(3),
                ))
                .map_err(DockLogError::plot)?;
            if !labelled.contains(&phase) {
                labelled.push(phase);
                series.label(phase_name(phase)).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 4), (x + 20, y + 4)], colour.filled())
                });
            }
        }
        if let (Some(&first), Some(&last)) = (apad.first(), apad.last()) {
            chart
                .draw_series([Circle::new(first, 7, BLACK.filled())])
                .map_err(DockLogError::plot)?
                .label("aPad start")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
            chart
                .draw_series([TriangleMarker::new(last, 9, BLACK.filled())])
                .map_err(DockLogError::plot)?
                .label("aPad end")
                .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
        }
        if let (Some(&first), Some(&last)) = (amussel.first(), amussel.last()) {
            chart
                .draw_series([Circle::new(first, 7, AMUSSEL_COLOUR.stroke_width(2))])
                .map_err(DockLogError::plot)?
                .label("aMussel start")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, AMUSSEL_COLOUR.stroke_width(2)));
            chart
                .draw_series([Cross::new(last, 7, AMUSSEL_COLOUR.stroke_width(2))])
                .map_err(DockLogError::plot)?
                .label("aMussel end")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, AMUSSEL_COLOUR.stroke_width(2)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(vec![chart.as_coord_spec().clone()])
    })
}

/// Three panels over simulated time (s) with the phases as background bands: ê_x and ê_y
/// (normalised upright image coordinates, x right, y down) from the thresholder (dots by
/// sensor), the detector (dots) and the fused tracker (line); the horizontal distance to
/// the nearest aMussel (m, ground truth). Panels 0, 1 and 2, top to bottom.
pub fn offsets(samples: &[LoopSample]) -> Result<Plot, DockLogError> {
    draw(OFFSETS_PX, |root| {
        let t0 = samples.first().map_or(0.0, |s| s.time_s);
        let t1 = samples.last().map_or(1.0, |s| s.time_s).max(t0 + 0.1);
        let panels = root.split_evenly((3, 1));
        let mut coords = Vec::new();
        let axes = [("ê_x", "ê_x (right +)"), ("ê_y", "ê_y (down +)")];
        for (axis, (area, (name, unit))) in panels.iter().zip(axes).enumerate() {
            let e = -1.1..1.1;
            let caption = format!("{name}: thresholder, detector and fused tracker");
            let mut chart = chart(area, &caption, t0..t1, e.clone(), ("time (s)", unit))?;
            bands(&mut chart, samples, t1, e, false)?;
            for sensor in [Sensor::Rgb, Sensor::Ir] {
                let found = samples
                    .iter()
                    .filter(|s| s.sensor == sensor)
                    .filter_map(|s| s.vision.threshold.map(|e| (s.time_s, e[axis])));
                let label = match sensor {
                    Sensor::Rgb => "hue/CLAHE",
                    Sensor::Ir => "IR threshold",
                };
                dots(&mut chart, found.collect(), threshold_colour(sensor), label)?;
            }
            let found = samples
                .iter()
                .filter_map(|s| s.vision.detector.map(|e| (s.time_s, e[axis])));
            dots(&mut chart, found.collect(), DETECTOR_COLOUR, "detector")?;
            let tracked = segments(samples, |s| s.vision.tracked.map(|e| e[axis]));
            lines(&mut chart, tracked, TRACKED_COLOUR, "fused tracker")?;
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
            coords.push(chart.as_coord_spec().clone());
        }
        let distance = segments(samples, |s| {
            let d = f64::from(s.truth.nearest_amussel_distance_m);
            d.is_finite().then_some(d)
        });
        let top = distance
            .iter()
            .flatten()
            .fold(0.5_f64, |top, p| top.max(p.1 * 1.05));
        let mut chart = chart(
            &panels[2],
            "Distance to the aMussel (ground truth) and phases",
            t0..t1,
            0.0..top,
            ("time (s)", "distance (m)"),
        )?;
        bands(&mut chart, samples, t1, 0.0..top, true)?;
        lines(&mut chart, distance, BLACK, "distance")?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        coords.push(chart.as_coord_spec().clone());
        Ok(coords)
    })
}

/// Draws into a white image of `size`; `plot` returns its panels' coordinates.
pub(crate) fn draw(
    size: (u32, u32),
    plot: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<Vec<Coords>, DockLogError>,
) -> Result<Plot, DockLogError> {
    let mut image = RgbImage::from_pixel(size.0, size.1, Rgb([255, 255, 255]));
    let panels = {
        let root = BitMapBackend::with_buffer(&mut image, size).into_drawing_area();
        let panels = plot(&root)?;
        root.present().map_err(DockLogError::plot)?;
        panels
    };
    Ok(Plot { image, panels })
}

/// A chart over `x` × `y`: with a caption, a grid and axis labels when text is available,
/// else a plain frame.
pub(crate) fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: Range<f64>,
    y: Range<f64>,
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart<'a, DB>, DockLogError> {
    let text = font::available();
    let mut builder = ChartBuilder::on(area);
    builder.margin(12);
    if text {
        builder
            .caption(caption, (font::FAMILY, 18))
            .x_label_area_size(40)
            .y_label_area_size(60);
    }
    let mut chart = builder
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(DockLogError::plot)?;
    if text {
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style((font::FAMILY, 13))
            .light_line_style(TRANSPARENT)
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .draw()
            .map_err(DockLogError::plot)?;
    } else {
        chart
            .plotting_area()
            .draw(&Rectangle::new(
                [(x.start, y.start), (x.end, y.end)],
                BLACK.stroke_width(1),
            ))
            .map_err(DockLogError::plot)?;
    }
    Ok(chart)
}

/// An axis tick label with one decimal, never `-0.0`.
fn tick_label(v: &f64) -> String {
    format!("{:.1}", (v * 10.0).round() / 10.0 + 0.0)
}

/// The legend of the labelled series, when text is available.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), DockLogError> {
    if !font::available() {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((font::FAMILY, 13))
        .draw()
        .map_err(DockLogError::plot)
}

/// The phases as light bands over `y`, each lasting until the next phase starts (the last
/// until `t_end_s`); with `labelled`, one legend entry per phase.
fn bands<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    samples: &[LoopSample],
    t_end_s: f64,
    y: Range<f64>,
    labelled: bool,
) -> Result<(), DockLogError> {
    let runs = phase_runs(samples);
    let mut phases: Vec<Phase> = runs.iter().map(|r| r.0).collect();
    phases.dedup();
    let mut seen = Vec::new();
    for phase in phases {
        if seen.contains(&phase) {
            continue;
        }
        seen.push(phase);
        let colour = phase_colour(phase);
        let series = chart
            .draw_series(runs.iter().filter(|r| r.0 == phase).map(|(_, run)| {
                let start = samples[run.start].time_s;
                let end = samples.get(run.end).map_or(t_end_s, |s| s.time_s);
                Rectangle::new([(start, y.start), (end, y.end)], colour.mix(0.15).filled())
            }))
            .map_err(DockLogError::plot)?;
        if labelled {
            series.label(phase_name(phase)).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], colour.mix(0.4).filled())
            });
        }
    }
    Ok(())
}

/// Draws `points` as dots in one colour under one legend entry; nothing when there are none.
pub(crate) fn dots<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    points: Vec<(f64, f64)>,
    colour: RGBColor,
    label: &str,
) -> Result<(), DockLogError> {
    if points.is_empty() {
        return Ok(());
    }
    chart
        .draw_series(
            points
                .into_iter()
                .map(|p| Circle::new(p, 2, colour.filled())),
        )
        .map_err(DockLogError::plot)?
        .label(label)
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    Ok(())
}

/// Draws line `segments` in one colour under one legend entry.
pub(crate) fn lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    segments: Vec<Vec<(f64, f64)>>,
    colour: RGBColor,
    label: &str,
) -> Result<(), DockLogError> {
    let mut first = true;
    for segment in segments {
        let series = chart
            .draw_series(LineSeries::new(segment, colour.stroke_width(2)))
            .map_err(DockLogError::plot)?;
        if std::mem::take(&mut first) {
            series.label(label).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    Ok(())
}

/// The runs of consecutive samples in one phase, in order.
fn phase_runs(samples: &[LoopSample]) -> Vec<(Phase, Range<usize>)> {
    let mut runs: Vec<(Phase, Range<usize>)> = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        match runs.last_mut() {
            Some((phase, run)) if *phase == s.phase => run.end = i + 1,
            _ => runs.push((s.phase, i..i + 1)),
        }
    }
    runs
}

/// `(time_s, value)` over the samples, split where `value` is `None`.
fn segments(
    samples: &[LoopSample],
    value: impl Fn(&LoopSample) -> Option<f64>,
) -> Vec<Vec<(f64, f64)>> {
    let (mut segments, mut current) = (Vec::new(), Vec::new());
    for s in samples {
        match value(s) {
            Some(v) => current.push((s.time_s, v)),
            None if !current.is_empty() => segments.push(std::mem::take(&mut current)),
            None => {}
        }
    }
    if !current.is_empty() {
        segments.push(current);
    }
    segments
}

/// Square bounds (m) around `points` with `pad_m` on every side.
pub(crate) fn square_bounds<'a>(
    points: impl Iterator<Item = &'a (f64, f64)>,
    pad_m: f64,
) -> (Range<f64>, Range<f64>) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &(x, y) in points {
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    if !lo[0].is_finite() {
        (lo, hi) = ([0.0; 2], [0.0; 2]);
    }
    let half = (hi[0] - lo[0]).max(hi[1] - lo[1]) / 2.0 + pad_m;
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    (
        centre[0] - half..centre[0] + half,
        centre[1] - half..centre[1] + half,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dock_log::tests::sample;

    #[test]
    fn runs_and_segments_split_where_they_should() {
        let mut samples: Vec<LoopSample> = (0..6).map(|i| sample(f64::from(i))).collect();
        samples[0].phase = Phase::Search;
        samples[3].vision.tracked = None;
        let runs = phase_runs(&samples);
        assert_eq!(runs, [(Phase::Search, 0..1), (Phase::Approach, 1..6)]);
        let segs = segments(&samples, |s| s.vision.tracked.map(|e| e[0]));
        assert_eq!(segs.iter().map(Vec::len).collect::<Vec<_>>(), [3, 2]);
        let (x, y) = square_bounds([(0.0, 0.0), (2.0, 1.0)].iter(), 0.5);
        assert_eq!((x, y), (-0.5..2.5, -1.0..2.0));
    }

    #[test]
    fn plots_have_their_sizes_and_are_drawn() {
        let samples: Vec<LoopSample> = (0..50).map(|i| sample(f64::from(i) * 0.1)).collect();
        for (img, size) in [
            (trajectory(&samples).unwrap().image, TRAJECTORY_PX),
            (offsets(&samples).unwrap().image, OFFSETS_PX),
            (trajectory(&[]).unwrap().image, TRAJECTORY_PX),
        ] {
            assert_eq!(img.dimensions(), size);
            let blank = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
            assert!(blank < img.pixels().len(), "something is drawn");
        }
    }

    /// Whether `colour` is drawn within `radius` px of `at`.
    fn near(img: &RgbImage, at: (u32, u32), colour: RGBColor, radius: i64) -> bool {
        let (w, h) = (i64::from(img.width()), i64::from(img.height()));
        (-radius..=radius).any(|dy| {
            (-radius..=radius).any(|dx| {
                let (x, y) = (i64::from(at.0) + dx, i64::from(at.1) + dy);
                (0..w).contains(&x)
                    && (0..h).contains(&y)
                    && img.get_pixel(x as u32, y as u32).0 == [colour.0, colour.1, colour.2]
            })
        })
    }

    /// `Ok` when every point of `points` in `panel` shows `colour` within `radius` px;
    /// else the first point that does not (or lies outside the panel).
    fn drawn_at(
        plot: &Plot,
        panel: usize,
        points: impl IntoIterator<Item = (f64, f64)>,
        colour: RGBColor,
        radius: i64,
    ) -> Result<usize, String> {
        let mut n = 0;
        for p in points {
            let at = plot
                .pixel(panel, p)
                .ok_or_else(|| format!("{p:?} is outside panel {panel}"))?;
            if !near(&plot.image, at, colour, radius) {
                return Err(format!("no {colour:?} near {p:?} at pixel {at:?}"));
            }
            n += 1;
        }
        Ok(n)
    }

    /// 50 ticks over 4.9 s: Search then Approach; the aPad along y = x / 2 from (0, 0) to
    /// (4, 2) m, the aMussel up x = 3.5 m from y = −1 to 0.5 m; RGB then IR; thresholder,
    /// detector (every fifth tick missing) and tracker (lost for ticks 10..13) apart in
    /// both image axes; the distance from 3 m down to 0.55 m.
    fn known_samples() -> Vec<LoopSample> {
        (0..50)
            .map(|i| {
                let mut s = sample(f64::from(i) * 0.1);
                let f = i as f32 / 49.0;
                s.phase = if i < 20 {
                    Phase::Search
                } else {
                    Phase::Approach
                };
                s.sensor = if i < 30 { Sensor::Rgb } else { Sensor::Ir };
                s.truth.apad_m = [4.0 * f, 2.0 * f];
                s.truth.nearest_amussel_m = [3.5, -1.0 + 1.5 * f];
                s.truth.nearest_amussel_distance_m = 3.0 - 0.05 * i as f32;
                let e = [-0.8 + 0.015 * f64::from(i), 0.1 - 0.015 * f64::from(i)];
                s.vision.threshold = Some(e);
                s.vision.detector = (i % 5 != 0).then_some([e[0] + 0.12, e[1] - 0.12]);
                s.vision.tracked = (!(10..13).contains(&i)).then_some([e[0] + 0.06, e[1] - 0.06]);
                s
            })
            .collect()
    }

    /// Checks the trajectory plot's data against `samples` (see [`known_samples`]).
    fn check_trajectory(plot: &Plot, samples: &[LoopSample]) -> Result<(), String> {
        let apad = |s: &LoopSample| (f64::from(s.truth.apad_m[0]), f64::from(s.truth.apad_m[1]));
        // The path in its phase colours (the boundary tick in either), clear of the start
        // dot and the end triangle.
        for (i, s) in samples.iter().enumerate().take(samples.len() - 2).skip(2) {
            let p = apad(s);
            let ok = drawn_at(plot, 0, [p], phase_colour(s.phase), 2).is_ok()
                || (i > 0
                    && samples[i - 1].phase != s.phase
                    && drawn_at(plot, 0, [p], phase_colour(samples[i - 1].phase), 2).is_ok());
            if !ok {
                return Err(format!("tick {i}: no {:?} path at {p:?}", s.phase));
            }
        }
        let (first, last) = (&samples[0], &samples[samples.len() - 1]);
        drawn_at(plot, 0, [apad(first), apad(last)], BLACK, 1)?;
        // The aMussel's dashed path: most points along it are drawn (8 px on, 5 off).
        let along: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let f = f64::from(k) / 200.0;
                (3.5, -1.0 + 1.5 * f)
            })
            .collect();
        let hits = along
            .iter()
            .filter(|&&p| drawn_at(plot, 0, [p], AMUSSEL_COLOUR, 1).is_ok())
            .count();
        if hits * 2 < along.len() {
            return Err(format!("aMussel path: {hits} of {} points", along.len()));
        }
        Ok(())
    }

    /// Checks the offsets plot's data against `samples` (see [`known_samples`]).
    fn check_offsets(plot: &Plot, samples: &[LoopSample]) -> Result<(), String> {
        if plot.panels() != 3 {
            return Err(format!("{} panels", plot.panels()));
        }
        for axis in 0..2 {
            for s in samples {
                let at = |e: Option<[f64; 2]>| e.map(|e| (s.time_s, e[axis]));
                drawn_at(
                    plot,
                    axis,
                    at(s.vision.threshold),
                    threshold_colour(s.sensor),
                    1,
                )?;
                drawn_at(plot, axis, at(s.vision.detector), DETECTOR_COLOUR, 1)?;
                drawn_at(plot, axis, at(s.vision.tracked), TRACKED_COLOUR, 1)?;
            }
            // The phases as bands: tinted towards their colours where no data (and no grid
            // line) is.
            let tint = |t: f64, phase: Phase| -> Result<[u8; 3], String> {
                let at = plot
                    .pixel(axis, (t, -0.93))
                    .ok_or_else(|| format!("t = {t} outside panel {axis}"))?;
                let px = plot.image.get_pixel(at.0, at.1).0;
                let c = phase_colour(phase);
                let towards = [c.0, c.1, c.2].iter().zip(px).all(|(&c, p)| p >= c);
                if px == [255; 3] || !towards {
                    return Err(format!("{phase:?} band at t = {t}: {px:?}"));
                }
                Ok(px)
            };
            if tint(1.03, Phase::Search)? == tint(3.97, Phase::Approach)? {
                return Err("Search and Approach bands alike".into());
            }
        }
        let distance = samples
            .iter()
            .map(|s| (s.time_s, f64::from(s.truth.nearest_amussel_distance_m)));
        drawn_at(plot, 2, distance, BLACK, 1)?;
        Ok(())
    }

    #[test]
    fn the_trajectory_plot_draws_the_paths_where_the_samples_are() {
        let samples = known_samples();
        check_trajectory(&trajectory(&samples).unwrap(), &samples).unwrap();
        let empty = trajectory(&[]).unwrap();
        assert!(
            check_trajectory(&empty, &samples).is_err(),
            "a plot without data fails the check"
        );
    }

    #[test]
    fn the_offsets_plot_draws_every_find_where_the_samples_are() {
        let samples = known_samples();
        check_offsets(&offsets(&samples).unwrap(), &samples).unwrap();
        let empty = offsets(&[]).unwrap();
        assert!(
            check_offsets(&empty, &samples).is_err(),
            "a plot without data fails the check"
        );
    }
}
