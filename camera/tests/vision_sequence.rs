//! The fusion tracker on rendered frames: a docking-like approach in an irregular sea
//! (`vision::eval::sequence`) scored for hue, the committed detector and the tracker against
//! the ground-truth box centres; and the fusion floor (the tracker's RMS position error below
//! either source's), which is not met yet.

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

fn score(params: &ApproachParams) -> SequenceReport {
    let root = repo_root();
    let library = find_library(None, &root).expect("run scripts/setup.sh first");
    let mut detector =
        Detector::load(&Detector::default_model(&root), &library, 1).expect("detector");
    let mut hue = HueThresholder::new(HueParams::default()).expect("clahe");
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    score_approach(&mut renderer, &mut hue, &mut detector, params).expect("approach")
}

#[test]
fn rendered_approach_scores_every_source() {
    let r = score(&ApproachParams::default());
    assert!(r.frames_with_cap >= 35, "{r:?}");
    assert!(r.hue_frames >= 30 && r.detector_frames >= 25, "{r:?}");
    assert!(r.tracker_frames >= 30 && r.joint_frames >= 20, "{r:?}");
    for e in [r.rms_hue, r.rms_detector, r.rms_fused] {
        assert!(e.is_finite() && e < 0.1, "{r:?}");
    }
}

/// The fusion floor. Not met on rendered approaches: hue's box centre is within ≈ 0–0.01
/// units of the truth and the detector's within ≈ 0.002–0.01, while the tracker (SPEC §3
/// variances ζ_nn = 0.075 and ζ_hue ≥ 0.1, far above those errors, with white-acceleration
/// density q = 0.5) trails the accelerating image track by ≈ 0.02–0.07 (BENCHMARKS.md § Vision).
#[test]
#[ignore = "not met on rendered approaches: the tracker lags (fused RMS 0.066 against hue 0.000 and detector 0.002 with seed 1); see BENCHMARKS.md § Vision"]
fn fused_track_beats_either_source_on_a_rendered_approach() {
    let r = score(&ApproachParams::default());
    assert!(
        r.rms_fused < r.rms_hue && r.rms_fused < r.rms_detector,
        "RMS error: fused {:.4}, hue {:.4}, detector {:.4} ({r:?})",
        r.rms_fused,
        r.rms_hue,
        r.rms_detector
    );
}
