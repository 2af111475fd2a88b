//! Physics of the water world against analytic answers (issue: engine tests 1–7).

use std::path::Path;

use lagoon_engine::current::{CurrentField, CurrentSpec};
use lagoon_engine::hydrodynamics::{HydroCoefficients, WindExposure, free_decay_speed};
use lagoon_engine::hydrostatics::{HullMesh, HullPart};
use lagoon_engine::rapier3d::math::{Pose, Rotation, Vector};
use lagoon_engine::rapier3d::prelude::*;
use lagoon_engine::waves::{GRAVITY_M_S2, Spectrum, WaveSpec};
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{HydroBody, SeabedSpec, SunSpec, World, WorldConfig, WorldParams};

const RHO: f32 = 1025.0;
const DEPTH: f32 = 5.0;

fn config(waves: WaveSpec, current: CurrentSpec) -> WorldConfig {
    WorldConfig {
        area: vec![
            (-100.0, -100.0),
            (100.0, -100.0),
            (100.0, 100.0),
            (-100.0, 100.0),
        ],
        water_density_kg_m3: RHO,
        seabed: SeabedSpec::Flat { depth_m: DEPTH },
        waves,
        current,
        wind: WindSpec::default(),
        sun: SunSpec::default(),
    }
}

fn world(waves: WaveSpec, current: CurrentSpec) -> World {
    World::new(
        &config(waves, current),
        WorldParams {
            dt_s: 0.01,
            seed: 7,
        },
        Path::new("."),
    )
    .unwrap()
}

/// Adds a box of half extents `half` and mass `mass` centred at `pos`, rotated by `rotation`.
fn add_box(
    world: &mut World,
    half: [f32; 3],
    mass: f32,
    pos: Vector,
    rotation: Rotation,
    coefficients: HydroCoefficients,
) -> RigidBodyHandle {
    let volume = 8.0 * half[0] * half[1] * half[2];
    let hydro = HydroBody {
        hull: HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::from(half))]),
        coefficients,
        wind: WindExposure::default(),
        potential: None,
    };
    world
        .add_body(
            RigidBodyBuilder::dynamic().pose(Pose::from_parts(pos, rotation)),
            vec![ColliderBuilder::cuboid(half[0], half[1], half[2]).density(mass / volume)],
            Some(hydro),
        )
        .unwrap()
}

fn z_of(world: &World, h: RigidBodyHandle) -> f32 {
    world.physics().bodies[h].translation().z
}

#[test]
fn archimedes_draft_and_sinking() {
    let mut w = world(WaveSpec::Calm, CurrentSpec::default());
    let half = [0.5, 0.5, 0.2];
    let mass = 200.0;
    let coeffs = HydroCoefficients::bluff_body(half, RHO);
    let floating = add_box(
        &mut w,
        half,
        mass,
        Vector::new(0.0, 0.0, 0.05),
        Rotation::IDENTITY,
        coeffs,
    );
    let sinking = add_box(
        &mut w,
        half,
        800.0,
        Vector::new(5.0, 0.0, 0.0),
        Rotation::IDENTITY,
        coeffs,
    );
    for _ in 0..3000 {
        w.step();
    }
    let draft = mass / (RHO * 1.0 * 1.0);
    let expected_centre = half[2] - draft;
    let z = z_of(&w, floating);
    assert!(
        (z - expected_centre).abs() < 1e-3,
        "centre z {z}, analytic {expected_centre}"
    );
    let bed = z_of(&w, sinking);
    assert!(
        (bed - (-DEPTH + half[2])).abs() < 0.01,
        "sunk box centre {bed}"
    );
}

