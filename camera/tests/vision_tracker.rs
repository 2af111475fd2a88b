//! The EKF against hand-computed values, the fusion formulas (eqs 2.14–2.19) and each of
//! the tracker's four heuristics.

use lagoon_camera::vision::fusion::{
    DETECTOR_VARIANCE, detector_measurement, fuse, hue_measurement, hue_variance,
};
use lagoon_camera::vision::{
    Ekf, EkfParams, Measurement, Tracker, TrackerInput, TrackerOutput, TrackerParams,
};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

fn assert_close(actual: f64, expected: f64, what: &str) {
    assert!(close(actual, expected), "{what}: {actual} != {expected}");
}

/// q = 0.5 keeps the hand computations short.
const Q_HALF: EkfParams = EkfParams {
    acceleration_psd: 0.5,
    initial_speed_variance: 0.25,
};

/// x0 = (0.2, −0.4, 0, 0), P0 = diag(0.1, 0.1, 0.25, 0.25), q = 0.5, Δt = 0.1:
/// P_xx = 0.1 + Δt² 0.25 + q Δt³/3, P_xv = Δt 0.25 + q Δt²/2, P_vv = 0.25 + q Δt.
#[test]
fn predict_matches_hand_computation() {
    let mut ekf = Ekf::new(
        Q_HALF,
        &Measurement {
            e: [0.2, -0.4],
            variance: [0.1, 0.1],
        },
    );
    ekf.predict(0.1);
    let p = ekf.covariance();
    assert_eq!(ekf.state(), [0.2, -0.4, 0.0, 0.0]);
    assert_close(p[(0, 0)], 0.102_666_666_666_666_67, "P_xx");
    assert_close(p[(0, 2)], 0.0275, "P_xv");
    assert_close(p[(2, 0)], 0.0275, "P_vx");
    assert_close(p[(2, 2)], 0.3, "P_vv");
    assert_close(p[(1, 1)], p[(0, 0)], "axes alike");
    assert_close(p[(0, 1)], 0.0, "axes independent");
}

/// Then a detector measurement (0.3, −0.4), ζ = 0.075: S = P_xx + ζ, K = (P_xx, P_xv) / S.
#[test]
fn update_matches_hand_computation() {
    let mut ekf = Ekf::new(
        Q_HALF,
        &Measurement {
            e: [0.2, -0.4],
            variance: [0.1, 0.1],
        },
    );
    ekf.predict(0.1);
    ekf.update(&detector_measurement([0.3, -0.4]));
    let x = ekf.state();
    let p = ekf.covariance();
    assert_close(x[0], 0.257_786_116_322_701_7, "ê_x");
    assert_close(x[2], 0.015_478_424_015_009_382, "v_x");
    assert_close(x[1], -0.4, "ê_y unchanged by a zero innovation");
    assert_close(x[3], 0.0, "v_y");
    assert_close(p[(0, 0)], 0.043_339_587_242_026_27, "P_xx");
    assert_close(p[(0, 2)], 0.011_608_818_011_257_037, "P_xv");
    assert_close(p[(2, 2)], 0.295_743_433_395_872_4, "P_vv");
}

/// Precise measurements (ζ = 1e-14, 10⁻¹³ of the predicted variance) at the dock's 10 Hz:
/// the Joseph-form update keeps `P` symmetric and its position variance at ζ, where
/// `(I − K H) P` loses both to round-off (asymmetry ≈ 2e-15, `P_xx` 0.6 % low).
#[test]
fn joseph_update_keeps_the_covariance_symmetric_with_precise_measurements() {
    let zeta = 1e-14;
    let precise = |e: [f64; 2]| Measurement {
        e,
        variance: [zeta, zeta],
    };
    let mut ekf = Ekf::new(EkfParams::default(), &precise([0.0, 0.0]));
    for k in 1..=200 {
        ekf.predict(0.1);
        ekf.update(&precise([0.001 * k as f64, -0.002 * k as f64]));
        let p = ekf.covariance();
        let asymmetry = (p - p.transpose()).abs().max();
        assert!(
            asymmetry <= 1e-9 * p[(0, 0)],
            "step {k}: asymmetry {asymmetry:e}"
        );
        for axis in 0..2 {
            let v = p[(axis, axis)];
            assert!(
                (v / zeta - 1.0).abs() < 1e-6,
                "step {k}: P_{axis}{axis} = {v:e}"
            );
        }
        assert!(p.cholesky().is_some(), "step {k}: P not positive definite");
    }
}

