//! Fitting the [`MeasurementModel`] from the real renderer and the real docking vision: docking-
//! like approaches ([`approach_snapshots`]: the aPad closes from 6.5–7.5 m to the cap,
//! turning towards it) in every planned condition — RGB with the sun high (50°) and low
//! (10°), ahead (within ±40° of the heading) and behind (100–260°), IR at night (sun −20°),
//! each in Hs 0, 0.2 and 0.4 m — rendered with their id passes and run through
//! [`DockingVision`] (thresholder and detector on every frame, the own-vessel mask from the
//! first frame). Each frame's finds are scored against [`cap_views_in`] of the same snapshot,
//! the views [`super::ModelVision`] will be given, and tallied in the table of the frame's
//! sensor, sun class (from the view's sun offset) and sea-state class.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use lagoon_engine::SunSpec;
use lagoon_vessels::docking::ParameterSet;

use super::{
    FALSE_GRID_X, FALSE_GRID_Y, FalseFinds, HIT_MARGIN_MIN_PX, MIN_MEMORY_PAIRS, MODEL_VERSION,
    MeasurementModel, Memory, ROI_TOP_E_Y, RangeBin, Source, SunClass, Table,
};
use crate::render::capture::{CapView, cap_views_in};
use crate::render::{Renderer, Sensor};
use crate::vision::docking::{DockingVision, DockingVisionParams};
use crate::vision::eval::sequence::{ApproachParams, approach_snapshots, approach_wavefield};
use crate::vision::{Detection, DetectorWorker, VisionError};

/// What to render.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationPlan {
    /// Frames in all (rounded up to whole approaches). Default 6000 (≈ 7 min on 2 cores
    /// with lavapipe).
    pub frames: usize,
    /// Frames per approach. Default 30.
    pub frames_per_approach: usize,
    /// Seed of the approaches (start, sun, sea) and of the sensor noise.
    pub seed: u64,
    /// The command line, recorded in the file.
    pub command: String,
}

impl Default for CalibrationPlan {
    fn default() -> Self {
        Self {
            frames: 6000,
            frames_per_approach: 30,
            seed: 1,
            command: String::new(),
        }
    }
}

/// One planned condition of an approach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    pub sensor: Sensor,
    /// Sun elevation (degrees).
    pub sun_elevation_deg: f32,
    /// Whether the sun is ahead at the start (within ±40° of the heading).
    pub facing: bool,
    /// Significant wave height (m).
    pub hs_m: f32,
}

/// The fifteen planned conditions, cycled through approach by approach.
pub fn conditions() -> Vec<Condition> {
    let light = [
        (Sensor::Rgb, 50.0, false),
        (Sensor::Rgb, 50.0, true),
        (Sensor::Rgb, 10.0, false),
        (Sensor::Rgb, 10.0, true),
        (Sensor::Ir, -20.0, false),
    ];
    [0.0, 0.2, 0.4]
        .into_iter()
        .flat_map(|hs_m| {
            light
                .into_iter()
                .map(move |(sensor, sun_elevation_deg, facing)| Condition {
                    sensor,
                    sun_elevation_deg,
                    facing,
                    hs_m,
                })
        })
        .collect()
}

