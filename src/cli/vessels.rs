//! Vessel commands: `lagoon bench vessels`.

use lagoon_vessels::bench::{SWARM_AMUSSELS, SWARM_APADS, run_swarm_median};

/// Simulated seconds run before timing starts (floaters settle, sunk nodes fall asleep).
const WARMUP_S: f64 = 10.0;
/// Simulated seconds timed per run.
const MEASURED_S: f64 = 30.0;
/// Runs; the median is reported.
const RUNS: usize = 3;

/// `lagoon bench vessels`: prints the vessel figures; with `json` the last line is JSON.
pub fn bench(json: bool) -> anyhow::Result<()> {
    let b = run_swarm_median(1, RUNS, WARMUP_S, MEASURED_S)?;
    let cpu = b.cpu_s.map_or("n/a".to_string(), |c| format!("{c:.2} s"));
    println!(
        "swarm: {SWARM_APADS} aPads holding position, {SWARM_AMUSSELS} aMussels (half floating), \
         irregular sea (32 components), current, wind, dt 0.01 s, one thread, median of {RUNS} runs: \
         {:.1} s simulated \
         in {cpu} CPU / {:.2} s wall; real-time factor {:.1} (CPU), {:.1} (wall); aPads within \
         {:.2} m of their hold points",
        b.sim_s, b.wall_s, b.rtf, b.rtf_wall, b.max_hold_error_m
    );
    if json {
        println!(
            "{}",
            serde_json::json!({
                "rtf_swarm_vessels": b.rtf,
                "rtf_swarm_vessels_wall": b.rtf_wall,
                "sim_s": b.sim_s,
                "cpu_s": b.cpu_s,
                "wall_s": b.wall_s,
                "steps": b.steps,
                "max_hold_error_m": b.max_hold_error_m,
                "apads": SWARM_APADS,
                "amussels": SWARM_AMUSSELS,
            })
        );
    }
    Ok(())
}
