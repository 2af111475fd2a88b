//! The engine's potential-flow terms against the boundary-element solution they come from
//! (`hydro/`, issue 23): the validation box of `hydro/coefficients/box.json` (1 × 1 × 0.4 m,
//! 200 kg, 3 m of water) in free heave decay against Cummins' equation integrated here
//! from the same coefficients, its calm draft with a body hung on a joint against
//! Archimedes, and its motions in regular waves against the linear RAOs of `hydro/raos.json`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use lagoon_engine::current::CurrentSpec;
use lagoon_engine::hydrodynamics::{HydroCoefficients, WindExposure};
use lagoon_engine::hydrostatics::{HullMesh, HullPart};
use lagoon_engine::potential_flow::PotentialFlow;
use lagoon_engine::rapier3d::math::Vector;
use lagoon_engine::rapier3d::prelude::*;
use lagoon_engine::waves::WaveSpec;
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{HydroBody, SeabedSpec, SunSpec, World, WorldChange, WorldConfig, WorldParams};
use serde_json::Value;

const RHO: f32 = 1025.0;
/// The BEM's water depth (m).
const DEPTH: f32 = 3.0;
const MASS: f32 = 200.0;
const HALF: [f32; 3] = [0.5, 0.5, 0.2];
const DT: f32 = 0.01;

fn hydro_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../hydro")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn box_flow() -> Arc<PotentialFlow> {
    let path = hydro_dir().join("coefficients/box.json");
    Arc::new(PotentialFlow::from_json(&read(&path), "box.json").unwrap())
}

fn world(waves: WaveSpec) -> World {
    let config = WorldConfig {
        area: vec![(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)],
        water_density_kg_m3: RHO,
        seabed: SeabedSpec::Flat { depth_m: DEPTH },
        waves,
        current: CurrentSpec::default(),
        wind: WindSpec::default(),
        sun: SunSpec::default(),
    };
    World::new(&config, WorldParams { dt_s: DT, seed: 3 }, Path::new(".")).unwrap()
}

/// Still-water height of the box's centre (m): Archimedes for `mass_kg` in all.
fn archimedes_z(mass_kg: f32) -> f32 {
    HALF[2] - mass_kg / (RHO * 4.0 * HALF[0] * HALF[1])
}

/// The box with its table and no viscous damping, centred at `z` (m).
fn add_box(world: &mut World, z: f32) -> RigidBodyHandle {
    let hydro = HydroBody {
        hull: HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::from(HALF))]),
        coefficients: HydroCoefficients::default(),
        wind: WindExposure::default(),
        potential: Some(box_flow()),
    };
    let volume = 8.0 * HALF[0] * HALF[1] * HALF[2];
    world
        .add_body(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, z)),
            vec![ColliderBuilder::cuboid(HALF[0], HALF[1], HALF[2]).density(MASS / volume)],
            Some(hydro),
        )
        .unwrap()
}