#[test]
fn constant_velocity_is_followed() {
    let mut ekf = Ekf::new(EkfParams::default(), &detector_measurement([-0.5, 0.0]));
    for k in 1..=40 {
        ekf.predict(0.1);
        ekf.update(&detector_measurement([-0.5 + 0.02 * k as f64, 0.0]));
    }
    let [x, _, vx, _] = ekf.state();
    assert!((x - 0.3).abs() < 0.02, "x {x}");
    assert!((vx - 0.2).abs() < 0.03, "v_x {vx}");
}

#[test]
fn hue_variance_spans_point_one_to_one_point_one() {
    assert_close(hue_variance(1.0), 0.1, "bottom (near)");
    assert_close(hue_variance(-1.0), 1.1, "top (far)");
    assert_close(hue_variance(0.0), 0.6, "centre");
    assert_close(hue_variance(3.0), 0.1, "clamped");
    assert_close(DETECTOR_VARIANCE, 0.075, "ζ_nn");
}

/// Hue at (0.1, 0.6): ζ_hue = 0.3; detector at (0.2, 0.5): ζ_nn = 0.075.
/// e_x = (0.3·0.2 + 0.075·0.1)/0.375 = 0.18, e_y = (0.3·0.5 + 0.075·0.6)/0.375 = 0.52,
/// ζ = 0.3·0.075/0.375 = 0.06.
#[test]
fn fusion_formulas() {
    let hue = hue_measurement([0.1, 0.6]);
    let nn = detector_measurement([0.2, 0.5]);
    let fused = fuse(Some(&hue), Some(&nn)).expect("two sources");
    assert_close(fused.e[0], 0.18, "e_x");
    assert_close(fused.e[1], 0.52, "e_y");
    assert_close(fused.variance[0], 0.06, "ζ_x");
    assert_close(fused.variance[1], 0.06, "ζ_y");
    assert_eq!(fuse(Some(&hue), None), Some(hue));
    assert_eq!(fuse(None, Some(&nn)), Some(nn));
    assert_eq!(fuse(None, None), None);
}

fn seen(time_s: f64, e: [f64; 2]) -> TrackerInput {
    TrackerInput {
        time_s,
        pan_moving: false,
        hue: None,
        detector: Some(detector_measurement(e)),
    }
}

fn nothing(time_s: f64) -> TrackerInput {
    TrackerInput {
        time_s,
        pan_moving: false,
        hue: None,
        detector: None,
    }
}

fn run(tracker: &mut Tracker, inputs: &[TrackerInput]) -> Vec<Option<TrackerOutput>> {
    inputs.iter().map(|i| tracker.step(i)).collect()
}

#[test]
fn outputs_only_after_n_consecutive_detections() {
    for (params, n) in [(TrackerParams::calm(), 6), (TrackerParams::turbulent(), 3)] {
        let mut tracker = Tracker::new(params);
        let inputs: Vec<_> = (0..n + 2)
            .map(|k| seen(0.1 * k as f64, [0.1, 0.2]))
            .collect();
        let out = run(&mut tracker, &inputs);
        assert!(out[..n - 1].iter().all(Option::is_none), "n = {n}: {out:?}");
        assert!(out[n - 1..].iter().all(Option::is_some), "n = {n}: {out:?}");
    }
    // A gap before confirmation restarts the count.
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let out = run(
        &mut tracker,
        &[
            seen(0.0, [0.0, 0.0]),
            seen(0.1, [0.0, 0.0]),
            nothing(0.2),
            seen(0.3, [0.0, 0.0]),
            seen(0.4, [0.0, 0.0]),
            seen(0.5, [0.0, 0.0]),
        ],
    );
    assert_eq!(out.iter().filter(|o| o.is_some()).count(), 1, "{out:?}");
    assert!(out[5].is_some());
}

