//! Quick run of the swarm benchmark: `cargo run --release -p lagoon-vessels --example swarm_bench`.
fn main() -> Result<(), lagoon_vessels::VesselError> {
    let b = lagoon_vessels::bench::run_swarm(1, 5.0, 10.0)?;
    println!("{b:?}");
    Ok(())
}
