//! Prints the approach of an aMussel into dock 0 (debug aid).
use std::path::Path;

use lagoon_engine::rapier3d::math::Vector;
use lagoon_engine::{SeabedSpec, World, WorldConfig, WorldParams};
use lagoon_vessels::buoyancy_engine::BuoyancyMode;
use lagoon_vessels::geometry::AMUSSEL_NECK_CENTRE;
use lagoon_vessels::primitives::Primitive;
use lagoon_vessels::{AmusselSpec, ApadSpec, Fleet};

fn main() -> Result<(), lagoon_vessels::VesselError> {
    let lateral: f32 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(0.0);
    let config = WorldConfig {
        area: vec![(-100.0, -100.0), (100.0, -100.0), (100.0, 100.0), (-100.0, 100.0)],
        water_density_kg_m3: 1025.0,
        seabed: SeabedSpec::Flat { depth_m: 4.0 },
        waves: Default::default(),
        current: Default::default(),
        wind: Default::default(),
        sun: Default::default(),
    };
    let mut world = World::new(&config, WorldParams { dt_s: 0.01, seed: 7 }, Path::new("."))?;
    let mussel = AmusselSpec::new(0, (1.3, lateral), BuoyancyMode::Surface);
    let mut fleet = Fleet::spawn(&mut world, &[ApadSpec::new(0, (0.0, 0.0))], &[mussel], &[])?;
    for _ in 0..300 {
        fleet.update(&mut world)?;
        world.step();
    }
    fleet.command(0, Primitive::Velocity { nu: [0.15, 0.0, 0.0] })?;
    for k in 0..1200 {
        fleet.update(&mut world)?;
        world.step();
        if k % 50 == 0 {
            let a = fleet.apad(0).and_then(|a| a.pose(&world)).unwrap();
            let m = fleet.amussels()[0].pose(&world).unwrap();
            let c = a.inverse_transform_point(m.transform_point(AMUSSEL_NECK_CENTRE));
            let tilt = (m.rotation * Vector::Z).z.acos().to_degrees();
            let h = lagoon_vessels::fleet::heading_rad(a.rotation).to_degrees();
            println!("hdg {h:5.2} t {:5.2} coil in aPad frame {:6.3} {:6.3} {:6.3} tilt {tilt:5.1} slot {:?}", k as f32 * 0.01, c.x, c.y, c.z, fleet.apad(0).unwrap().docks()[0].slot);
        }
    }
    Ok(())
}
