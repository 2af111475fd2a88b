//! The fusion tracker on rendered frames: a docking-like approach in an irregular sea
//! (`vision::eval::sequence`) scored for hue, the committed detector and the tracker against
//! the ground-truth box centres; and the fusion floor (the tracker's RMS position error below
//! either source's).

use lagoon_camera::render::{KinectModel, Renderer};
use lagoon_camera::vision::detector::Detector;
use lagoon_camera::vision::eval::sequence::{
    ApproachParams, SequenceReport, approach_snapshots, score_approach,
};
use lagoon_camera::vision::runtime::{find_library, repo_root};
use lagoon_camera::vision::{HueParams, HueThresholder};

#[test]
fn approach_closes_on_the_cap() {
    let p = ApproachParams::default();
    let snapshots = approach_snapshots(&p);
    assert_eq!(snapshots.len(), p.steps);
    let gap = |s: &lagoon_camera::render::WorldSnapshot| {
        let a = s.apads[0].world_from_body.position_m;
        let m = s.mussels[0].world_from_body.position_m;
        (m[0] - a[0]).hypot(m[1] - a[1])
    };
    let (first, last) = (gap(&snapshots[0]), gap(&snapshots[p.steps - 1]));
    assert!(first > 3.0 && last < 1.8, "gap {first:.2} m → {last:.2} m");
}

/// Hue, the committed detector and the tracker on `approaches`, pooled.
fn score(approaches: &[ApproachParams]) -> SequenceReport {
    let root = repo_root();
    let library = find_library(None, &root).expect("run scripts/setup.sh first");
    let mut detector =
        Detector::load(&Detector::default_model(&root), &library, 1).expect("detector");
    let mut hue = HueThresholder::new(HueParams::default()).expect("clahe");
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let reports: Vec<SequenceReport> = approaches
        .iter()
        .map(|p| score_approach(&mut renderer, &mut hue, &mut detector, p).expect("approach"))
        .collect();
    SequenceReport::pooled(&reports)
}

#[test]
fn rendered_approach_scores_every_source() {
    let r = score(&[ApproachParams::default()]);
    assert!(r.frames_with_cap >= 35, "{r:?}");
    assert!(r.hue_frames >= 30 && r.detector_frames >= 25, "{r:?}");
    assert!(r.tracker_frames >= 30 && r.joint_frames >= 20, "{r:?}");
    for e in [r.rms_hue, r.rms_detector, r.rms_fused] {
        assert!(e.is_finite() && e < 0.1, "{r:?}");
    }
}

/// The fusion floor, over eight rendered approaches (seeds 1–4, Hs 0.2 and 0.4 m, 60 frames
/// each): the tracker's RMS position error below either source's. Hue's box is the cap's red
/// pixels, nearly exact, but now and then another red blob; the detector's centre scatters
/// by ≈ 0.003 units. The disagreement gate drops the blob, the fusion averages the rest.
#[test]
fn fused_track_beats_either_source_on_rendered_approaches() {
    let approaches: Vec<ApproachParams> = [0.2, 0.4]
        .into_iter()
        .flat_map(|hs_m| {
            (1..=4).map(move |seed| ApproachParams {
                seed,
                hs_m,
                steps: 60,
                ..ApproachParams::default()
            })
        })
        .collect();
    let r = score(&approaches);
    assert!(r.joint_frames >= 300, "{r:?}");
    assert!(
        r.rms_fused < r.rms_hue && r.rms_fused < r.rms_detector,
        "RMS error: fused {:.4}, hue {:.4}, detector {:.4} ({r:?})",
        r.rms_fused,
        r.rms_hue,
        r.rms_detector
    );
}

/// The docking vision's thresholder runs as a pipeline on its own thread: with a latency of
/// one camera period, each tick gets the find the same-tick vision made of the frame before.
#[test]
fn thresholder_finds_arrive_one_camera_period_late() {
    use lagoon_camera::render::Sensor;
    use lagoon_camera::vision::docking::{DockingVision, DockingVisionParams};
    use lagoon_vessels::docking::ParameterSet;

    let p = ApproachParams {
        steps: 12,
        ..ApproachParams::default()
    };
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let frames: Vec<_> = approach_snapshots(&p)
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let frame = renderer.render(s, Sensor::Rgb, p.seed ^ k as u64, true);
            (s.time_s, frame.expect("frame"))
        })
        .collect();
    let finds = |thresholder_latency_s| {
        let params = DockingVisionParams {
            thresholder_latency_s,
            ..DockingVisionParams::for_set(ParameterSet::Turbulent)
        };
        let mut vision = DockingVision::new(Sensor::Rgb, &params, None).expect("vision");
        frames
            .iter()
            .map(|(t, f)| vision.see(f, *t, false).expect("seen").threshold)
            .collect::<Vec<_>>()
    };
    let (now, late) = (finds(0.0), finds(p.dt_s));
    assert!(now.iter().filter(|f| f.is_some()).count() >= 8, "{now:?}");
    assert_eq!(late[0], None, "nothing has arrived at the first tick");
    assert_eq!(late[1..], now[..now.len() - 1]);
}
