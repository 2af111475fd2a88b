//! Rigid bodies, colliders and water coefficients of the aPad and the aMussel, built from
//! [`crate::geometry`].
//!
//! Added mass, radiation and wave excitation come from the boundary-element tables in
//! `hydro/coefficients/` (`apad.json`: the hull with its four docks' prongs and plates;
//! `amussel.json`; see `hydro/CARD.md`), compiled in and read once. The damping constants
//! here are the **viscous** part only, what potential flow lacks (drag).
//!
//! The engine scales every damping coefficient by the submerged fraction `s` of the hull
//! volume (coefficients are for the fully submerged hull). The aPad floats with only
//! `s₀ ≈ 0.11` of its box under water, so its coefficients are written here as the
//! **effective** values at that draft (what the vehicle feels, and what the controller's
//! feedforward uses) and divided by `s₀` for the engine.

use std::f32::consts::FRAC_PI_2;
use std::sync::{Arc, OnceLock};

use lagoon_engine::HydroBody;
use lagoon_engine::hydrodynamics::{HydroCoefficients, WindExposure};
use lagoon_engine::hydrostatics::{HullMesh, HullPart};
use lagoon_engine::potential_flow::PotentialFlow;
use lagoon_engine::rapier3d::math::{Pose, Rotation, Vector};
use lagoon_engine::rapier3d::prelude::*;

use crate::controller::DampingModel;
use crate::geometry::*;

/// Reference water density for the derived design values (kg/m³).
pub const DESIGN_WATER_DENSITY_KG_M3: f32 = 1025.0;

/// aPad effective viscous linear damping per DOF (surge, sway, heave, roll, pitch, yaw):
/// N·s/m, N·m·s/rad. *assumed*: surge, sway and yaw as tuned with the quadratic terms for
/// the top speed; heave, roll and pitch the quadratic term at 0.1 m/s (0.1 rad/s), so that
/// motion near rest decays (their wave damping is the BEM's radiation).
pub const APAD_LINEAR_DAMPING: [f32; 6] = [10.0, 10.0, 15.0, 1.0, 1.0, 5.0];
/// aPad effective quadratic damping per DOF: N·s²/m², N·m·s²/rad². *assumed*: surge/sway
/// chosen for a top surge speed of 1.0 m/s at full thrust (see [`apad_top_speed_m_s`]).
pub const APAD_QUADRATIC_DAMPING: [f32; 6] = [46.0, 46.0, 150.0, 10.0, 10.0, 10.0];
/// aPad area exposed to wind along body x and y, fully out of the water (m²): hull side
/// above the waterline plus the Kinect mast and tube, divided by the emerged fraction. *assumed*
pub const APAD_WIND_AREA_M2: f32 = 0.34;

/// Submerged fraction of the aPad hull at its still-water draft.
pub fn apad_nominal_submerged_fraction(rho_kg_m3: f32) -> f32 {
    apad_draft_m(rho_kg_m3) / APAD_HEIGHT_M
}

/// The aPad's water description for the engine.
pub fn apad_hydro(rho_kg_m3: f32) -> HydroBody {
    let s0 = apad_nominal_submerged_fraction(rho_kg_m3);
    let coefficients = HydroCoefficients {
        linear: APAD_LINEAR_DAMPING.map(|c| c / s0),
        quadratic: APAD_QUADRATIC_DAMPING.map(|c| c / s0),
        added_mass: [0.0; 6],
    };
    HydroBody {
        hull: HullMesh::new(vec![HullPart::cuboid(APAD_HULL_CENTRE, APAD_HULL_HALF_M)]),
        coefficients,
        wind: WindExposure {
            frontal_area_m2: APAD_WIND_AREA_M2,
            lateral_area_m2: APAD_WIND_AREA_M2,
            drag_coefficient: 1.0,
        },
        potential: Some(table(&APAD_TABLE, rho_kg_m3)),
    }
}

/// A BEM table compiled in, parsed on first use.
struct Table {
    file: &'static str,
    text: &'static str,
    parsed: OnceLock<PotentialFlow>,
}