/// `(m + A∞) z̈ + μ + C z = 0`, `μ` from the table's Heave–Heave state space, integrated
/// with RK4 at `h` from `z(0) = z0`, at rest: the heave offset every `DT`.
fn cummins_heave(z0: f64, duration_s: f64) -> Vec<f64> {
    let table: Value =
        serde_json::from_str(&read(&hydro_dir().join("coefficients/box.json"))).unwrap();
    let num = |v: &Value| v.as_f64().unwrap();
    let vec = |v: &Value| v.as_array().unwrap().iter().map(num).collect::<Vec<_>>();
    let fit = &table["state_space"]["Heave-Heave"];
    let a: Vec<Vec<f64>> = fit["A"].as_array().unwrap().iter().map(vec).collect();
    let (b, c) = (vec(&fit["B"]), vec(&fit["C"]));
    let m = f64::from(MASS) + num(&table["added_mass_inf"][2][2]);
    let k = num(&table["hydrostatic_stiffness"][2][2]);
    let n = a.len();
    // y = [z, w, x_1 .. x_n]
    let deriv = |y: &[f64]| -> Vec<f64> {
        let (z, w, x) = (y[0], y[1], &y[2..]);
        let mu: f64 = c.iter().zip(x).map(|(c, x)| c * x).sum();
        let mut d = vec![w, (-k * z - mu) / m];
        d.extend((0..n).map(|i| (0..n).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i] * w));
        d
    };
    let h = 1e-4;
    let per_sample = (f64::from(DT) / h).round() as usize;
    let mut y = vec![0.0; n + 2];
    y[0] = z0;
    let mut out = vec![z0];
    let add = |y: &[f64], d: &[f64], s: f64| -> Vec<f64> {
        y.iter().zip(d).map(|(y, d)| y + s * d).collect()
    };
    while out.len() as f64 * f64::from(DT) <= duration_s {
        for _ in 0..per_sample {
            let k1 = deriv(&y);
            let k2 = deriv(&add(&y, &k1, h / 2.0));
            let k3 = deriv(&add(&y, &k2, h / 2.0));
            let k4 = deriv(&add(&y, &k3, h));
            for i in 0..y.len() {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        out.push(y[0]);
    }
    out
}

/// Mean period (s) between the upward zero crossings of `x` sampled every `DT`.
fn period_s(x: &[f64]) -> f64 {
    let ups: Vec<f64> = x
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
        .map(|(i, w)| (i as f64 + w[0] / (w[0] - w[1])) * f64::from(DT))
        .collect();
    assert!(ups.len() >= 3, "too few crossings: {ups:?}");
    (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
}

#[test]
fn free_heave_decay_follows_cummins_equation_from_the_same_coefficients() {
    let z0 = 0.03;
    let duration = 8.0;
    let reference = cummins_heave(z0, duration);
    let mut w = world(WaveSpec::Calm);
    let z_eq = archimedes_z(MASS);
    let h = add_box(&mut w, z_eq + z0 as f32);
    let mut sim = vec![z0];
    for _ in 1..reference.len() {
        w.step();
        sim.push(f64::from(w.physics().bodies[h].translation().z - z_eq));
    }
    let worst = sim
        .iter()
        .zip(&reference)
        .map(|(s, r)| (s - r).abs())
        .fold(0.0, f64::max);
    let at = sim
        .iter()
        .zip(&reference)
        .position(|(s, r)| (s - r).abs() == worst)
        .unwrap();
    // Symplectic Euler starts half a step out of phase and the memory sees the velocity of
    // the step before: about 2 % of the offset in an f64 replica of the scheme.
    assert!(
        worst < 0.05 * z0,
        "largest heave difference {worst:.5} m against Cummins' solution (offset {z0} m) at \
         {:.2} s; periods {:.4} s here, {:.4} s Cummins",
        at as f64 * f64::from(DT),
        period_s(&sim),
        period_s(&reference)
    );
    // It decays (radiation), and rings at the BEM's natural period.
    let late = sim[sim.len() - 135..]
        .iter()
        .map(|z| z.abs())
        .fold(0.0, f64::max);
    assert!(late < 0.5 * z0, "no decay: {late} m after {duration} s");
    let raos: Value = serde_json::from_str(&read(&hydro_dir().join("raos.json"))).unwrap();
    let bem = raos["natural_periods"]["box"]["Heave"]["period_s"]
        .as_f64()
        .unwrap();
    let measured = period_s(&sim);
    assert!(
        (measured / bem - 1.0).abs() < 0.05,
        "heave period {measured:.3} s against the BEM's {bem:.3} s"
    );
}

#[test]
fn calm_draft_is_archimedes_with_a_body_hung_on_a_joint() {
    // A 10 kg block (no water on it) hung on a spherical joint under the box's centre: the
    // joint's pull meets the box's added mass like the water's forces do.
    let hung = 10.0;
    let mut w = world(WaveSpec::Calm);
    let z_eq = archimedes_z(MASS + hung);
    let h = add_box(&mut w, z_eq + 0.01);
    let block = w
        .add_body(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, z_eq + 0.01 - 0.5)),
            vec![
                ColliderBuilder::cuboid(0.05, 0.05, 0.05)
                    .density(hung / 1e-3)
                    .sensor(true),
            ],
            None,
        )
        .unwrap();
    let joint = SphericalJointBuilder::new()
        .local_anchor1(Vector::new(0.0, 0.0, -0.3))
        .local_anchor2(Vector::new(0.0, 0.0, 0.2));
    w.physics_mut().impulse_joints.insert(h, block, joint, true);
    for _ in 0..3000 {
        w.step();
    }
    let z = w.physics().bodies[h].translation().z;
    assert!(
        (z - z_eq).abs() < 2e-4,
        "box at z = {z:.5} m, Archimedes {z_eq:.5} m ({:.2} mm off)",
        (z - z_eq) * 1e3
    );
    let v = w.physics().bodies[h].linvel().length();
    assert!(v < 1e-3, "still moving at {v} m/s");
}

