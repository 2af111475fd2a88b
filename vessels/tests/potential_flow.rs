//! The water's forces against the boundary-element solution they come from (`hydro/`,
//! issue 23), from real simulation runs:
//! - the validation box of `hydro/coefficients/box.json` (1 × 1 × 0.4 m, 200 kg): free heave
//!   decay against Cummins' equation integrated here from the same coefficients, calm draft
//!   with a body hung on a joint against Archimedes, a push through a joint against the
//!   surge added mass, motions in regular waves against the
//!   linear RAOs of `hydro/raos.json`;
//! - the aPad and the aMussel as the fleet builds them: motions in regular waves against the
//!   linear frequency-domain solution of their tables with their own viscous linear damping
//!   (solved here), the relative heave aMussel − aPad, the heave and pitch natural periods,
//!   and the aPad's calm draft with its four shutter arms on their hinges.
//!
//! Every run is in 3 m of water (the BEM's depth), waves along +x, the body heading +x.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use lagoon_engine::current::CurrentSpec;
use lagoon_engine::hydrodynamics::{HydroCoefficients, WindExposure};
use lagoon_engine::hydrostatics::{HullMesh, HullPart};
use lagoon_engine::potential_flow::PotentialFlow;
use lagoon_engine::rapier3d::glamx::EulerRot;
use lagoon_engine::rapier3d::math::Vector;
use lagoon_engine::rapier3d::prelude::*;
use lagoon_engine::waves::{WaveSpec, wavenumber};
use lagoon_engine::wind::WindSpec;
use lagoon_engine::{
    Ballast, HydroBody, SeabedSpec, SunSpec, World, WorldChange, WorldConfig, WorldParams,
};
use lagoon_vessels::geometry::{
    AMUSSEL_FLOAT_WATERLINE_Z_M, AMUSSEL_PISTON_MAX_M3, AMUSSEL_PISTON_POINT, APAD_HULL_HALF_M,
    APAD_MASS_KG,
};
use lagoon_vessels::hulls::{
    AMUSSEL_LINEAR_DAMPING, APAD_LINEAR_DAMPING, amussel_body, amussel_hydro, apad_body, apad_hydro,
};
use lagoon_vessels::{ApadId, ApadSpec, Fleet};
use nalgebra::{Complex, DMatrix, DVector, Matrix6, Vector6};
use serde_json::Value;

type C64 = Complex<f64>;

const RHO: f32 = 1025.0;
/// The BEM's water depth (m).
const DEPTH: f32 = 3.0;
const DT: f32 = 0.01;
/// Wave amplitude of the RAO runs (m): small, so the motions stay linear.
const AMPLITUDE_M: f32 = 0.01;
const BOX_MASS: f32 = 200.0;
const BOX_HALF: [f32; 3] = [0.5, 0.5, 0.2];

fn hydro_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../hydro")
}

fn read(rel: &str) -> String {
    let path = hydro_dir().join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(rel: &str) -> Value {
    serde_json::from_str(&read(rel)).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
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

// --- the validation box ---------------------------------------------------------------

/// Still-water height of the box's centre (m): Archimedes for `mass_kg` in all.
fn box_archimedes_z(mass_kg: f32) -> f32 {
    BOX_HALF[2] - mass_kg / (RHO * 4.0 * BOX_HALF[0] * BOX_HALF[1])
}

/// The box with its table and no viscous damping, centred at `z` (m).
fn add_box(world: &mut World, z: f32) -> RigidBodyHandle {
    let flow = PotentialFlow::from_json(&read("coefficients/box.json"), "box.json").unwrap();
    let hydro = HydroBody {
        hull: HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::from(BOX_HALF))]),
        coefficients: HydroCoefficients::default(),
        wind: WindExposure::default(),
        potential: Some(Arc::new(flow)),
    };
    let volume = 8.0 * BOX_HALF[0] * BOX_HALF[1] * BOX_HALF[2];
    let [hx, hy, hz] = BOX_HALF;
    world
        .add_body(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, z)),
            vec![ColliderBuilder::cuboid(hx, hy, hz).density(BOX_MASS / volume)],
            Some(hydro),
        )
        .unwrap()
}

