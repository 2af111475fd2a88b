//! The measurement model of the docking vision: cap views without rendering agree with the
//! renderer's labels; the committed calibration file loads; `ModelVision` reproduces the
//! file's detection probabilities and noise, is deterministic per seed, schedules the
//! detector as `DockingVision` does and never finds a cap out of view or under water;
//! malformed files are refused naming the field.

use lagoon_vessels::{AmusselId, ApadId};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use lagoon_camera::render::capture::{CapView, cap_views, world_snapshot};
use lagoon_camera::render::snapshot::Environment;
use lagoon_camera::render::{KinectModel, Renderer, Sensor, label_frame};
use lagoon_camera::vision::docking::{DockingVisionParams, Seen};
use lagoon_camera::vision::measurement::fit::hits;
use lagoon_camera::vision::measurement::{
    MeasurementConditions, MeasurementError, MeasurementModel, ModelVision, Source, SunClass,
};
use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::waves::{Spectrum, WaveSpec};
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{SeabedSpec, SunSpec, World, WorldConfig, WorldParams};
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::docking::ParameterSet;
use lagoon_vessels::{AmusselSpec, ApadSpec, Fleet};

fn calibration_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/calibration/vision-measurement.json")
}

fn committed() -> MeasurementModel {
    MeasurementModel::load(&calibration_path()).expect("the committed calibration loads")
}

fn world(waves: WaveSpec) -> World {
    let config = WorldConfig {
        area: vec![(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)],
        water_density_kg_m3: 1025.0,
        seabed: SeabedSpec::Flat { depth_m: 5.0 },
        waves,
        current: CurrentSpec {
            field: CurrentField::Uniform {
                velocity_m_s: (0.0, 0.0),
            },
            tide: None,
        },
        wind: WindSpec {
            speed_m_s: 0.0,
            direction_deg: 0.0,
            gust_std_m_s: 0.0,
            gust_time_s: 5.0,
            air_density_kg_m3: 1.225,
        },
        sun: SunSpec {
            azimuth_deg: 150.0,
            elevation_deg: 40.0,
        },
    };
    World::new(
        &config,
        WorldParams {
            dt_s: 0.01,
            seed: 3,
        },
        Path::new("."),
    )
    .expect("valid world")
}