#[test]
fn measurements_while_the_pan_moves_are_ignored() {
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let moving = |t: f64| TrackerInput {
        pan_moving: true,
        hue: Some(hue_measurement([0.5, 0.5])),
        ..seen(t, [0.5, 0.5])
    };
    let out = run(
        &mut tracker,
        &[moving(0.0), moving(0.1), moving(0.2), moving(0.3)],
    );
    assert!(out.iter().all(Option::is_none));
    assert!(!tracker.is_tracking());
    assert_eq!(tracker.streak(), 0);
    // Once aligned, the same measurements count.
    let out = run(
        &mut tracker,
        &[
            seen(0.4, [0.5, 0.5]),
            seen(0.5, [0.5, 0.5]),
            seen(0.6, [0.5, 0.5]),
        ],
    );
    let last = out[2].expect("confirmed after 3");
    assert!((last.position[0] - 0.5).abs() < 1e-9);
}

#[test]
fn outputs_outside_the_region_of_interest_are_discarded() {
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let inputs: Vec<_> = (0..5).map(|k| seen(0.1 * k as f64, [0.95, 0.0])).collect();
    assert!(run(&mut tracker, &inputs)[4].is_some());
    // The cap leaves the image to the right: the estimate crosses +1 and is withheld.
    let leaving: Vec<_> = (5..15)
        .map(|k| seen(0.1 * k as f64, [1.0 + 0.1 * (k - 4) as f64, 0.0]))
        .collect();
    let out = run(&mut tracker, &leaving);
    assert!(out.last().expect("steps").is_none(), "{out:?}");
    assert!(
        tracker.is_tracking(),
        "state kept, only the output is discarded"
    );
    assert!(out.iter().flatten().all(|o| o.position[0] <= 1.0));
}

#[test]
fn flushes_after_three_seconds_without_measurements() {
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let inputs: Vec<_> = (0..3).map(|k| seen(0.1 * k as f64, [0.0, 0.3])).collect();
    assert!(run(&mut tracker, &inputs)[2].is_some());
    // Coasting on predictions up to 3 s after the last measurement (t = 0.2 s)...
    let coast: Vec<_> = (3..=31).map(|k| nothing(0.1 * k as f64)).collect();
    let out = run(&mut tracker, &coast);
    assert!(out.iter().all(Option::is_some), "{out:?}");
    // ...then flushed.
    assert!(tracker.step(&nothing(3.3)).is_none());
    assert!(!tracker.is_tracking());
    // A new track must be confirmed again.
    let again: Vec<_> = (34..37)
        .map(|k| seen(0.1 * k as f64, [-0.4, 0.1]))
        .collect();
    let out = run(&mut tracker, &again);
    assert!(out[0].is_none() && out[1].is_none());
    let o = out[2].expect("re-confirmed");
    assert!(
        (o.position[0] + 0.4).abs() < 1e-9,
        "starts at the new measurement"
    );
}