/// A 10 cm cube of `mass_kg` with no water on it (a sensor: no contacts) centred at `z` (m).
fn add_block(world: &mut World, mass_kg: f32, z: f32) -> RigidBodyHandle {
    world
        .add_body(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, z)),
            vec![
                ColliderBuilder::cuboid(0.05, 0.05, 0.05)
                    .density(mass_kg / 1e-3)
                    .sensor(true),
            ],
            None,
        )
        .unwrap()
}

/// One degree of freedom `dof` of the box (0 surge … 5 yaw, its state-space fit `fit_key`)
/// with `mass` (kg, without the added mass) under a constant `force` (N):
/// `(m + A∞) ẍ + μ + C x = F`, `μ` from the fit, integrated with RK4 from `x(0) = x0` at
/// rest: `x` every `DT` up to `duration_s`.
fn cummins(dof: usize, fit_key: &str, mass: f64, force: f64, x0: f64, duration_s: f64) -> Vec<f64> {
    let table = json("coefficients/box.json");
    let fit = &table["state_space"][fit_key];
    let rows = |v: &Value| -> Vec<f64> { v.as_array().unwrap().iter().map(num).collect() };
    let a: Vec<Vec<f64>> = fit["A"].as_array().unwrap().iter().map(rows).collect();
    let (b, c) = (rows(&fit["B"]), rows(&fit["C"]));
    let m = mass + num(&table["added_mass_inf"][dof][dof]);
    let k = num(&table["hydrostatic_stiffness"][dof][dof]);
    let n = a.len();
    // y = [z, w, x_1 .. x_n]
    let deriv = |y: &[f64]| -> Vec<f64> {
        let (z, w, x) = (y[0], y[1], &y[2..]);
        let mu: f64 = c.iter().zip(x).map(|(c, x)| c * x).sum();
        let mut d = vec![w, (force - k * z - mu) / m];
        d.extend((0..n).map(|i| a[i].iter().zip(x).map(|(a, x)| a * x).sum::<f64>() + b[i] * w));
        d
    };
    let along = |y: &[f64], d: &[f64], s: f64| -> Vec<f64> {
        y.iter().zip(d).map(|(y, d)| y + s * d).collect()
    };
    let h = 1e-4;
    let per_sample = (f64::from(DT) / h).round() as usize;
    let mut y = vec![0.0; n + 2];
    y[0] = x0;
    let mut out = vec![x0];
    while out.len() as f64 * f64::from(DT) <= duration_s {
        for _ in 0..per_sample {
            let k1 = deriv(&y);
            let k2 = deriv(&along(&y, &k1, h / 2.0));
            let k3 = deriv(&along(&y, &k2, h / 2.0));
            let k4 = deriv(&along(&y, &k3, h));
            for (i, y) in y.iter_mut().enumerate() {
                *y += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        out.push(y[0]);
    }
    out
}

/// Period (s) of `x` sampled every `DT`: twice the mean time between its zero crossings.
fn period_s(x: &[f64]) -> f64 {
    let crossings: Vec<f64> = x
        .windows(2)
        .enumerate()
        .filter(|(_, w)| (w[0] < 0.0) != (w[1] < 0.0))
        .map(|(i, w)| (i as f64 + w[0] / (w[0] - w[1])) * f64::from(DT))
        .collect();
    assert!(
        crossings.len() >= 2,
        "too few zero crossings: {crossings:?}"
    );
    2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn free_heave_decay_follows_cummins_equation_from_the_same_coefficients() {
    let z0 = 0.03;
    let duration = 8.0;
    let reference = cummins(2, "Heave-Heave", f64::from(BOX_MASS), 0.0, z0, duration);
    let mut w = world(WaveSpec::Calm);
    let z_eq = box_archimedes_z(BOX_MASS);
    let h = add_box(&mut w, z_eq + z0 as f32);
    let mut sim = vec![z0];
    for _ in 1..reference.len() {
        w.step();
        sim.push(f64::from(w.physics().bodies[h].translation().z - z_eq));
    }
    let errors: Vec<f64> = sim
        .iter()
        .zip(&reference)
        .map(|(s, r)| (s - r).abs())
        .collect();
    let worst = errors.iter().copied().fold(0.0, f64::max);
    // Symplectic Euler starts half a step out of phase and the memory sees the velocity of
    // the step before: about 2 % of the offset in an f64 replica of the scheme.
    assert!(
        worst < 0.05 * z0,
        "largest heave difference {worst:.5} m against Cummins' solution (offset {z0} m); \
         periods {:.4} s here, {:.4} s Cummins",
        period_s(&sim),
        period_s(&reference)
    );
    let late = sim[sim.len() - 135..]
        .iter()
        .map(|z| z.abs())
        .fold(0.0, f64::max);
    assert!(
        late < 0.5 * z0,
        "no radiation damping: {late} m after {duration} s"
    );
    let bem = num(&json("raos.json")["natural_periods"]["box"]["Heave"]["period_s"]);
    let measured = period_s(&sim);
    assert!(
        (measured / bem - 1.0).abs() < 0.05,
        "heave period {measured:.3} s against the BEM's {bem:.3} s"
    );
}

#[test]
fn calm_draft_of_the_box_is_archimedes_with_a_body_hung_on_a_joint() {
    // A 10 kg block (no water on it) on a spherical joint under the box: the joint's pull
    // meets the box's added mass like the water's forces do.
    let hung = 10.0;
    let mut w = world(WaveSpec::Calm);
    let z_eq = box_archimedes_z(BOX_MASS + hung);
    let h = add_box(&mut w, z_eq + 0.01);
    let block = add_block(&mut w, hung, z_eq + 0.01 - 0.5);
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
}

#[test]
fn a_push_through_a_joint_meets_the_surge_added_mass_not_heaves() {
    // A 10 kg block (no water on it) fixed at the box's centre and pushed along +x: box and
    // block follow Cummins' surge equation with m + A∞,11 + 10 kg. With rapier's one scalar
    // mass the joint met heave's A∞,33 (280 kg against surge's 29 kg): half the acceleration.
    let (hung, push_n, duration) = (10.0_f32, 60.0_f32, 2.0);
    let reference = cummins(
        0,
        "Surge-Surge",
        f64::from(BOX_MASS + hung),
        f64::from(push_n),
        0.0,
        duration,
    );
    let mut w = world(WaveSpec::Calm);
    let z_eq = box_archimedes_z(BOX_MASS + hung);
    let h = add_box(&mut w, z_eq);
    let block = add_block(&mut w, hung, z_eq);
    w.physics_mut()
        .impulse_joints
        .insert(h, block, FixedJointBuilder::new(), true);
    w.physics_mut().bodies[block].add_force(Vector::X * push_n, true);
    let mut sim = vec![0.0];
    for _ in 1..reference.len() {
        w.step();
        sim.push(f64::from(w.physics().bodies[h].translation().x));
    }
    let (end, want) = (sim[sim.len() - 1], reference[reference.len() - 1]);
    let worst = sim
        .iter()
        .zip(&reference)
        .map(|(s, r)| (s - r).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.03 * want,
        "surge {end:.4} m after {duration} s, Cummins with m + A∞,11 + block {want:.4} m \
         (largest difference {worst:.4} m)"
    );
}

// --- regular waves ----------------------------------------------------------------------

/// The body's motion in a regular wave of period `t_s` and amplitude [`AMPLITUDE_M`] along
/// +x, ramped in over 10 s, after `settle_s` more, over 8 periods: complex amplitudes of
/// heave, pitch and surge of the centre of mass per complex amplitude of the wave at the
/// centre of mass (`exp(−iωt)`). The wave is taken where the body is because a free body
/// drifts in surge (the ramp starts it with a mean velocity that surge, with no restoring
/// force and little radiation damping at low frequency, keeps).
fn motions(t_s: f64, settle_s: f64, spawn: impl Fn(&mut World) -> RigidBodyHandle) -> [C64; 3] {
    let mut w = world(WaveSpec::Calm);
    let h = spawn(&mut w);
    let rest = w.physics().bodies[h].center_of_mass();
    let sea = WaveSpec::Regular {
        height_m: 2.0 * AMPLITUDE_M,
        period_s: t_s as f32,
        direction_deg: 0.0,
    };
    w.change(&WorldChange::Sea(sea), 10.0, Path::new("."))
        .unwrap();
    let (start, end) = (10.0 + settle_s, 10.0 + settle_s + 8.0 * t_s);
    let mut samples: Vec<[f64; 5]> = Vec::new();
    while w.time_s() < end {
        w.step();
        if w.time_s() >= start {
            let rb = &w.physics().bodies[h];
            let (_, pitch, _) = rb.rotation().to_euler(EulerRot::ZYX);
            let com = rb.center_of_mass();
            let eta = w.wavefield().at_time(w.time_s()).elevation_m(com.x, com.y);
            let p = com - rest;
            samples.push([
                w.time_s(),
                f64::from(p.z),
                f64::from(pitch),
                f64::from(p.x),
                f64::from(eta),
            ]);
        }
    }
    let omega = std::f64::consts::TAU / t_s;
    let wave = fit_harmonic(&samples, 4, omega);
    std::array::from_fn(|s| fit_harmonic(&samples, s + 1, omega) / wave)
}

/// Least squares of `x(t) = c0 + c1 t + Re(ξ e^{−iωt})` over the samples' column `col`: ξ.
fn fit_harmonic(samples: &[[f64; 5]], col: usize, omega: f64) -> C64 {
    let design = DMatrix::from_fn(samples.len(), 4, |r, c| {
        let t = samples[r][0];
        [1.0, t, (omega * t).cos(), (omega * t).sin()][c]
    });
    let x = DVector::from_fn(samples.len(), |r, _| samples[r][col]);
    let c = design.svd(true, true).solve(&x, 1e-12).unwrap();
    C64::new(c[2], c[3])
}

/// The linear RAO of a tabled body at the table frequency nearest `t_s` (heading 0):
/// `[−ω²(M + A) − iω(B + D) + C] ξ = F + D v_w`, the excitation Froude–Krylov on the Rust
/// hull plus diffraction, `D` the viscous linear damping at the floating draft acting (as
/// in the engine) on the velocity relative to the wave's orbital velocity `v_w` at the
/// centre of mass (its height clamped to the surface).
fn linear_rao(table: &Value, t_s: f64, damping: [f64; 6]) -> Vector6<C64> {
    let omegas: Vec<f64> = table["omega_rad_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    let want = std::f64::consts::TAU / t_s;
    let i = (0..omegas.len())
        .min_by(|&a, &b| {
            (omegas[a] - want)
                .abs()
                .total_cmp(&(omegas[b] - want).abs())
        })
        .unwrap();
    assert!(
        (omegas[i] - want).abs() < 1e-4,
        "T = {t_s} s is not on the table's grid"
    );
    let w = omegas[i];
    let mat = |key: &str, at: Option<usize>| {
        Matrix6::from_fn(|r, c| {
            let v = match at {
                Some(i) => &table[key][i][r][c],
                None => &table[key][r][c],
            };
            C64::new(num(v), 0.0)
        })
    };
    let heading0 = |key: &str, d: usize| {
        C64::new(
            num(&table[key]["re"][i][0][d]),
            num(&table[key]["im"][i][0][d]),
        )
    };
    let fk = if table.get("excitation_froude_krylov_hull_only").is_some() {
        "excitation_froude_krylov_hull_only"
    } else {
        "excitation_froude_krylov"
    };
    let depth = num(&table["environment"]["water_depth_m"]);
    let k = wavenumber(w, depth);
    let z = num(&table["centre_of_mass_world_m"][2]).min(0.0);
    let u = w * (k * (z + depth)).cosh() / (k * depth).sinh();
    let v_w = [
        C64::new(u, 0.0),
        C64::new(0.0, 0.0),
        C64::new(0.0, -w * (k * (z + depth)).sinh() / (k * depth).sinh()),
        C64::new(0.0, 0.0),
        C64::new(0.0, 0.0),
        C64::new(0.0, 0.0),
    ];
    let d = Matrix6::from_fn(|r, c| C64::new(if r == c { damping[r] } else { 0.0 }, 0.0));
    let f = Vector6::from_fn(|r, _| {
        heading0(fk, r) + heading0("excitation_diffraction", r) + damping[r] * v_w[r]
    });
    let iw = C64::new(0.0, w);
    let h = (mat("mass_matrix", None) + mat("added_mass", Some(i))) * C64::new(-w * w, 0.0)
        - (mat("radiation_damping", Some(i)) + d) * iw
        + mat("hydrostatic_stiffness", None);
    h.lu().solve(&f).expect("a regular system")
}

/// Heave, pitch and surge of `linear_rao`.
fn hps(x: &Vector6<C64>) -> [C64; 3] {
    [x[2], x[4], x[0]]
}

/// `(label, measured, target, tolerance)` rows outside their tolerance, and all rows.
fn judge(rows: &[(String, f64, f64, f64)]) -> (Vec<String>, Vec<String>) {
    let line = |(label, got, want, _): &(String, f64, f64, f64)| {
        format!(
            "{label}: {got:.4} vs {want:.4} ({:+.1} %)",
            100.0 * (got / want - 1.0)
        )
    };
    let bad = rows
        .iter()
        .filter(|r| (r.1 / r.2 - 1.0).abs() > r.3)
        .map(line)
        .collect();
    let all: Vec<String> = rows.iter().map(line).collect();
    // The table for BENCHMARKS.md (`cargo test … -- --nocapture`).
    for l in &all {
        eprintln!("{l}");
    }
    (bad, all)
}

fn periods() -> Vec<f64> {
    json("raos.json")["periods_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect()
}

#[test]
fn box_motions_in_regular_waves_match_the_bem_raos() {
    let raos = json("raos.json");
    let table = json("coefficients/box.json");
    let mut rows = Vec::new();
    for (i, t) in periods().into_iter().enumerate() {
        let got = motions(t, 30.0, |w| add_box(w, box_archimedes_z(BOX_MASS)));
        let solved = hps(&linear_rao(&table, t, [0.0; 6]));
        for (d, dof) in ["Heave", "Pitch", "Surge"].into_iter().enumerate() {
            let want = num(&raos["bodies"]["box"]["rust/radiation"][dof]["amplitude"][i]);
            // This file's own solver reproduces bem.py's RAOs.
            assert!(
                (solved[d].norm() / want - 1.0).abs() < 1e-3,
                "{dof} at {t} s: {solved:?}"
            );
            // At 1.5 s the box sits beside its heave (1.35 s) and its all but undamped pitch
            // (1.41 s, 5.9 rad/m) resonances: the pitch rings on after the ramp and, through
            // the couplings and the clip, modulates surge and heave (the fitted heave moved
            // from 0.68 to 2.06 m/m with the fit window). Not held there; the aPad and the
            // aMussel are.
            if t > 1.6 {
                rows.push((format!("T {t} s {dof}"), got[d].norm(), want, 0.10));
            }
        }
    }
    let (bad, all) = judge(&rows);
    assert!(bad.is_empty(), "outside 10 %: {bad:#?}\nall: {all:#?}");
}

/// The aPad as the fleet builds its hull (prongs and plates included), heading +x, its
/// quadratic drag off (the linear solution has none); no shutter arms (the table has none).
fn add_apad(w: &mut World) -> RigidBodyHandle {
    let (body, colliders) = apad_body([0.0, 0.0], 0.0, RHO);
    let mut hydro = apad_hydro(RHO);
    hydro.coefficients.quadratic = [0.0; 6];
    w.add_body(body, colliders, Some(hydro)).unwrap()
}

/// The floating aMussel (piston out), its quadratic drag off.
fn add_amussel(w: &mut World) -> RigidBodyHandle {
    let (body, colliders) = amussel_body(Vector::new(0.0, 0.0, -AMUSSEL_FLOAT_WATERLINE_Z_M));
    let mut hydro = amussel_hydro(RHO);
    hydro.coefficients.quadratic = [0.0; 6];
    let h = w.add_body(body, colliders, Some(hydro)).unwrap();
    w.set_ballast(
        h,
        Ballast {
            volume_m3: AMUSSEL_PISTON_MAX_M3,
            point_body: AMUSSEL_PISTON_POINT,
        },
    )
    .unwrap();
    h
}

/// The viscous linear damping the engine applies at the floating draft.
fn apad_damping() -> [f64; 6] {
    APAD_LINEAR_DAMPING.map(f64::from)
}

fn amussel_damping() -> [f64; 6] {
    let s = num(&json("coefficients/amussel.json")["mesh"]["submerged_fraction"]);
    AMUSSEL_LINEAR_DAMPING.map(|d| f64::from(d) * s)
}

#[test]
fn apad_and_amussel_motions_in_regular_waves_match_the_linear_bem_solution() {
    let apad_table = json("coefficients/apad.json");
    let amussel_table = json("coefficients/amussel.json");
    let mut rows = Vec::new();
    for t in periods() {
        let apad = motions(t, 30.0, add_apad);
        let apad_want = hps(&linear_rao(&apad_table, t, apad_damping()));
        let amussel = motions(t, 40.0, add_amussel);
        let amussel_want = hps(&linear_rao(&amussel_table, t, amussel_damping()));
        for (d, dof) in ["heave", "pitch", "surge"].into_iter().enumerate() {
            rows.push((
                format!("T {t} s aPad {dof}"),
                apad[d].norm(),
                apad_want[d].norm(),
                0.10,
            ));
            if d < 2 {
                rows.push((
                    format!("T {t} s aMussel {dof}"),
                    amussel[d].norm(),
                    amussel_want[d].norm(),
                    0.15,
                ));
            }
        }
        rows.push((
            format!("T {t} s relative heave aMussel - aPad"),
            (amussel[0] - apad[0]).norm(),
            (amussel_want[0] - apad_want[0]).norm(),
            0.15,
        ));
    }
    let (bad, all) = judge(&rows);
    assert!(bad.is_empty(), "outside tolerance: {bad:#?}\nall: {all:#?}");
}

/// Puts a body into a world.
type Spawn = fn(&mut World) -> RigidBodyHandle;

/// Phase (deg) of the heave (`pitch` false) or pitch response of a body in calm water to a
/// force (moment) `f0 cos ωt` of period `t_s` at its centre of mass: 90° at the natural
/// frequency, where `C = ω² (m + A(ω))`. In pitch the body's horizontal translations are
/// locked, so that the surge–pitch coupling (which the single-DOF natural period leaves
/// out) does not shift it.
fn forced_phase_deg(
    spawn: fn(&mut World) -> RigidBodyHandle,
    pitch: bool,
    f0: f32,
    t_s: f64,
) -> f64 {
    let mut w = world(WaveSpec::Calm);
    let h = spawn(&mut w);
    if pitch {
        w.physics_mut().bodies[h].set_enabled_translations(false, false, true, true);
    }
    let omega = std::f64::consts::TAU / t_s;
    let (settle, end) = (40.0, 40.0 + 8.0 * t_s);
    let rest = w.physics().bodies[h].center_of_mass();
    let mut samples: Vec<[f64; 5]> = Vec::new();
    while w.time_s() < end {
        let f = f0 * (omega * w.time_s()).cos() as f32;
        let com = w.physics().bodies[h].center_of_mass();
        if pitch {
            // A couple about +y: −z force ahead of the centre of mass, +z behind it.
            let arm = Vector::new(0.05, 0.0, 0.0);
            let push = Vector::new(0.0, 0.0, f / 0.1);
            w.apply_force_at_point(h, -push, com + arm).unwrap();
            w.apply_force_at_point(h, push, com - arm).unwrap();
        } else {
            w.apply_force_at_point(h, Vector::new(0.0, 0.0, f), com)
                .unwrap();
        }
        w.step();
        if w.time_s() >= settle {
            let rb = &w.physics().bodies[h];
            let (_, y, _) = rb.rotation().to_euler(EulerRot::ZYX);
            let z = rb.center_of_mass().z - rest.z;
            samples.push([
                w.time_s(),
                f64::from(if pitch { y } else { z }),
                0.0,
                0.0,
                0.0,
            ]);
        }
    }
    fit_harmonic(&samples, 1, omega).arg().to_degrees()
}

/// The natural period (s) found by the response phase crossing 90° between periods
/// `0.8 × guess` and `1.25 × guess`.
fn natural_period_s(
    spawn: fn(&mut World) -> RigidBodyHandle,
    pitch: bool,
    f0: f32,
    guess: f64,
) -> f64 {
    let periods: Vec<f64> = (0..10)
        .map(|i| guess * (0.8 + 0.05 * f64::from(i)))
        .collect();
    let phases: Vec<f64> = periods
        .iter()
        .map(|&t| forced_phase_deg(spawn, pitch, f0, t))
        .collect();
    // The phase falls from ~180° (short periods) to ~0° (long ones).
    let i = (0..periods.len() - 1)
        .find(|&i| phases[i] >= 90.0 && phases[i + 1] < 90.0)
        .unwrap_or_else(|| panic!("no 90° crossing: {periods:?} {phases:?}"));
    let f = (phases[i] - 90.0) / (phases[i] - phases[i + 1]);
    periods[i] + f * (periods[i + 1] - periods[i])
}

#[test]
fn heave_and_pitch_natural_periods_match_the_bem() {
    let natural = &json("raos.json")["natural_periods"];
    let mut rows = Vec::new();
    let bodies: [(&str, Spawn); 2] = [("apad", add_apad), ("amussel", add_amussel)];
    for (name, spawn) in bodies {
        let c = &json(&format!("coefficients/{name}.json"))["hydrostatic_stiffness"];
        for (dof, pitch, i) in [("Heave", false, 2), ("Pitch", true, 4)] {
            let want = num(&natural[name][dof]["period_s"]);
            // A force (moment) that would hold it 3 mm (3 mrad) off its rest.
            let f0 = 3e-3 * num(&c[i][i]) as f32;
            rows.push((
                format!("{name} {dof}"),
                natural_period_s(spawn, pitch, f0, want),
                want,
                0.05,
            ));
        }
    }
    let (bad, all) = judge(&rows);
    assert!(bad.is_empty(), "outside 5 %: {bad:#?}\nall: {all:#?}");
}

#[test]
fn apad_calm_draft_is_archimedes_with_its_shutter_arms_on_their_hinges() {
    let mut w = world(WaveSpec::Calm);
    let fleet = Fleet::spawn(&mut w, &[ApadSpec::new(ApadId(0), (0.0, 0.0))], &[], &[]).unwrap();
    let apad = &fleet.apads()[0];
    for _ in 0..3000 {
        w.step();
    }
    // The arms are plain bodies (no water on them): their weight hangs on the hinges.
    let arms: f32 = apad
        .shutter_arms()
        .iter()
        .map(|h| w.physics().bodies[*h].mass())
        .sum();
    let area = 4.0 * APAD_HULL_HALF_M.x * APAD_HULL_HALF_M.y;
    let want = (APAD_MASS_KG + arms) / (RHO * area);
    let draft = w.hydro_state(apad.handle()).unwrap().submerged_volume_m3 / area;
    assert!(
        (draft - want).abs() < 2e-4,
        "draft {:.2} mm, Archimedes with the {arms:.2} kg of arms {:.2} mm",
        draft * 1e3,
        want * 1e3
    );
}
