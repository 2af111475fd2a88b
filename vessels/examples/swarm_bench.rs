//! The swarm benchmark as `lagoon bench vessels` runs it, without the root package:
//! `cargo run --release -p lagoon-vessels --example swarm_bench`.

fn main() -> Result<(), lagoon_vessels::VesselError> {
    let b = lagoon_vessels::bench::run_swarm_median(1, 3, 10.0, 30.0)?;
    println!("{b:?}");
    Ok(())
}