/// A docking-like approach: the cap drifts sideways while it comes nearer (e_y from −0.4 to
/// 0.9 over 12 s), both sources measuring at 10 Hz with noise proportional to their variance
/// models (σ = 0.1 √ζ) and dropping frames. The tracker's RMS position error after it
/// confirms is lower than either source's alone.
/// Hue at a blob 0.3 units from the cap: the detector (no prediction yet), then the source
/// nearer the prediction, is kept; sources that agree are fused.
#[test]
fn disagreeing_sources_keep_the_one_nearer_the_prediction() {
    let both = |t: f64, hue: [f64; 2], nn: [f64; 2]| TrackerInput {
        time_s: t,
        pan_moving: false,
        hue: Some(hue_measurement(hue)),
        detector: Some(detector_measurement(nn)),
    };
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let out = run(
        &mut tracker,
        &[
            both(0.0, [0.5, 0.2], [0.2, 0.2]),
            both(0.1, [0.2, 0.2], [0.2, 0.2]),
            seen(0.2, [0.2, 0.2]),
        ],
    );
    let o = out[2].expect("three detections");
    assert!(
        (o.position[0] - 0.2).abs() < 1e-9,
        "the blob was fused: {o:?}"
    );
    // The detector now jumps to a distractor while hue stays on the cap.
    let o = tracker
        .step(&both(0.3, [0.21, 0.2], [-0.3, 0.2]))
        .expect("tracking");
    assert!(
        (o.position[0] - 0.21).abs() < 0.005,
        "kept the far source: {o:?}"
    );
    // Agreeing within the gate: fused by eqs. 2.16-2.19, between the two.
    let o = tracker
        .step(&both(0.4, [0.25, 0.2], [0.2, 0.2]))
        .expect("tracking");
    assert!(o.position[0] > 0.2 && o.position[0] < 0.25, "{o:?}");
}

/// Noise as measured on rendered approaches (BENCHMARKS.md § Vision): hue's box is the cap's
/// red pixels, nearly exact, but one frame in twenty it picks another red blob; the
/// detector's box centre scatters by ≈ 0.003 units and misses two frames in five. The cap's
/// image track drifts with the approach and shakes with the aPad's pitch and roll.
#[test]
fn fused_track_beats_either_source_on_an_approach() {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Box–Muller standard normal.
    let unit = |rng: &mut ChaCha8Rng| {
        let (u1, u2): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mut tracker = Tracker::new(TrackerParams::turbulent());
    let (mut err_hue, mut err_nn, mut err_fused) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..200 {
        let t = 0.1 * k as f64;
        let shake = |f: f64, phase: f64| 0.04 * (std::f64::consts::TAU * f * t + phase).sin();
        let truth = [
            0.3 * (0.4 * t).sin() + shake(0.5, 0.0),
            -0.4 + 1.3 * t / 20.0 + shake(0.4, 1.0),
        ];
        let noisy = |sigma: f64, rng: &mut ChaCha8Rng| {
            [truth[0] + sigma * unit(rng), truth[1] + sigma * unit(rng)]
        };
        let hue = (rng.random::<f64>() < 0.8).then(|| {
            let e = if rng.random::<f64>() < 0.05 {
                [truth[0] + 0.3, truth[1] - 0.1]
            } else {
                noisy(0.0005, &mut rng)
            };
            hue_measurement(e)
        });
        let nn = (rng.random::<f64>() < 0.6).then(|| detector_measurement(noisy(0.003, &mut rng)));
        let out = tracker.step(&TrackerInput {
            time_s: t,
            pan_moving: false,
            hue,
            detector: nn,
        });
        let dist = |e: [f64; 2]| ((e[0] - truth[0]).powi(2) + (e[1] - truth[1]).powi(2)).sqrt();
        if let (Some(o), Some(h), Some(n)) = (out, hue, nn) {
            err_fused.push(dist(o.position));
            err_hue.push(dist(h.e));
            err_nn.push(dist(n.e));
        }
    }
    let rms = |v: &[f64]| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt();
    let (h, n, f) = (rms(&err_hue), rms(&err_nn), rms(&err_fused));
    assert!(err_fused.len() > 50, "{} joint steps", err_fused.len());
    assert!(
        f < h && f < n,
        "RMS error: fused {f:.4}, hue {h:.4}, detector {n:.4}"
    );
}
