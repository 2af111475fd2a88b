use lagoon_engine::{World, WorldParams};
use lagoon_vessels::bench::{SWARM_APADS, swarm_world_config};
use lagoon_vessels::controller::PiGains;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{ApadId, ApadSpec, Fleet};
use std::path::Path;

fn hold(seed: u64, gains: PiGains) -> (f32, f32) {
    let mut world = World::new(
        &swarm_world_config(),
        WorldParams { dt_s: 0.01, seed },
        Path::new("."),
    )
    .unwrap();
    let apads: Vec<ApadSpec> = (0..SWARM_APADS)
        .map(|i| {
            let mut s = ApadSpec::new(ApadId(i as u32), (-60.0 + 30.0 * i as f32, 50.0));
            s.gains = gains.clone();
            s
        })
        .collect();
    let mut fleet = Fleet::spawn(&mut world, &apads, &[], &[]).unwrap();
    for a in &apads {
        fleet
            .command(
                a.id,
                Primitive::Hold {
                    target_m: [a.position_m.0, a.position_m.1],
                    heading_rad: 0.0,
                },
            )
            .unwrap();
    }
    let (mut max, mut sq, mut n) = (0.0f32, 0.0f64, 0u64);
    for k in 0..6000 {
        fleet.update(&mut world).unwrap();
        world.step();
        if k < 1000 {
            continue;
        }
        for (a, t) in fleet.apads().iter().zip(&apads) {
            if let Some(p) = a.pose(&world) {
                let e = (p.translation.x - t.position_m.0).hypot(p.translation.y - t.position_m.1);
                max = max.max(e);
                sq += (e as f64).powi(2);
                n += 1;
            }
        }
    }
    (max, (sq / n as f64).sqrt() as f32)
}

#[test]
fn zz_hold_probe() {
    let sets = [
        ("old", [60.0, 60.0, 12.0], [30.0, 30.0, 6.0]),
        ("tuned", [120.0, 120.0, 72.0], [60.0, 60.0, 36.0]),
        ("yaw-only", [60.0, 60.0, 72.0], [30.0, 30.0, 36.0]),
        ("surge1.4", [84.0, 84.0, 72.0], [42.0, 42.0, 36.0]),
        ("kp2-ki1", [120.0, 120.0, 72.0], [30.0, 30.0, 36.0]),
    ];
    for (name, kp, ki) in sets {
        let g = PiGains {
            kp,
            ki,
            integral_limit: [40.0, 40.0, 10.0],
        };
        for seed in [1u64, 2, 3] {
            let (m, r) = hold(seed, g.clone());
            println!("PROBE {name} seed {seed}: max {m:.3} rms {r:.3}");
        }
    }
}