/// Amplitudes (per m of wave amplitude) of heave, pitch and surge of the box in a regular
/// wave of period `t_s` along +x, after a 10 s ramp and `settle_s`, fitted over 6 periods.
fn box_raos(t_s: f32, settle_s: f32) -> [f64; 3] {
    let a = 0.01;
    let mut w = world(WaveSpec::Calm);
    let z_eq = archimedes_z(MASS);
    let h = add_box(&mut w, z_eq);
    let sea = WaveSpec::Regular {
        height_m: 2.0 * a,
        period_s: t_s,
        direction_deg: 0.0,
    };
    w.change(&WorldChange::Sea(sea), 10.0, Path::new("."))
        .unwrap();
    let omega = f64::from(std::f32::consts::TAU / t_s);
    let start = 10.0 + settle_s;
    let end = start + 6.0 * t_s;
    let mut samples: Vec<[f64; 4]> = Vec::new();
    while w.time_s() < f64::from(end) {
        w.step();
        let t = w.time_s();
        if t >= f64::from(start) {
            let rb = &w.physics().bodies[h];
            let (_, pitch, _) = rb
                .rotation()
                .to_euler(lagoon_engine::rapier3d::glamx::EulerRot::ZYX);
            let p = rb.translation();
            samples.push([t, f64::from(p.z - z_eq), f64::from(pitch), f64::from(p.x)]);
        }
    }
    // Least squares of x(t) = c0 + c1 t + c2 cos ωt + c3 sin ωt per signal.
    std::array::from_fn(|s| {
        let rows: Vec<([f64; 4], f64)> = samples
            .iter()
            .map(|r| {
                let (sn, cs) = (omega * r[0]).sin_cos();
                ([1.0, r[0], cs, sn], r[s + 1])
            })
            .collect();
        let c = least_squares(&rows);
        (c[2] * c[2] + c[3] * c[3]).sqrt() / f64::from(a)
    })
}

/// Solves the 4 × 4 normal equations of `rows` (Gauss–Jordan with partial pivoting).
fn least_squares(rows: &[([f64; 4], f64)]) -> [f64; 4] {
    let mut m = [[0.0; 5]; 4];
    for (x, y) in rows {
        for i in 0..4 {
            for j in 0..4 {
                m[i][j] += x[i] * x[j];
            }
            m[i][4] += x[i] * y;
        }
    }
    for col in 0..4 {
        let pivot = (col..4)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .unwrap();
        m.swap(col, pivot);
        for row in 0..4 {
            if row != col {
                let f = m[row][col] / m[col][col];
                for k in col..5 {
                    m[row][k] -= f * m[col][k];
                }
            }
        }
    }
    std::array::from_fn(|i| m[i][4] / m[i][i])
}

#[test]
fn box_motions_in_regular_waves_match_the_bem_raos() {
    let raos: Value = serde_json::from_str(&read(&hydro_dir().join("raos.json"))).unwrap();
    let periods: Vec<f64> = raos["periods_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let target = |dof: &str, i: usize| {
        raos["bodies"]["box"]["rust/radiation"][dof]["amplitude"][i]
            .as_f64()
            .unwrap()
    };
    let mut report = Vec::new();
    let mut bad = Vec::new();
    for (i, &t) in periods.iter().enumerate() {
        let got = box_raos(t as f32, 30.0);
        for (d, dof) in ["Heave", "Pitch", "Surge"].iter().enumerate() {
            // At 1.5 s the box sits on its undamped pitch resonance (1.41 s; RAO 5.9 rad/m),
            // which rings on after the ramp and drives surge through the couplings: only
            // heave is held there.
            if *dof != "Heave" && t < 1.6 {
                continue;
            }
            let want = target(dof, i);
            let err = got[d] / want - 1.0;
            report.push(format!(
                "T {t} s {dof}: {:.4} vs {want:.4} ({:+.1} %)",
                got[d],
                100.0 * err
            ));
            if err.abs() > 0.10 {
                bad.push(report.last().unwrap().clone());
            }
        }
    }
    assert!(bad.is_empty(), "outside 10 %: {bad:#?}\nall: {report:#?}");
}