static APAD_TABLE: Table = Table {
    file: "hydro/coefficients/apad.json",
    text: include_str!("../../hydro/coefficients/apad.json"),
    parsed: OnceLock::new(),
};

static AMUSSEL_TABLE: Table = Table {
    file: "hydro/coefficients/amussel.json",
    text: include_str!("../../hydro/coefficients/amussel.json"),
    parsed: OnceLock::new(),
};

/// `table`'s potential flow in water of density `rho_kg_m3`.
fn table(table: &Table, rho_kg_m3: f32) -> Arc<PotentialFlow> {
    let flow = table.parsed.get_or_init(|| {
        PotentialFlow::from_json(table.text, table.file)
            .unwrap_or_else(|e| panic!("the committed BEM table is readable: {e}"))
    });
    Arc::new(flow.for_density(f64::from(rho_kg_m3)))
}

/// The damping model of surge, sway and yaw rate the speed controller's feedforward uses.
pub fn apad_damping_model() -> DampingModel {
    DampingModel {
        linear: [
            APAD_LINEAR_DAMPING[0],
            APAD_LINEAR_DAMPING[1],
            APAD_LINEAR_DAMPING[5],
        ],
        quadratic: [
            APAD_QUADRATIC_DAMPING[0],
            APAD_QUADRATIC_DAMPING[1],
            APAD_QUADRATIC_DAMPING[5],
        ],
    }
}

/// Top surge speed (m/s) in still water for a total surge thrust `thrust_n`:
/// the root of `d_l u + d_q u² = X`.
pub fn apad_top_speed_m_s(thrust_n: f32) -> f32 {
    let (dl, dq) = (APAD_LINEAR_DAMPING[0], APAD_QUADRATIC_DAMPING[0]);
    (-dl + (dl * dl + 4.0 * dq * thrust_n).sqrt()) / (2.0 * dq)
}

/// Friction of the delrin prongs, coil plates and shutter arm; combined with the aMussel's
/// shell by taking the smaller (delrin is the slippery partner).
pub const PRONG_FRICTION: f32 = 0.1;
/// Friction of the aMussel's shell.
pub const AMUSSEL_FRICTION: f32 = 0.5;

fn yaw(angle_rad: f32) -> Rotation {
    Rotation::from_rotation_z(angle_rad)
}

/// The aPad rigid body at `(x, y)` heading `heading_rad`, floating at its still-water draft,
/// with its colliders: hull box, and per dock one compound of the coil plate and two prongs
/// (massless; the hull collider carries mass and inertia).
pub fn apad_body(
    position_m: [f32; 2],
    heading_rad: f32,
    rho_kg_m3: f32,
) -> (RigidBodyBuilder, Vec<ColliderBuilder>) {
    let g = APAD_GYRATION_M;
    let inertia = Vector::new(g.x * g.x, g.y * g.y, g.z * g.z) * APAD_MASS_KG;
    let z = -apad_draft_m(rho_kg_m3);
    let body = RigidBodyBuilder::dynamic().pose(Pose::from_parts(
        Vector::new(position_m[0], position_m[1], z),
        yaw(heading_rad),
    ));
    // Mass properties are given in the hull collider's frame (centred on the box).
    let mut colliders = vec![
        ColliderBuilder::cuboid(APAD_HULL_HALF_M.x, APAD_HULL_HALF_M.y, APAD_HULL_HALF_M.z)
            .translation(APAD_HULL_CENTRE)
            .mass_properties(MassProperties::new(
                APAD_COM - APAD_HULL_CENTRE,
                APAD_MASS_KG,
                inertia,
            ))
            .friction(0.5),
    ];
    // One compound collider per dock (coil plate and both prongs): fewer contact pairs.
    for dock in 0..DOCK_COUNT {
        let (_, alpha) = dock_origin_body(dock);
        let plate = DockBox {
            centre: DOCK_COIL_PLATE_CENTRE,
            yaw_rad: 0.0,
            half: DOCK_COIL_PLATE_HALF_M,
        };
        let parts = [plate]
            .into_iter()
            .chain(prong_boxes(0))
            .chain(prong_boxes(1))
            .map(|b| {
                let pose = Pose::from_parts(dock_to_body(dock, b.centre), yaw(alpha + b.yaw_rad));
                (pose, SharedShape::cuboid(b.half.x, b.half.y, b.half.z))
            })
            .collect();
        colliders.push(
            ColliderBuilder::compound(parts)
                .density(0.0)
                .friction(PRONG_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Min),
        );
    }
    (body, colliders)
}