#[test]
fn heave_period_matches_the_analytic_natural_period() {
    let mut w = world(WaveSpec::Calm, CurrentSpec::default());
    let half = [0.5, 0.5, 0.2];
    let mass = 200.0;
    let a33 = 150.0;
    let coeffs = HydroCoefficients {
        added_mass: [0.0, 0.0, a33, 0.0, 0.0, 0.0],
        ..Default::default()
    };
    let draft = mass / RHO;
    let z_eq = half[2] - draft;
    let h = add_box(
        &mut w,
        half,
        mass,
        Vector::new(0.0, 0.0, z_eq + 0.02),
        Rotation::IDENTITY,
        coeffs,
    );
    // Added mass scales with the submerged fraction: s = draft / height at equilibrium.
    let s = draft / (2.0 * half[2]);
    let stiffness = RHO * GRAVITY_M_S2 * 1.0;
    let period = std::f32::consts::TAU * ((mass + s * a33) / stiffness).sqrt();
    let mut crossings = Vec::new();
    let mut prev = z_of(&w, h) - z_eq;
    for _ in 0..1000 {
        w.step();
        let d = z_of(&w, h) - z_eq;
        if prev > 0.0 && d <= 0.0 {
            crossings.push(w.time_s() as f32 - w.dt_s() * d / (d - prev));
        }
        prev = d;
    }
    assert!(crossings.len() >= 5, "{crossings:?}");
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f32;
    assert!(
        (measured - period).abs() / period < 0.05,
        "measured {measured} s, analytic {period} s"
    );
}

#[test]
fn surge_decay_matches_linear_plus_quadratic_closed_form() {
    let mut w = world(WaveSpec::Calm, CurrentSpec::default());
    let half = [0.5, 0.5, 0.2];
    let mass = 200.0;
    let (d_l, d_q, a11) = (40.0, 120.0, 60.0);
    let coeffs = HydroCoefficients {
        linear: [d_l, 0.0, 0.0, 0.0, 0.0, 0.0],
        quadratic: [d_q, 0.0, 0.0, 0.0, 0.0, 0.0],
        added_mass: [a11, 0.0, 0.0, 0.0, 0.0, 0.0],
    };
    let z_eq = half[2] - mass / RHO;
    let h = add_box(
        &mut w,
        half,
        mass,
        Vector::new(0.0, 0.0, z_eq),
        Rotation::IDENTITY,
        coeffs,
    );
    w.physics_mut().bodies[h].set_linvel(Vector::new(1.0, 0.0, 0.0), true);
    let s = f64::from(mass / RHO / (2.0 * half[2]));
    let m_eff = f64::from(mass) + s * f64::from(a11);
    for step in 1..=1000 {
        w.step();
        if step % 100 == 0 {
            let u = f64::from(w.physics().bodies[h].linvel().x);
            let expected = free_decay_speed(
                m_eff,
                s * f64::from(d_l),
                s * f64::from(d_q),
                1.0,
                w.time_s(),
            );
            assert!(
                (u - expected).abs() / expected < 0.02,
                "t {} u {u} expected {expected}",
                w.time_s()
            );
        }
    }
}

/// A body's eddy adds to the current in the water it feels: a neutral box in a uniform
/// current with an eddy of its own reaches their sum; a box beside it without one, the
/// current alone. A non-finite eddy is refused.
#[test]
fn a_bodys_eddy_adds_to_the_current_it_feels() {
    let uniform = CurrentSpec {
        field: CurrentField::Uniform {
            velocity_m_s: (0.1, 0.0),
        },
        tide: None,
    };
    let mut w = world(WaveSpec::Calm, uniform);
    let half = [0.2, 0.2, 0.2];
    let neutral = RHO * 0.4 * 0.4 * 0.4;
    let coeffs = HydroCoefficients::bluff_body(half, RHO);
    let at = |x: f32| Vector::new(x, 0.0, -2.0);
    let with = add_box(&mut w, half, neutral, at(0.0), Rotation::IDENTITY, coeffs);
    let without = add_box(&mut w, half, neutral, at(5.0), Rotation::IDENTITY, coeffs);
    w.set_eddy(with, [0.1, -0.2]).unwrap();
    assert!(w.set_eddy(with, [f32::NAN, 0.0]).is_err());
    for _ in 0..6000 {
        w.step();
    }
    let v = |h: RigidBodyHandle| w.physics().bodies[h].linvel();
    let sum = Vector::new(0.2, -0.2, 0.0);
    assert!(
        (v(with) - sum).length() / sum.length() < 0.02,
        "{:?}",
        v(with)
    );
    let current = Vector::new(0.1, 0.0, 0.0);
    assert!((v(without) - current).length() < 0.002, "{:?}", v(without));
}

