//! The closed loop keeps its memory flat: a long attempt (render, thresholder, detector,
//! tracker every camera tick) must not grow resident memory. Alone in its test binary, so
//! that no other test allocates beside it.

use lagoon::closed_loop::{DockingLoop, LoopParams, load_detector};
use lagoon::scenario::Scenario;
use lagoon_camera::render::{KinectModel, Renderer};

/// Resident set size of this process (bytes), from `/proc/self/statm`.
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[test]
fn resident_memory_stays_flat_over_300_camera_ticks() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/dock-calm.ron");
    let mut scenario = Scenario::load(&path).unwrap();
    // Nothing to find: the loop searches, rendering and running every stage, until it times out.
    scenario.amussels.clear();
    let mut sim = scenario.build(path.parent().unwrap(), "dock-calm").unwrap();
    let mut renderer = Renderer::new(KinectModel::default()).unwrap();
    let mut detector = load_detector().unwrap();
    // As `lagoon dock` runs it: the scenario's camera conditions, the detector on its thread
    // with 0.2 s of latency.
    let params = LoopParams::for_scenario(&scenario).unwrap();
    let mut run =
        DockingLoop::new(&mut sim, &mut renderer, Some(&mut detector), &params, 40.0).unwrap();
    // Warm-up: allocators, ONNX Runtime's arena and the driver's caches settle.
    for _ in 0..50 {
        run.tick(&mut sim).unwrap().expect("still searching");
    }
    let before = resident_bytes();
    let mut frames = 0;
    for _ in 0..300 {
        let out = run.tick(&mut sim).unwrap().expect("still searching");
        frames += usize::from(out.frame.is_some());
    }
    let grown_mb = (resident_bytes() as f64 - before as f64) / 1e6;
    println!("resident memory grew {grown_mb:.1} MB over {frames} rendered ticks");
    assert_eq!(frames, 300, "every tick rendered and ran the vision");
    // The lavapipe leak this guards against grew it by ≈ 1.4 MB a tick (≈ 430 MB here).
    assert!(grown_mb < 50.0, "resident memory grew {grown_mb:.1} MB");
}