#[test]
fn cap_views_agree_with_the_renderers_labels() {
    let mut world = world(WaveSpec::Irregular {
        hs_m: 0.15,
        tp_s: 2.5,
        direction_deg: 30.0,
        spreading_s: 10.0,
        components: 16,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    });
    let mut sunk = AmusselSpec::new(AmusselId(3), (2.0, -0.5), BuoyancyMode::Sink);
    sunk.depth_m = Some(1.5);
    let mussels = [
        AmusselSpec::new(AmusselId(0), (1.6, 0.3), BuoyancyMode::Surface),
        AmusselSpec::new(AmusselId(1), (3.2, -0.7), BuoyancyMode::Surface),
        AmusselSpec::new(AmusselId(2), (5.0, 0.9), BuoyancyMode::Surface),
        sunk,
        // Behind the camera.
        AmusselSpec::new(AmusselId(4), (-3.0, 0.0), BuoyancyMode::Surface),
    ];
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
        &mussels,
        &[],
    )
    .expect("fleet");
    for _ in 0..150 {
        fleet.update(&mut world).expect("update");
        world.step();
    }
    let kinect = KinectModel::default();
    let mut renderer = Renderer::new(kinect).expect("renderer");
    for sensor in [Sensor::Rgb, Sensor::Ir] {
        let views = cap_views(&world, &fleet, ApadId(0), &kinect, sensor).expect("aPad 0");
        assert_eq!(views.len(), mussels.len());
        let snapshot = world_snapshot(
            &world,
            &fleet,
            ApadId(0),
            (&kinect, sensor),
            Environment::default(),
            Vec::new(),
        )
        .expect("aPad 0");
        let frame = renderer.render(&snapshot, sensor, 1, true).expect("render");
        let labels = label_frame(&snapshot, &frame).expect("labels");
        let mut compared = 0;
        for label in &labels.caps {
            let view = views
                .iter()
                .find(|v| v.mussel_id == label.mussel_id)
                .expect("a view of every labelled cap");
            let c = view
                .centre
                .expect("labelled caps are in front of the camera");
            // Normalised upright units to pixels: 480 wide, 640 high.
            let dx = (c[0] - label.upright_centre[0]) * 240.0;
            let dy = (c[1] - label.upright_centre[1]) * 320.0;
            assert!(
                dx.hypot(dy) < 2.0,
                "{sensor:?} cap {}: view {c:?} vs label {:?}",
                label.mussel_id,
                label.upright_centre
            );
            let b = view.projected_bbox_px.expect("box");
            let l = label.projected_bbox_px;
            assert!(
                b.iter().zip(l).all(|(a, b)| (a - b).abs() < 3.0),
                "{b:?} vs {l:?}"
            );
            assert!(
                view.range_m <= label.distance_m + 1e-4,
                "horizontal range {} vs distance {}",
                view.range_m,
                label.distance_m
            );
            if label.visible {
                assert!(view.above_water && view.in_frame, "{view:?}");
                assert!(label.distance_m - view.range_m < 0.5);
            }
            compared += 1;
        }
        assert!(compared >= 3, "{sensor:?}: only {compared} labelled caps");
        let by_id = |id: u32| views.iter().find(|v| v.mussel_id == id).unwrap();
        assert!(by_id(0).in_roi && by_id(0).above_water);
        assert!(!by_id(3).above_water, "the sunk cap is under water");
        assert!(by_id(4).centre.is_none() && !by_id(4).in_frame);
        // The sun at 150° is behind-left of a camera looking along +x.
        let offset = by_id(0).sun_offset_rad.to_degrees();
        assert!((offset - 150.0).abs() < 10.0, "sun offset {offset}°");
    }
}

#[test]
fn the_committed_calibration_loads_and_has_evidence() {
    let model = committed();
    assert!(model.frames_rendered >= 1000, "{}", model.frames_rendered);
    assert!(model.command.starts_with("lagoon calibrate-vision"));
    for sensor in [Sensor::Rgb, Sensor::Ir] {
        for source in [Source::Threshold, Source::Detector] {
            let frames: u32 = model
                .tables
                .iter()
                .filter(|t| t.sensor == sensor && t.source == source)
                .flat_map(|t| &t.bins)
                .map(|b| b.frames)
                .sum();
            assert!(frames > 100, "{sensor:?} {source:?}: {frames} frames");
        }
    }
    // Glare misses come in runs: the thresholder with a low sun ahead remembers for over a
    // second in calm water, as its rendered approaches showed.
    let glare = model
        .tables
        .iter()
        .find(|t| {
            (t.sensor, t.source, t.sun, t.hs_class)
                == (Sensor::Rgb, Source::Threshold, SunClass::LowFacing, 0)
        })
        .expect("the table");
    assert!(glare.memory.pairs >= 200, "{:?}", glare.memory);
    assert!(glare.memory.memory_s > 1.0, "{:?}", glare.memory);
}

/// The conditions and a cap view that select `table` of the model, at `range_m`.
fn selecting(sun: SunClass, hs_class: usize, range_m: f32) -> (MeasurementConditions, CapView) {
    let (elevation, offset) = match sun {
        SunClass::HighAway => (50.0, 3.0),
        SunClass::HighFacing => (50.0, 0.2),
        SunClass::LowAway => (10.0, 3.0),
        SunClass::LowFacing => (10.0, -0.2),
        SunClass::Night => (-20.0, 0.0),
    };
    let conditions = MeasurementConditions {
        hs_m: [0.0, 0.2, 0.4][hs_class],
        sun_elevation_deg: elevation,
        dark: false,
    };
    (conditions, cap(range_m, offset))
}