/// The shutter arm of `dock` on an aPad at `apad_pose`: a dynamic body with its hinge origin
/// at [`SHUTTER_PIVOT`], rotated open; the arm collider extends along the dock's x rotated by
/// the joint angle. Returns the body, its collider and the hinge point in the aPad body frame.
pub fn shutter_arm(apad_pose: &Pose, dock: usize) -> (RigidBodyBuilder, ColliderBuilder, Vector) {
    let (_, alpha) = dock_origin_body(dock);
    let pivot_body = dock_to_body(dock, SHUTTER_PIVOT);
    let pivot_world = apad_pose.transform_point(pivot_body);
    let body = RigidBodyBuilder::dynamic()
        .pose(Pose::from_parts(
            pivot_world,
            apad_pose.rotation * yaw(SHUTTER_OPEN_RAD),
        ))
        .can_sleep(true);
    let (s, c) = alpha.sin_cos();
    let centre = Vector::new(c * SHUTTER_LENGTH_M / 2.0, s * SHUTTER_LENGTH_M / 2.0, 0.0);
    let collider = ColliderBuilder::cuboid(
        SHUTTER_LENGTH_M / 2.0,
        SHUTTER_THICKNESS_M / 2.0,
        DOCK_HALF_HEIGHT_M,
    )
    .position(Pose::from_parts(centre, yaw(alpha)))
    .mass(SHUTTER_MASS_KG)
    .friction(PRONG_FRICTION)
    .friction_combine_rule(CoefficientCombineRule::Min);
    (body, collider, pivot_body)
}

/// aMussel linear damping per DOF, fully submerged: N·s/m, N·m·s/rad. *assumed*
pub const AMUSSEL_LINEAR_DAMPING: [f32; 6] = [2.0, 2.0, 8.0, 0.5, 0.5, 0.02];
/// aMussel quadratic damping per DOF, fully submerged: ½ ρ C_d A with C_d ≈ 1 on the side
/// (0.05 m²) and ≈ 0.9 on the end (0.0095 m²). N·s²/m², N·m·s²/rad². *assumed*
pub const AMUSSEL_QUADRATIC_DAMPING: [f32; 6] = [25.0, 25.0, 4.5, 0.2, 0.2, 0.002];
/// Prism sides of the aMussel's hull mesh cylinders (buoyancy; each keeps the exact area).
pub const AMUSSEL_MESH_SEGMENTS: u16 = 8;
/// The body's hull mesh is split at this aMussel z (m) so that, floating, only the short
/// top ring is clipped by the water plane and the long lower part is taken whole.
pub const AMUSSEL_MESH_SPLIT_Z_M: f32 = -0.10;

/// Total hull volume of the aMussel (m³): body, neck and cap.
pub fn amussel_hull_volume_m3() -> f32 {
    let area = |r: f32| std::f32::consts::PI * r * r;
    area(AMUSSEL_BODY_RADIUS_M) * AMUSSEL_BODY_HEIGHT_M
        + area(AMUSSEL_NECK_RADIUS_M) * AMUSSEL_NECK_HEIGHT_M
        + area(AMUSSEL_CAP_RADIUS_M) * AMUSSEL_CAP_HEIGHT_M
}

/// Piston volume at which the fully submerged aMussel is neutrally buoyant (m³).
pub fn amussel_neutral_piston_m3(rho_kg_m3: f32) -> f32 {
    AMUSSEL_MASS_KG / rho_kg_m3 - amussel_hull_volume_m3()
}