/// Approach `i` of `plan`: its condition and its parameters (start, sun azimuth, seed drawn
/// from the plan's seed and `i`).
pub fn approach(plan: &CalibrationPlan, i: usize) -> (Condition, ApproachParams) {
    let all = conditions();
    let c = all[i % all.len()];
    let mut rng =
        ChaCha8Rng::seed_from_u64(plan.seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let range: f32 = rng.random_range(6.5..7.5);
    let lateral: f32 = rng.random_range(-1.2..1.2);
    let azimuth_deg: f32 = if c.facing {
        rng.random_range(-40.0..40.0)
    } else {
        rng.random_range(100.0..260.0)
    };
    let speed_m_s = 0.5;
    let steps = plan.frames_per_approach.max(2);
    let params = ApproachParams {
        seed: rng.random(),
        steps,
        dt_s: f64::from(range - 0.3) / (f64::from(speed_m_s) * steps as f64),
        start_m: [(range * range - lateral * lateral).sqrt(), lateral],
        speed_m_s,
        yaw_gain: 0.8,
        hs_m: c.hs_m,
        sun: SunSpec {
            azimuth_deg,
            elevation_deg: c.sun_elevation_deg,
        },
    };
    (c, params)
}

/// The model's bins and classes before any evidence: range edges 0.5, 1, 1.5, 2, 3, …, 7 m;
/// Hs classes split at 0.1 and 0.3 m; a sun below 20° is low, within 60° of the heading
/// it faces the camera; every table empty.
pub fn empty_model(command: &str) -> MeasurementModel {
    let range_edges_m = vec![0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
    let hs_edges_m = vec![0.1, 0.3];
    let bins = range_edges_m.len() - 1;
    let mut tables = Vec::new();
    for sensor in [Sensor::Rgb, Sensor::Ir] {
        for source in [Source::Threshold, Source::Detector] {
            for &sun in SunClass::of_sensor(sensor) {
                for hs_class in 0..=hs_edges_m.len() {
                    tables.push(Table {
                        sensor,
                        source,
                        sun,
                        hs_class,
                        bins: vec![
                            RangeBin {
                                frames: 0,
                                hits: 0,
                                p_detect: 0.0,
                                bias: [0.0; 2],
                                sigma: [0.0; 2],
                            };
                            bins
                        ],
                        false_finds: FalseFinds {
                            frames: 0,
                            false_finds: 0,
                            p_false: 0.0,
                            cells: vec![0; FALSE_GRID_X * FALSE_GRID_Y],
                            box_px: [0.0; 2],
                        },
                        score: 1.0,
                        memory: Memory::NONE,
                    });
                }
            }
        }
    }
    MeasurementModel {
        version: MODEL_VERSION,
        command: command.to_string(),
        frames_rendered: 0,
        range_edges_m,
        hs_edges_m,
        low_sun_below_deg: 20.0,
        facing_within_deg: 60.0,
        tables,
    }
}

/// Whether a find's box centre lies on `cap`: inside its projected box grown by half its
/// size on each side, at least [`HIT_MARGIN_MIN_PX`].
pub fn hits(find: &Detection, cap: &CapView) -> bool {
    let Some([x0, y0, x1, y1]) = cap.projected_bbox_px else {
        return false;
    };
    let (mx, my) = (
        ((x1 - x0) / 2.0).max(HIT_MARGIN_MIN_PX),
        ((y1 - y0) / 2.0).max(HIT_MARGIN_MIN_PX),
    );
    let [x, y] = [
        (find.bbox_px[0] + find.bbox_px[2]) / 2.0,
        (find.bbox_px[1] + find.bbox_px[3]) / 2.0,
    ];
    (x0 - mx..=x1 + mx).contains(&x) && (y0 - my..=y1 + my).contains(&y)
}

/// The evidence of one table while fitting.
#[derive(Clone, Debug, Default)]
struct Evidence {
    /// Per range bin: frames, and the errors of the hits.
    frames: Vec<u32>,
    errors: Vec<Vec<[f64; 2]>>,
    scores: Vec<f32>,
    no_hit_frames: u32,
    false_centres: Vec<[f64; 2]>,
    false_sizes: Vec<[f32; 2]>,
    /// The same cap on consecutive frames of an approach: its outcomes then and now.
    pairs: Vec<Pair>,
}

/// One cap's outcome on two consecutive frames of an approach.
#[derive(Clone, Copy, Debug)]
struct Pair {
    dt_s: f64,
    then: Outcome,
    now: Outcome,
}

/// Whether a source hit one findable cap on one frame, and the cap's range bin.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Outcome {
    mussel_id: u32,
    bin: usize,
    hit: bool,
}

/// Tallies one source's find on one frame; the outcome on every findable cap.
fn tally(
    model: &MeasurementModel,
    evidence: &mut Evidence,
    views: &[CapView],
    find: Option<Detection>,
) -> Vec<Outcome> {
    let mut outcomes = Vec::new();
    for view in views.iter().filter(|v| MeasurementModel::findable(v)) {
        let (Some(bin), Some(centre)) = (model.range_bin(view.range_m), view.centre) else {
            continue;
        };
        evidence.frames[bin] += 1;
        let on_cap = find.filter(|d| hits(d, view));
        if let Some(d) = on_cap {
            let e = d.centre();
            evidence.errors[bin].push([e[0] - f64::from(centre[0]), e[1] - f64::from(centre[1])]);
            evidence.scores.push(d.score);
        }
        outcomes.push(Outcome {
            mussel_id: view.mussel_id,
            bin,
            hit: on_cap.is_some(),
        });
    }
    if outcomes.iter().any(|o| o.hit) {
        return outcomes;
    }
    evidence.no_hit_frames += 1;
    if let Some(d) = find.filter(|d| !views.iter().any(|v| hits(d, v))) {
        evidence.false_centres.push(d.centre());
        evidence
            .false_sizes
            .push([d.bbox_px[2] - d.bbox_px[0], d.bbox_px[3] - d.bbox_px[1]]);
    }
    outcomes
}

/// The memory of `pairs` given each bin's `p_detect`: the correlation of the outcomes less
/// their bins' rates, and the correlation time it means at the pairs' mean spacing.
fn memory(bins: &[RangeBin], pairs: &[Pair]) -> Memory {
    let n = pairs.len() as u32;
    if n == 0 {
        return Memory::NONE;
    }
    let mean_dt_s = pairs.iter().map(|p| p.dt_s).sum::<f64>() / f64::from(n);
    let residual = |o: &Outcome| f64::from(u8::from(o.hit)) - bins[o.bin].p_detect;
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for p in pairs {
        let (a, b) = (residual(&p.then), residual(&p.now));
        ab += a * b;
        aa += a * a;
        bb += b * b;
    }
    let correlation = if aa > 0.0 && bb > 0.0 {
        (ab / (aa * bb).sqrt()).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    // Only a correlation beyond twice its standard error (≈ 1/√n when there is none) is
    // taken as memory: the exponential would carry noise at the pairs' spacing to a large
    // correlation at the loop's shorter one.
    let significant = correlation > 2.0 / f64::from(n).sqrt();
    let memory_s = if n >= MIN_MEMORY_PAIRS && significant && mean_dt_s > 0.0 {
        -mean_dt_s / correlation.min(0.99).ln()
    } else {
        0.0
    };
    Memory {
        pairs: n,
        mean_dt_s,
        correlation,
        memory_s,
    }
}

/// Mean and sample standard deviation per axis.
fn mean_sigma(errors: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let n = errors.len();
    if n == 0 {
        return ([0.0; 2], [0.0; 2]);
    }
    let mean = [0, 1].map(|i| errors.iter().map(|e| e[i]).sum::<f64>() / n as f64);
    let sigma = [0, 1].map(|i| {
        if n < 2 {
            0.0
        } else {
            (errors.iter().map(|e| (e[i] - mean[i]).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        }
    });
    (mean, sigma)
}

fn median(mut v: Vec<f32>) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

/// The grid cell of a false find's centre.
fn false_cell(e: [f64; 2]) -> usize {
    let col = ((e[0] + 1.0) / 2.0 * FALSE_GRID_X as f64).floor();
    let row = ((e[1] - ROI_TOP_E_Y) / (1.0 - ROI_TOP_E_Y) * FALSE_GRID_Y as f64).floor();
    let col = col.clamp(0.0, (FALSE_GRID_X - 1) as f64) as usize;
    let row = row.clamp(0.0, (FALSE_GRID_Y - 1) as f64) as usize;
    row * FALSE_GRID_X + col
}

/// Writes the fitted rates of `evidence` into `table`.
fn fill(table: &mut Table, evidence: &Evidence) {
    for (b, bin) in table.bins.iter_mut().enumerate() {
        let errors = &evidence.errors[b];
        let (bias, sigma) = mean_sigma(errors);
        let (frames, hits) = (evidence.frames[b], errors.len() as u32);
        *bin = RangeBin {
            frames,
            hits,
            p_detect: if frames > 0 {
                f64::from(hits) / f64::from(frames)
            } else {
                0.0
            },
            bias,
            sigma,
        };
    }
    let ff = &mut table.false_finds;
    ff.frames = evidence.no_hit_frames;
    ff.false_finds = evidence.false_centres.len() as u32;
    ff.p_false = if ff.frames > 0 {
        f64::from(ff.false_finds) / f64::from(ff.frames)
    } else {
        0.0
    };
    ff.cells = vec![0; FALSE_GRID_X * FALSE_GRID_Y];
    for &e in &evidence.false_centres {
        ff.cells[false_cell(e)] += 1;
    }
    ff.box_px = [
        median(evidence.false_sizes.iter().map(|s| s[0]).collect()),
        median(evidence.false_sizes.iter().map(|s| s[1]).collect()),
    ];
    if !evidence.scores.is_empty() {
        table.score = evidence.scores.iter().sum::<f32>() / evidence.scores.len() as f32;
    }
    table.memory = memory(&table.bins, &evidence.pairs);
}

/// Renders `plan`'s approaches with `renderer`, runs the docking vision (with `detector`) on
/// every frame and fits the model; `progress(frames_done, frames_total)` after each frame.
pub fn calibrate(
    renderer: &mut Renderer,
    detector: &mut DetectorWorker,
    plan: &CalibrationPlan,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<MeasurementModel, VisionError> {
    let mut model = empty_model(&plan.command);
    let mut evidence = vec![
        Evidence {
            frames: vec![0; model.range_edges_m.len() - 1],
            errors: vec![Vec::new(); model.range_edges_m.len() - 1],
            ..Evidence::default()
        };
        model.tables.len()
    ];
    let per = plan.frames_per_approach.max(2);
    let approaches = plan.frames.div_ceil(per);
    let total = approaches * per;
    let params = DockingVisionParams::for_set(ParameterSet::Turbulent);
    let render = |e: crate::render::RenderError| VisionError::Render(e.to_string());
    let mut done = 0;
    for i in 0..approaches {
        let (condition, approach_params) = approach(plan, i);
        let sensor = condition.sensor;
        let field = approach_wavefield(&approach_params);
        let mut vision = DockingVision::new(sensor, &params, Some(&mut *detector))?;
        // Per source: the previous frame's time, table and outcomes.
        let mut previous: [Option<(f64, usize, Vec<Outcome>)>; 2] = [None, None];
        for (k, snapshot) in approach_snapshots(&approach_params).iter().enumerate() {
            let frame = renderer
                .render(snapshot, sensor, approach_params.seed ^ k as u64, true)
                .map_err(render)?;
            let seen = vision.see(&frame, snapshot.time_s, false)?;
            let clock = field.at_time(snapshot.time_s);
            let views = cap_views_in(snapshot, renderer.kinect(), sensor, |x, y| {
                clock.elevation_m(x, y)
            });
            let offset = views.first().map_or(0.0, |v| v.sun_offset_rad);
            let sun = model.sun_class(sensor, snapshot.sun.elevation_deg, offset);
            let hs = model.hs_class(condition.hs_m);
            for (s, (source, find)) in [
                (Source::Threshold, seen.threshold),
                (Source::Detector, seen.detector),
            ]
            .into_iter()
            .enumerate()
            {
                let Some(t) = model.tables.iter().position(|t| {
                    (t.sensor, t.source, t.sun, t.hs_class) == (sensor, source, sun, hs)
                }) else {
                    previous[s] = None;
                    continue;
                };
                let now = tally(&model, &mut evidence[t], &views, find);
                // A pair when the previous frame was in the same table and saw the same cap.
                if let Some((then_s, then_t, then)) = &previous[s]
                    && *then_t == t
                {
                    for o in &now {
                        if let Some(p) = then.iter().find(|p| p.mussel_id == o.mussel_id) {
                            evidence[t].pairs.push(Pair {
                                dt_s: snapshot.time_s - then_s,
                                then: *p,
                                now: *o,
                            });
                        }
                    }
                }
                previous[s] = Some((snapshot.time_s, t, now));
            }
            done += 1;
            progress(done, total);
        }
    }
    for (table, evidence) in model.tables.iter_mut().zip(&evidence) {
        fill(table, evidence);
    }
    model.frames_rendered = done as u32;
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` pairs of one cap's outcomes `dt_s` apart from a two-state chain with hit rate `p`
    /// and correlation `rho` per pair.
    fn chain_pairs(p: f64, rho: f64, dt_s: f64, n: usize) -> Vec<Pair> {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let outcome = |hit| Outcome {
            mussel_id: 1,
            bin: 0,
            hit,
        };
        let mut hit = rng.random::<f64>() < p;
        (0..n)
            .map(|_| {
                let then = hit;
                let p_next = p + rho * (f64::from(u8::from(then)) - p);
                hit = rng.random::<f64>() < p_next;
                Pair {
                    dt_s,
                    then: outcome(then),
                    now: outcome(hit),
                }
            })
            .collect()
    }

    fn bins(p: f64) -> Vec<RangeBin> {
        vec![RangeBin {
            frames: 1,
            hits: 1,
            p_detect: p,
            bias: [0.0; 2],
            sigma: [0.0; 2],
        }]
    }

    #[test]
    fn the_memory_of_a_markov_chain_is_its_correlation_time() {
        // ρ = 0.6 per 0.45 s: τ = −0.45 / ln 0.6 ≈ 0.881 s.
        let m = memory(&bins(0.7), &chain_pairs(0.7, 0.6, 0.45, 20_000));
        let tau = -0.45 / 0.6f64.ln();
        assert!((m.correlation - 0.6).abs() < 0.02, "{m:?}");
        assert!(
            (m.memory_s - tau).abs() < 0.05 * tau,
            "{m:?}, expected τ {tau:.3}"
        );
        assert!((m.mean_dt_s - 0.45).abs() < 1e-12);
        // Independent outcomes: no memory.
        let m = memory(&bins(0.7), &chain_pairs(0.7, 0.0, 0.45, 20_000));
        assert!(m.correlation.abs() < 0.03, "{m:?}");
        assert!(m.memory_s < 0.15, "{m:?}");
        // Too few pairs, or none: none.
        let few = chain_pairs(0.7, 0.9, 0.45, (MIN_MEMORY_PAIRS - 1) as usize);
        assert_eq!(memory(&bins(0.7), &few).memory_s, 0.0);
        assert_eq!(memory(&bins(0.7), &[]), Memory::NONE);
        // A bin every draw hits carries no evidence of memory.
        assert_eq!(
            memory(&bins(1.0), &chain_pairs(1.0, 0.5, 0.45, 100)).memory_s,
            0.0
        );
    }
}