#[test]
fn neutral_body_reaches_uniform_current_and_follows_a_gridded_field() {
    let uniform = CurrentSpec {
        field: CurrentField::Uniform {
            velocity_m_s: (0.3, -0.1),
        },
        tide: None,
    };
    let mut w = world(WaveSpec::Calm, uniform);
    let half = [0.2, 0.2, 0.2];
    let neutral = RHO * 0.4 * 0.4 * 0.4;
    let coeffs = HydroCoefficients::bluff_body(half, RHO);
    let h = add_box(
        &mut w,
        half,
        neutral,
        Vector::new(0.0, 0.0, -2.0),
        Rotation::IDENTITY,
        coeffs,
    );
    for _ in 0..6000 {
        w.step();
    }
    let v = w.physics().bodies[h].linvel();
    let target = Vector::new(0.3, -0.1, 0.0);
    assert!(
        (v - target).length() / target.length() < 0.02,
        "velocity {v:?}"
    );

    // A sheared gridded field: u grows with y from 0.1 to 0.5 m/s across 40 m.
    let dir = std::env::temp_dir().join(format!("lagoon-current-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("x_m,y_m,u_m_s,v_m_s\n");
    for iy in 0..=4 {
        for ix in 0..=4 {
            let y = -20.0 + 10.0 * iy as f32;
            csv += &format!(
                "{},{},{},{}\n",
                -200.0 + 100.0 * ix as f32,
                y,
                0.3 + 0.01 * y,
                0.0
            );
        }
    }
    std::fs::write(dir.join("field.csv"), csv).unwrap();
    let grid = CurrentSpec {
        field: CurrentField::Grid {
            file: "field.csv".into(),
        },
        tide: None,
    };
    let mut w = World::new(
        &config(WaveSpec::Calm, grid),
        WorldParams {
            dt_s: 0.01,
            seed: 1,
        },
        &dir,
    )
    .unwrap();
    let probes: Vec<_> = [-15.0, 0.0, 12.0]
        .iter()
        .map(|&y| {
            (
                y,
                add_box(
                    &mut w,
                    half,
                    neutral,
                    Vector::new(0.0, y, -2.0),
                    Rotation::IDENTITY,
                    coeffs,
                ),
            )
        })
        .collect();
    for _ in 0..6000 {
        w.step();
    }
    for (y, h) in probes {
        let v = w.physics().bodies[h].linvel();
        let expected = 0.3 + 0.01 * y;
        assert!(
            (v.x - expected).abs() / expected < 0.02 && v.y.abs() < 0.01,
            "y {y}: {v:?} vs {expected}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn small_buoy_follows_a_long_wave_and_a_tilted_box_rights_itself() {
    let wave = WaveSpec::Regular {
        height_m: 0.2,
        period_s: 6.0,
        direction_deg: 0.0,
    };
    let mut w = world(wave, CurrentSpec::default());
    let (r, height) = (0.1f32, 0.6f32);
    let mass = 500.0 * std::f32::consts::PI * r * r * height;
    let hydro = HydroBody {
        hull: HullMesh::new(vec![HullPart::cylinder(Vector::ZERO, r, height / 2.0, 16)]),
        coefficients: HydroCoefficients::bluff_body([r, r, height / 2.0], RHO),
        wind: WindExposure::default(),
        potential: None,
    };
    let buoy = w
        .add_body(
            RigidBodyBuilder::dynamic(),
            vec![
                ColliderBuilder::cylinder(height / 2.0, r)
                    .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
                    .density(mass / (std::f32::consts::PI * r * r * height)),
            ],
            Some(hydro),
        )
        .unwrap();
    let tilted = add_box(
        &mut w,
        [0.5, 0.5, 0.2],
        200.0,
        Vector::new(10.0, 0.0, 0.0),
        Rotation::from_rotation_x(20f32.to_radians()),
        HydroCoefficients::bluff_body([0.5, 0.5, 0.2], RHO),
    );
    let (mut heave, mut eta) = (Vec::new(), Vec::new());
    for step in 0..4800 {
        w.step();
        if step >= 1200 {
            let p = w.physics().bodies[buoy].translation();
            heave.push(f64::from(p.z));
            eta.push(f64::from(
                w.wavefield().at_time(w.time_s()).elevation_m(p.x, p.y),
            ));
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mh, me) = (mean(&heave), mean(&eta));
    let cov: f64 = heave
        .iter()
        .zip(&eta)
        .map(|(h, e)| (h - mh) * (e - me))
        .sum();
    let var_h: f64 = heave.iter().map(|h| (h - mh).powi(2)).sum();
    let var_e: f64 = eta.iter().map(|e| (e - me).powi(2)).sum();
    let ratio = (var_h / var_e).sqrt();
    let correlation = cov / (var_h * var_e).sqrt();
    assert!(
        (0.9..=1.1).contains(&ratio),
        "heave/elevation amplitude ratio {ratio}"
    );
    assert!(
        correlation > 0.98,
        "heave and elevation out of phase: correlation {correlation}"
    );
    let up = *w.physics().bodies[tilted].rotation() * Vector::Z;
    let tilt = up.z.acos().to_degrees();
    assert!(
        tilt < 3.0,
        "the box is still tilted by {tilt}° (waves tilt it by ~{}°)",
        (0.1f32 * 0.11).atan().to_degrees()
    );
}

fn state_bits(world: &World) -> Vec<u32> {
    world
        .hydro_handles()
        .flat_map(|h| {
            let b = &world.physics().bodies[h];
            let t = b.translation();
            let q = *b.rotation();
            let v = b.linvel();
            let a = b.angvel();
            [
                t.x, t.y, t.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, a.x, a.y, a.z,
            ]
            .map(f32::to_bits)
        })
        .collect()
}

fn wavy_scene(seed: u64) -> World {
    let sea = WaveSpec::Irregular {
        hs_m: 0.4,
        tp_s: 3.0,
        direction_deg: 40.0,
        spreading_s: 8.0,
        components: 32,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    };
    let current = CurrentSpec {
        field: CurrentField::Uniform {
            velocity_m_s: (0.1, 0.2),
        },
        tide: None,
    };
    let mut cfg = config(sea, current);
    cfg.wind = WindSpec {
        speed_m_s: 7.0,
        gust_std_m_s: 1.5,
        ..WindSpec::default()
    };
    let mut w = World::new(&cfg, WorldParams { dt_s: 0.01, seed }, Path::new(".")).unwrap();
    for i in 0..6 {
        let half = [0.3, 0.25 + 0.02 * i as f32, 0.15];
        let coeffs = HydroCoefficients::bluff_body(half, RHO);
        add_box(
            &mut w,
            half,
            10.0 + i as f32,
            Vector::new(i as f32 * 2.0, 0.0, 0.0),
            Rotation::IDENTITY,
            coeffs,
        );
    }
    w
}

#[test]
fn a_wavy_scene_is_bit_reproducible() {
    let mut a = wavy_scene(11);
    let mut b = wavy_scene(11);
    for _ in 0..1000 {
        a.step();
        b.step();
    }
    assert_eq!(state_bits(&a), state_bits(&b));
    let mut c = wavy_scene(12);
    for _ in 0..1000 {
        c.step();
    }
    assert_ne!(
        state_bits(&a),
        state_bits(&c),
        "a different seed should give a different sea"
    );
}

#[test]
fn invalid_input_is_rejected_and_extreme_seas_stay_finite() {
    let params = WorldParams {
        dt_s: 0.01,
        seed: 0,
    };
    let nan_sea = WaveSpec::Regular {
        height_m: f32::NAN,
        period_s: 3.0,
        direction_deg: 0.0,
    };
    let err = World::new(
        &config(nan_sea, CurrentSpec::default()),
        params,
        Path::new("."),
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("waves.height_m"), "{err}");
    let huge = WaveSpec::Irregular {
        hs_m: 50.0,
        tp_s: 8.0,
        direction_deg: 0.0,
        spreading_s: 0.0,
        components: 16,
        spectrum: Spectrum::PiersonMoskowitz,
    };
    let err = World::new(
        &config(huge, CurrentSpec::default()),
        params,
        Path::new("."),
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("waves.hs_m"), "{err}");
    let mut negative = config(WaveSpec::Calm, CurrentSpec::default());
    negative.water_density_kg_m3 = -1000.0;
    let err = World::new(&negative, params, Path::new(".")).err().unwrap();
    assert!(err.to_string().contains("water_density_kg_m3"), "{err}");
    let zero_dt = WorldParams { dt_s: 0.0, seed: 0 };
    let err = World::new(
        &config(WaveSpec::Calm, CurrentSpec::default()),
        zero_dt,
        Path::new("."),
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("dt_s"), "{err}");
    let mut w = world(WaveSpec::Calm, CurrentSpec::default());
    let bad = HydroCoefficients {
        linear: [f32::NAN; 6],
        ..Default::default()
    };
    let hydro = HydroBody {
        hull: HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::splat(0.1))]),
        coefficients: bad,
        wind: WindExposure::default(),
        potential: None,
    };
    assert!(
        w.add_body(
            RigidBodyBuilder::dynamic(),
            vec![ColliderBuilder::ball(0.1)],
            Some(hydro)
        )
        .is_err()
    );

    // The steepest accepted sea, in shallow water, with light bodies: bounded and finite.
    let storm = WaveSpec::Irregular {
        hs_m: 15.0,
        tp_s: 12.0,
        direction_deg: 0.0,
        spreading_s: 2.0,
        components: 64,
        spectrum: Spectrum::Jonswap { gamma: 3.3 },
    };
    let mut w = world(storm, CurrentSpec::default());
    for i in 0..4 {
        let half = [0.3, 0.3, 0.15];
        add_box(
            &mut w,
            half,
            3.0 + 10.0 * i as f32,
            Vector::new(i as f32 * 3.0, 0.0, 0.0),
            Rotation::IDENTITY,
            HydroCoefficients::bluff_body(half, RHO),
        );
    }
    for _ in 0..1000 {
        w.step();
        assert!(
            state_bits(&w)
                .iter()
                .all(|b| f32::from_bits(*b).is_finite())
        );
    }
}

#[test]
fn bodies_rest_on_a_bathymetry_grid() {
    // A bed sloping from 2 m deep at x = −10 to 4 m deep at x = +10.
    let dir = std::env::temp_dir().join(format!("lagoon-bathymetry-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("x_m,y_m,depth_m\n");
    for iy in 0..=4 {
        for ix in 0..=4 {
            let x = -10.0 + 5.0 * ix as f32;
            csv += &format!("{x},{},{}\n", -10.0 + 5.0 * iy as f32, 3.0 + 0.1 * x);
        }
    }
    std::fs::write(dir.join("bed.csv"), csv).unwrap();
    let mut cfg = config(WaveSpec::Calm, CurrentSpec::default());
    cfg.seabed = SeabedSpec::Bathymetry {
        file: "bed.csv".into(),
    };
    let mut w = World::new(
        &cfg,
        WorldParams {
            dt_s: 0.01,
            seed: 0,
        },
        &dir,
    )
    .unwrap();
    let half = [0.2, 0.2, 0.1];
    let coeffs = HydroCoefficients::bluff_body(half, RHO);
    let blocks: Vec<_> = [-5.0f32, 0.0, 5.0]
        .iter()
        .map(|&x| {
            (
                x,
                add_box(
                    &mut w,
                    half,
                    150.0,
                    Vector::new(x, 2.0, -1.0),
                    Rotation::IDENTITY,
                    coeffs,
                ),
            )
        })
        .collect();
    for _ in 0..1500 {
        w.step();
    }
    for (x, h) in blocks {
        let p = w.physics().bodies[h].translation();
        let bed = -(3.0 + 0.1 * p.x);
        assert!((w.seabed_depth_m(p.x, p.y) - (3.0 + 0.1 * p.x)).abs() < 1e-4);
        // The block may tilt with the 5.7° slope; its centre sits ≈ half its height above the bed.
        assert!(
            (p.z - (bed + half[2])).abs() < 0.03,
            "block from x = {x} at {p:?}, bed at {bed}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn wind_drives_a_float_to_the_drag_balance_speed() {
    let mut cfg = config(WaveSpec::Calm, CurrentSpec::default());
    cfg.wind = WindSpec {
        speed_m_s: 8.0,
        ..WindSpec::default()
    };
    let mut w = World::new(
        &cfg,
        WorldParams {
            dt_s: 0.01,
            seed: 0,
        },
        Path::new("."),
    )
    .unwrap();
    let half = [0.5, 0.5, 0.2];
    let mass = 100.0;
    let d_q = 400.0;
    let coeffs = HydroCoefficients {
        quadratic: [d_q, d_q, 2000.0, 50.0, 50.0, 50.0],
        linear: [0.0, 0.0, 800.0, 200.0, 200.0, 50.0],
        added_mass: [0.0; 6],
    };
    let exposure = WindExposure {
        frontal_area_m2: 0.4,
        lateral_area_m2: 0.4,
        drag_coefficient: 1.0,
    };
    let hydro = HydroBody {
        hull: HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::from(half))]),
        coefficients: coeffs,
        wind: exposure,
        potential: None,
    };
    let z_eq = half[2] - mass / RHO;
    let h = w
        .add_body(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, z_eq)),
            vec![ColliderBuilder::cuboid(half[0], half[1], half[2]).density(mass / 0.4)],
            Some(hydro),
        )
        .unwrap();
    for _ in 0..6000 {
        w.step();
    }
    // ½ ρ_air C_d A (1 − s) (W − u)² = s D_q u², s = draft / height.
    let s = (mass / RHO) / (2.0 * half[2]);
    let k_air = 0.5 * 1.225 * 0.4 * (1.0 - s);
    let ratio = (k_air / (s * d_q)).sqrt();
    let expected = 8.0 * ratio / (1.0 + ratio);
    let u = w.physics().bodies[h].linvel().x;
    assert!(
        (u - expected).abs() / expected < 0.02,
        "drift {u} m/s, analytic {expected} m/s"
    );
}

/// A bathymetry grid with a node at or above still water is refused when the world is
/// built, naming the field, the node and the file (issue 17: an aMussel sat in the air).
#[test]
fn a_bathymetry_grid_above_the_water_is_refused() {
    let dir = std::env::temp_dir().join(format!("lagoon-dry-bed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let grid = |shallow: f32| {
        let mut csv = String::from("x_m,y_m,depth_m\n");
        for iy in 0..=2 {
            for ix in 0..=2 {
                let depth = if (ix, iy) == (2, 1) { shallow } else { 3.0 };
                csv += &format!("{},{},{depth}\n", 10.0 * ix as f32, 10.0 * iy as f32);
            }
        }
        csv
    };
    let mut cfg = config(WaveSpec::Calm, CurrentSpec::default());
    cfg.seabed = SeabedSpec::Bathymetry {
        file: "bed.csv".into(),
    };
    let params = WorldParams {
        dt_s: 0.01,
        seed: 0,
    };
    std::fs::write(dir.join("bed.csv"), grid(0.5)).unwrap();
    World::new(&cfg, params, &dir).unwrap();
    for shallow in [-3.37, 0.0] {
        std::fs::write(dir.join("bed.csv"), grid(shallow)).unwrap();
        let err = World::new(&cfg, params, &dir).err().unwrap().to_string();
        assert!(
            err.contains("seabed.file") && err.contains(&format!("depth_m {shallow} at (20, 10)")),
            "{err}"
        );
        assert!(err.contains("bed.csv"), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A time step too long for the sea's shortest component is refused by the engine too.
#[test]
fn a_time_step_longer_than_the_shortest_wave_period_allows_is_refused() {
    let sea = WaveSpec::Regular {
        height_m: 0.1,
        period_s: 1.0,
        direction_deg: 0.0,
    };
    let params = |dt_s| WorldParams { dt_s, seed: 0 };
    let cfg = config(sea, CurrentSpec::default());
    World::new(&cfg, params(0.05), Path::new(".")).unwrap();
    let err = World::new(&cfg, params(0.06), Path::new("."))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("dt_s") && err.contains("T_min / 20"), "{err}");
}

/// The clock counts whole-nanosecond steps: 2420 steps of 0.01 s are 24.2 s exactly (an f32
/// step summed gives 24.19999945908785 s).
#[test]
fn the_clock_counts_whole_nanosecond_steps() {
    let mut w = world(WaveSpec::Calm, CurrentSpec::default());
    for _ in 0..2420 {
        w.step();
    }
    assert_eq!(w.steps(), 2420);
    assert_eq!(w.time_ns(), 24_200_000_000);
    assert_eq!(w.time_s(), 24.2);
}