/// The aMussel's water description for the engine, in water of density `rho_kg_m3`.
pub fn amussel_hydro(rho_kg_m3: f32) -> HydroBody {
    let n = AMUSSEL_MESH_SEGMENTS;
    let (bottom, split) = (-AMUSSEL_BODY_HEIGHT_M, AMUSSEL_MESH_SPLIT_Z_M);
    let lower = Vector::new(0.0, 0.0, (bottom + split) / 2.0);
    let upper = Vector::new(0.0, 0.0, split / 2.0);
    let hull = HullMesh::new(vec![
        HullPart::cylinder(lower, AMUSSEL_BODY_RADIUS_M, (split - bottom) / 2.0, n),
        HullPart::cylinder(upper, AMUSSEL_BODY_RADIUS_M, -split / 2.0, n),
        HullPart::cylinder(
            AMUSSEL_NECK_CENTRE,
            AMUSSEL_NECK_RADIUS_M,
            AMUSSEL_NECK_HEIGHT_M / 2.0,
            n / 2,
        ),
        HullPart::cylinder(
            AMUSSEL_CAP_CENTRE,
            AMUSSEL_CAP_RADIUS_M,
            AMUSSEL_CAP_HEIGHT_M / 2.0,
            n,
        ),
    ]);
    let side = 2.0 * AMUSSEL_BODY_RADIUS_M * AMUSSEL_HEIGHT_M;
    HydroBody {
        hull,
        coefficients: HydroCoefficients {
            linear: AMUSSEL_LINEAR_DAMPING,
            quadratic: AMUSSEL_QUADRATIC_DAMPING,
            added_mass: [0.0; 6],
        },
        wind: WindExposure {
            frontal_area_m2: side,
            lateral_area_m2: side,
            drag_coefficient: 0.8,
        },
        potential: Some(table(&AMUSSEL_TABLE, rho_kg_m3)),
    }
}

/// The aMussel rigid body with its frame origin at `origin_m` (world), upright, and its
/// collider: a compound of the body and cap cylinders. The neck gets no
/// collider: it is shadowed by the wider body and cap for every dock part (all taller than
/// the neck), and each collider costs a contact pair with the seabed every step.
pub fn amussel_body(origin_m: Vector) -> (RigidBodyBuilder, Vec<ColliderBuilder>) {
    let (r, h) = (AMUSSEL_BODY_RADIUS_M, AMUSSEL_HEIGHT_M);
    let m = AMUSSEL_MASS_KG;
    let ixx = m * (3.0 * r * r + h * h) / 12.0;
    let inertia = Vector::new(ixx, ixx, m * r * r / 2.0);
    let body = RigidBodyBuilder::dynamic().translation(origin_m);
    // Rapier cylinders are along y; rotate them about x onto the aMussel's z axis. One
    // compound collider (one contact pair with the seabed), carrying mass and inertia.
    let upright = Rotation::from_rotation_x(FRAC_PI_2);
    let part = |centre: Vector, radius: f32, height: f32| {
        (
            Pose::from_parts(centre, upright),
            SharedShape::cylinder(height / 2.0, radius),
        )
    };
    let colliders = vec![
        ColliderBuilder::compound(vec![
            part(
                AMUSSEL_BODY_CENTRE,
                AMUSSEL_BODY_RADIUS_M,
                AMUSSEL_BODY_HEIGHT_M,
            ),
            part(
                AMUSSEL_CAP_CENTRE,
                AMUSSEL_CAP_RADIUS_M,
                AMUSSEL_CAP_HEIGHT_M,
            ),
        ])
        .mass_properties(MassProperties::new(AMUSSEL_COM, m, inertia))
        .friction(AMUSSEL_FRICTION),
    ];
    (body, colliders)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_speed_is_one_metre_per_second_and_hover_needs_a_retracted_piston() {
        let surge = 4.0 * std::f32::consts::FRAC_1_SQRT_2 * 20.0;
        let u = apad_top_speed_m_s(surge);
        assert!((u - 1.0).abs() < 0.02, "{u}");
        let neutral = amussel_neutral_piston_m3(DESIGN_WATER_DENSITY_KG_M3);
        assert!(
            neutral < 0.0 && neutral > -AMUSSEL_PISTON_MAX_M3,
            "{neutral}"
        );
    }
}
