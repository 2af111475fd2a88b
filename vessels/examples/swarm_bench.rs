//! Quick run of the swarm benchmark with a time split:
//! `cargo run --release -p lagoon-vessels --example swarm_bench`.
use std::time::Instant;

fn main() -> Result<(), lagoon_vessels::VesselError> {
    let (mut world, mut fleet) = lagoon_vessels::bench::swarm_scene(1)?;
    for _ in 0..500 {
        fleet.update(&mut world)?;
        world.step();
    }
    let (mut tf, mut tw) = (0.0, 0.0);
    for _ in 0..1000 {
        let a = Instant::now();
        fleet.update(&mut world)?;
        let b = Instant::now();
        world.step();
        tf += (b - a).as_secs_f64();
        tw += b.elapsed().as_secs_f64();
    }
    let sleeping = world
        .physics()
        .bodies
        .iter()
        .filter(|(_, b)| b.is_sleeping())
        .count();
    println!("fleet {tf:.3} s, world {tw:.3} s per 10 s simulated; sleeping bodies {sleeping}");
    println!("{:?}", lagoon_vessels::bench::run_swarm(1, 10.0, 60.0)?);
    Ok(())
}