/// A findable cap in the middle of the region of interest, 20 × 20 px.
fn cap(range_m: f32, sun_offset_rad: f32) -> CapView {
    // Upright (0.1, 0.4) is raw (u, v) = (640 − 448, 264).
    CapView {
        mussel_id: 0,
        centre: Some([0.1, 0.4]),
        projected_bbox_px: Some([182.0, 254.0, 202.0, 274.0]),
        in_frame: true,
        in_roi: true,
        above_water: true,
        range_m,
        sun_offset_rad,
    }
}

fn params(latency_s: f64) -> DockingVisionParams {
    DockingVisionParams {
        detector_latency_s: latency_s,
        ..DockingVisionParams::for_set(ParameterSet::Turbulent)
    }
}

#[test]
fn model_vision_reproduces_the_files_detection_probability_and_noise() {
    let model = Arc::new(committed());
    const DRAWS: usize = 3000;
    let mut checked = 0;
    for (t, table) in model.tables.iter().enumerate() {
        for (b, bin) in table.bins.iter().enumerate() {
            if bin.frames == 0 {
                continue;
            }
            let range = (model.range_edges_m[b] + model.range_edges_m[b + 1]) / 2.0;
            let (conditions, view) = selecting(table.sun, table.hs_class, range);
            let mut vision =
                ModelVision::new(table.sensor, &params(0.0), Arc::clone(&model), t as u64);
            let mut errors = Vec::new();
            for k in 0..DRAWS {
                let seen = vision.see(&[view], &conditions, k as f64 * 0.1, false);
                let find = match table.source {
                    Source::Threshold => seen.threshold,
                    Source::Detector => seen.detector,
                };
                // On the cap: within six σ (or the hit gate) of where the model puts it.
                if let Some(d) = find {
                    let e = d.centre();
                    let err = [e[0] - 0.1, e[1] - 0.4];
                    let near =
                        (0..2).all(|i| (err[i] - bin.bias[i]).abs() <= 6.0 * bin.sigma[i] + 0.02);
                    if near || hits(&d, &view) {
                        errors.push(err);
                    }
                }
            }
            // False finds may land on the cap: at most p_false of the misses. Draws 0.1 s
            // apart are correlated by the table's memory, which widens the mean's spread by
            // (1 + ρ) / (1 − ρ) in variance.
            let p = bin.p_detect;
            let observed = errors.len() as f64 / DRAWS as f64;
            let slack = table.false_finds.p_false * (1.0 - p);
            let rho = table.memory.rho(0.1);
            let tol =
                4.5 * (p * (1.0 - p) * (1.0 + rho) / (1.0 - rho) / DRAWS as f64).sqrt() + 1e-9;
            assert!(
                observed >= p - tol && observed <= p + tol + slack,
                "table {t} bin {b}: p_detect {p}, observed {observed} (±{tol})"
            );
            if errors.len() >= 200 && slack < 0.01 {
                let n = errors.len() as f64;
                for axis in 0..2 {
                    let mean = errors.iter().map(|e| e[axis]).sum::<f64>() / n;
                    let sd = (errors.iter().map(|e| (e[axis] - mean).powi(2)).sum::<f64>()
                        / (n - 1.0))
                        .sqrt();
                    let (bias, sigma) = (bin.bias[axis], bin.sigma[axis]);
                    assert!(
                        (sd - sigma).abs() <= 5.0 * sigma / (2.0 * n).sqrt() + 1e-5,
                        "table {t} bin {b} axis {axis}: σ {sigma}, observed {sd}"
                    );
                    assert!(
                        (mean - bias).abs() <= 5.0 * sigma / n.sqrt() + 1e-5,
                        "table {t} bin {b} axis {axis}: bias {bias}, observed {mean}"
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked} bins with evidence");
}

/// The committed model with every bin at `p_detect` `p`, no false finds and every table's
/// memory `memory_s`.
fn with_memory(p: f64, memory_s: f64) -> Arc<MeasurementModel> {
    let mut model = committed();
    for t in &mut model.tables {
        for b in &mut t.bins {
            b.p_detect = p;
        }
        t.false_finds.p_false = 0.0;
        t.memory.memory_s = memory_s;
    }
    model.validate().expect("still valid");
    Arc::new(model)
}

/// The thresholder's hits on one cap 2.5 m away, one frame every 0.1 s.
fn threshold_hits(model: Arc<MeasurementModel>, frames: usize) -> Vec<bool> {
    let mut vision = ModelVision::new(Sensor::Rgb, &params(0.0), model, 3);
    run(&mut vision, |_| vec![cap(2.5, 3.0)], frames)
        .iter()
        .map(|s| s.threshold.is_some())
        .collect()
}

/// Mean, lag-1 correlation and mean length of a run of misses.
fn runs(hits: &[bool]) -> (f64, f64, f64) {
    let x: Vec<f64> = hits.iter().map(|&h| f64::from(u8::from(h))).collect();
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let cov = x
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / (n - 1.0);
    let misses = hits.iter().filter(|h| !**h).count() as f64;
    let starts =
        hits.windows(2).filter(|w| w[0] && !w[1]).count() as f64 + f64::from(u8::from(!hits[0]));
    (mean, cov / var, misses / starts)
}

#[test]
fn misses_come_in_runs_as_long_as_the_memory_says_and_the_rate_is_kept() {
    const FRAMES: usize = 20_000;
    // No memory: independent draws, misses last 1 / p frames on average.
    let (mean, r, run) = runs(&threshold_hits(with_memory(0.5, 0.0), FRAMES));
    println!("memory 0: mean {mean:.3}, lag-1 correlation {r:.3}, mean miss run {run:.2}");
    assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
    assert!(r.abs() < 0.03, "correlation {r}");
    assert!((run - 2.0).abs() < 0.15, "miss run {run}");
    // A memory of 1 s: draws 0.1 s apart correlate by exp(−0.1) ≈ 0.905, so a miss is
    // followed by another with 1 − 0.5 (1 − 0.905) and runs last ≈ 21 frames.
    let rho = (-0.1f64).exp();
    let (mean, r, run) = runs(&threshold_hits(with_memory(0.5, 1.0), FRAMES));
    println!("memory 1 s: mean {mean:.3}, lag-1 correlation {r:.3}, mean miss run {run:.2}");
    assert!((mean - 0.5).abs() < 0.06, "mean {mean}");
    assert!((r - rho).abs() < 0.03, "correlation {r}, expected {rho:.3}");
    let expected_run = 1.0 / (0.5 * (1.0 - rho));
    assert!(
        (run - expected_run).abs() < 0.2 * expected_run,
        "miss run {run}, expected {expected_run:.1}"
    );
}

/// The committed model with every cap found (`p_detect` 1) and no false finds.
fn certain() -> Arc<MeasurementModel> {
    let mut model = committed();
    for t in &mut model.tables {
        for b in &mut t.bins {
            b.p_detect = 1.0;
        }
        t.false_finds.p_false = 0.0;
    }
    model.validate().expect("still valid");
    Arc::new(model)
}

fn run(vision: &mut ModelVision, caps: impl Fn(usize) -> Vec<CapView>, ticks: usize) -> Vec<Seen> {
    let conditions = MeasurementConditions {
        hs_m: 0.2,
        sun_elevation_deg: 45.0,
        dark: false,
    };
    (0..ticks)
        .map(|k| vision.see(&caps(k), &conditions, k as f64 * 0.1, false))
        .collect()
}

#[test]
fn the_same_seed_gives_the_same_seen_sequence() {
    let model = Arc::new(committed());
    let caps = |k: usize| vec![cap(6.0 - 0.02 * k as f32, 2.5)];
    let seq = |seed| {
        run(
            &mut ModelVision::new(Sensor::Rgb, &params(0.2), Arc::clone(&model), seed),
            caps,
            250,
        )
    };
    let a = seq(7);
    assert_eq!(a, seq(7));
    assert_ne!(a, seq(8));
    assert!(
        a.iter().any(|s| s.tracked.is_some()),
        "the tracker never output"
    );
}

#[test]
fn detector_finds_arrive_after_the_latency_and_frames_between_are_not_detected() {
    let mut vision = ModelVision::new(Sensor::Rgb, &params(0.25), certain(), 1);
    let seen = run(&mut vision, |_| vec![cap(2.5, 3.0)], 12);
    let ticks: Vec<usize> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.detector.is_some())
        .map(|(k, _)| k)
        .collect();
    // Started at 0 s, done at 0.25 s: handed on at the 0.3 s tick, restarted then, …
    assert_eq!(ticks, [3, 6, 9]);
    assert!(seen.iter().all(|s| s.threshold.is_some()));
    let mut at_once = ModelVision::new(Sensor::Rgb, &params(0.0), certain(), 1);
    assert!(
        run(&mut at_once, |_| vec![cap(2.5, 3.0)], 5)
            .iter()
            .all(|s| s.detector.is_some())
    );
}

#[test]
fn thresholder_finds_arrive_one_latency_after_their_frame() {
    // The cap is in view only on frames 2 and 5: its finds arrive a camera period later.
    let caps = |k: usize| {
        if k == 2 || k == 5 {
            vec![cap(2.5, 3.0)]
        } else {
            Vec::new()
        }
    };
    let ticks = |thresholder_latency_s| {
        let params = DockingVisionParams {
            thresholder_latency_s,
            ..params(0.0)
        };
        let mut vision = ModelVision::new(Sensor::Rgb, &params, certain(), 1);
        run(&mut vision, caps, 8)
            .iter()
            .enumerate()
            .filter(|(_, s)| s.threshold.is_some())
            .map(|(k, _)| k)
            .collect::<Vec<_>>()
    };
    assert_eq!(ticks(0.0), [2, 5]);
    assert_eq!(ticks(0.1), [3, 6]);
    // Frame 2 (0.2 s) is due at 0.45 s, the 0.5 s tick; frame 5 not before the run ends.
    assert_eq!(ticks(0.25), [5]);
}

#[test]
fn a_dark_camera_finds_nothing_not_even_false_finds() {
    // Every draw a false find when the camera works, none while it is dark.
    let mut model = committed();
    for t in &mut model.tables {
        t.false_finds.p_false = 1.0;
    }
    let model = Arc::new(model);
    for dark in [false, true] {
        let conditions = MeasurementConditions {
            hs_m: 0.2,
            sun_elevation_deg: 45.0,
            dark,
        };
        let mut vision = ModelVision::new(Sensor::Rgb, &params(0.0), Arc::clone(&model), 3);
        let finds = (0..50)
            .map(|k| vision.see(&[cap(2.5, 3.0)], &conditions, k as f64 * 0.1, false))
            .filter(|s| s.threshold.is_some() || s.detector.is_some())
            .count();
        assert_eq!(
            finds == 0,
            dark,
            "dark {dark}: {finds} of 50 frames with a find"
        );
    }
}

#[test]
fn caps_out_of_view_or_under_water_are_never_found() {
    let model = certain();
    let hidden = [
        CapView {
            in_roi: false,
            ..cap(2.0, 3.0)
        },
        CapView {
            in_frame: false,
            in_roi: false,
            ..cap(2.0, 3.0)
        },
        CapView {
            above_water: false,
            ..cap(2.0, 3.0)
        },
        // Beyond the fitted ranges.
        cap(50.0, 3.0),
    ];
    for sensor in [Sensor::Rgb, Sensor::Ir] {
        for view in hidden {
            let mut vision = ModelVision::new(sensor, &params(0.0), Arc::clone(&model), 3);
            let seen = run(&mut vision, |_| vec![view], 300);
            assert!(
                seen.iter()
                    .all(|s| s.threshold.is_none() && s.detector.is_none()),
                "{sensor:?} found {view:?}"
            );
        }
        let mut vision = ModelVision::new(sensor, &params(0.0), Arc::clone(&model), 3);
        let seen = run(&mut vision, |_| vec![cap(2.0, 3.0)], 50);
        assert!(
            seen.iter()
                .all(|s| s.threshold.is_some() && s.detector.is_some())
        );
    }
}

fn edited(edit: impl FnOnce(&mut serde_json::Value)) -> Result<MeasurementModel, MeasurementError> {
    let text = std::fs::read_to_string(calibration_path()).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut value);
    let text = serde_json::to_string_pretty(&value).unwrap();
    MeasurementModel::from_json(&text, Path::new("broken.json"))
}

#[test]
fn a_malformed_file_names_the_file_and_field() {
    let message = |r: Result<MeasurementModel, MeasurementError>| r.unwrap_err().to_string();
    let wrong_type = message(edited(|v| {
        v["tables"][3]["bins"][2]["p_detect"] = "high".into()
    }));
    assert!(
        wrong_type.starts_with("broken.json: field `tables[3].bins[2].p_detect`"),
        "{wrong_type}"
    );
    let missing = message(edited(|v| {
        v["tables"][1]["bins"][0]
            .as_object_mut()
            .unwrap()
            .remove("sigma");
    }));
    assert!(
        missing.contains("field `tables[1].bins[0]`") && missing.contains("sigma"),
        "{missing}"
    );
    let out_of_range = message(edited(|v| {
        v["tables"][5]["false_finds"]["p_false"] = 1.5.into()
    }));
    assert!(
        out_of_range.contains("field `tables[5].false_finds.p_false`"),
        "{out_of_range}"
    );
    let unknown = message(edited(|v| v["tables"][0]["colour"] = "red".into()));
    assert!(unknown.contains("field `tables[0].colour`"), "{unknown}");
    let gone = message(edited(|v| {
        v["tables"].as_array_mut().unwrap().remove(2);
    }));
    assert!(gone.contains("field `tables`"), "{gone}");
    let missing_file = MeasurementModel::load(Path::new("/nonexistent/vision.json")).unwrap_err();
    assert!(
        missing_file
            .to_string()
            .contains("/nonexistent/vision.json")
    );
}

#[test]
fn model_vision_tracks_a_cap_of_a_live_world_without_rendering() {
    let mut world = world(WaveSpec::Calm);
    let mut fleet = Fleet::spawn(
        &mut world,
        &[ApadSpec::new(ApadId(0), (0.0, 0.0))],
        &[AmusselSpec::new(
            AmusselId(0),
            (2.5, 0.2),
            BuoyancyMode::Surface,
        )],
        &[],
    )
    .expect("fleet");
    let kinect = KinectModel::default();
    let mut vision = ModelVision::new(Sensor::Rgb, &params(0.2), Arc::new(committed()), 11);
    let conditions = MeasurementConditions {
        hs_m: 0.0,
        sun_elevation_deg: world.sun().elevation_deg,
        dark: false,
    };
    let mut last = None;
    for _ in 0..30 {
        for _ in 0..10 {
            fleet.update(&mut world).expect("update");
            world.step();
        }
        let caps = cap_views(&world, &fleet, ApadId(0), &kinect, Sensor::Rgb).expect("aPad 0");
        assert!(MeasurementModel::findable(&caps[0]), "{:?}", caps[0]);
        let seen = vision.see(&caps, &conditions, world.time_s(), false);
        last = seen.tracked.map(|o| (o.position, caps[0].centre.unwrap()));
    }
    let (tracked, truth) = last.expect("the tracker outputs the cap 2.5 m ahead");
    assert!(
        (tracked[0] - f64::from(truth[0])).abs() < 0.03
            && (tracked[1] - f64::from(truth[1])).abs() < 0.03,
        "tracked {tracked:?}, cap at {truth:?}"
    );
}
