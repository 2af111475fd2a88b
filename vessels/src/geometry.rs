//! Shapes and mounting points of the aPad and the aMussel: the one source the physics,
//! the renderer and the docking controller share. Keep the names stable.
//!
//! **aPad body frame**: origin at the centre of the hull's bottom face (keel), x forward
//! (bow, dock 0), y left (port), z up. The hull box spans z ∈ [0, [`APAD_HEIGHT_M`]].
//!
//! **Dock frame `i`**: origin at the centre of hull face `i` at the keel height (z = 0 of
//! the body), x pointing out of the hull at `α = i·π/2` from the bow, y to its left, z up.
//! Dock-frame points map to body points with [`dock_to_body`].
//!
//! **aMussel body frame**: origin on the axis at the top of the main body cylinder (the
//! shoulder below the neck), z up along the axis; the body hangs below, neck and cap above.
//!
//! Numbers from the thesis (§2.2) are marked *thesis*; the rest are *assumed* design values
//! chosen to be consistent with them and with SPEC §1 (documented per constant).

use std::f32::consts::FRAC_PI_2;

use lagoon_engine::rapier3d::math::Vector;

// ----------------------------------------------------------------------------------------
// aPad hull
// ----------------------------------------------------------------------------------------

/// Hull length along body x (m). *thesis*
pub const APAD_LENGTH_M: f32 = 0.756;
/// Hull width along body y (m). *thesis*
pub const APAD_WIDTH_M: f32 = 0.756;
/// Hull height (m), keel to deck. *thesis*
pub const APAD_HEIGHT_M: f32 = 0.385;
/// Total mass (kg). *thesis* (≈ 25 kg)
pub const APAD_MASS_KG: f32 = 25.0;
/// Half extents of the hull box (m).
pub const APAD_HULL_HALF_M: Vector =
    Vector::new(APAD_LENGTH_M / 2.0, APAD_WIDTH_M / 2.0, APAD_HEIGHT_M / 2.0);
/// Centre of the hull box, body frame (m).
pub const APAD_HULL_CENTRE: Vector = Vector::new(0.0, 0.0, APAD_HEIGHT_M / 2.0);
/// Centre of mass, body frame (m). *assumed*: batteries and thrusters low in the hull.
pub const APAD_COM: Vector = Vector::new(0.0, 0.0, 0.10);
/// Radii of gyration about body x, y, z (m). *assumed* (a filled box would give 0.24, 0.24, 0.31).
pub const APAD_GYRATION_M: Vector = Vector::new(0.22, 0.22, 0.28);
/// Still-water draft (m) of the hull in water of density `rho_kg_m3`.
pub fn apad_draft_m(rho_kg_m3: f32) -> f32 {
    APAD_MASS_KG / (rho_kg_m3 * APAD_LENGTH_M * APAD_WIDTH_M)
}

// ----------------------------------------------------------------------------------------
// Thrusters
// ----------------------------------------------------------------------------------------

/// Where a thruster sits and where it pushes (body frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrusterMount {
    /// Centre of the propeller, body frame (m).
    pub position: Vector,
    /// Direction of positive (forward) thrust in the horizontal plane, from body x
    /// counter-clockwise (rad).
    pub direction_rad: f32,
}

/// Distance of each thruster from the hull centre along x and y (m). *assumed*: at the
/// corners, inset 48 mm from the hull sides.
pub const THRUSTER_INSET_XY_M: f32 = 0.33;
/// Height of the thruster axes, body frame (m). *assumed*: pods 40 mm below the keel.
pub const THRUSTER_Z_M: f32 = -0.04;
/// The four thrusters in X configuration (45° to the body axes), order: front-left,
/// front-right, rear-left, rear-right. Every thruster's forward thrust has a positive surge
/// component; each is perpendicular to its corner's diagonal, so all four give yaw moment.
pub const APAD_THRUSTERS: [ThrusterMount; 4] = [
    ThrusterMount {
        position: Vector::new(THRUSTER_INSET_XY_M, THRUSTER_INSET_XY_M, THRUSTER_Z_M),
        direction_rad: -std::f32::consts::FRAC_PI_4,
    },
    ThrusterMount {
        position: Vector::new(THRUSTER_INSET_XY_M, -THRUSTER_INSET_XY_M, THRUSTER_Z_M),
        direction_rad: std::f32::consts::FRAC_PI_4,
    },
    ThrusterMount {
        position: Vector::new(-THRUSTER_INSET_XY_M, THRUSTER_INSET_XY_M, THRUSTER_Z_M),
        direction_rad: std::f32::consts::FRAC_PI_4,
    },
    ThrusterMount {
        position: Vector::new(-THRUSTER_INSET_XY_M, -THRUSTER_INSET_XY_M, THRUSTER_Z_M),
        direction_rad: -std::f32::consts::FRAC_PI_4,
    },
];
/// Thruster pod radius and length, for drawing (m). *assumed*
pub const THRUSTER_POD_RADIUS_M: f32 = 0.045;
/// Thruster pod length (m). *assumed*
pub const THRUSTER_POD_LENGTH_M: f32 = 0.11;

// ----------------------------------------------------------------------------------------
// Docks (dock frame, see the module docs)
// ----------------------------------------------------------------------------------------

/// Number of docks. *thesis*
pub const DOCK_COUNT: usize = 4;
/// Angle of dock `i` from the bow, counter-clockwise (rad): `α = i·π/2`. *thesis*
pub fn dock_angle_rad(i: usize) -> f32 {
    i as f32 * FRAC_PI_2
}
/// Height of the dock's charging coils (and of the captured aMussel's neck coils), body z (m).
/// *assumed*: the neck of a floating aMussel ([`AMUSSEL_FLOAT_WATERLINE_Z_M`]) beside a
/// floating aPad ([`apad_draft_m`] at 1025 kg/m³).
pub const DOCK_COIL_Z_M: f32 = 0.093;
/// Bottom of the prongs, coil plate and shutter arm, body z (m). *assumed*: they reach
/// 0.16 m below the keel, alongside the aMussel's body, so a node tilted or pulled down by
/// drag while carried cannot slip out underneath.
pub const DOCK_PARTS_BOTTOM_Z_M: f32 = -0.16;
/// Top of the prongs, coil plate and shutter arm, body z (m). *assumed*: above the cap of a
/// node riding 50 mm high.
pub const DOCK_PARTS_TOP_Z_M: f32 = 0.19;
/// Vertical centre of the dock parts, body z (m).
pub const DOCK_PARTS_CENTRE_Z_M: f32 = (DOCK_PARTS_BOTTOM_Z_M + DOCK_PARTS_TOP_Z_M) / 2.0;
/// Half height of the dock parts (m).
pub const DOCK_HALF_HEIGHT_M: f32 = (DOCK_PARTS_TOP_Z_M - DOCK_PARTS_BOTTOM_Z_M) / 2.0;
/// Coil plate (resin block with three coils) against the hull face: centre and half extents,
/// dock frame (m). *assumed*
pub const DOCK_COIL_PLATE_CENTRE: Vector = Vector::new(0.01, 0.0, DOCK_PARTS_CENTRE_Z_M);
/// Coil plate half extents (m).
pub const DOCK_COIL_PLATE_HALF_M: Vector = Vector::new(0.01, 0.075, DOCK_HALF_HEIGHT_M);
/// Where a captured aMussel's axis sits, dock frame (m): plate depth plus cap radius.
pub const DOCK_SLOT_CENTRE: Vector = Vector::new(0.08, 0.0, DOCK_COIL_Z_M);
/// Prong thickness (m). *assumed* (thin delrin, final design)
pub const PRONG_THICKNESS_M: f32 = 0.01;
/// Straight part of the left prong (the right one mirrors y): from `(x0, y)` to `(x1, y)`,
/// dock frame (m), prong centre line; its inner face leaves 10 mm either side of the cap
/// of an aMussel in the slot. *assumed*
pub const PRONG_STRAIGHT: [[f32; 2]; 2] = [[0.02, 0.075], [0.14, 0.075]];
/// Flared part of the left prong, centre line from the end of the straight part to the tip,
/// dock frame (m). The tip's |y| (0.165 m) sets the capture width: an aMussel whose axis is
/// inside it is funnelled in (±130 mm tolerance), one outside is pushed away. *assumed*
pub const PRONG_FLARE: [[f32; 2]; 2] = [[0.14, 0.075], [0.30, 0.165]];

/// A straight box segment in the dock frame: centre, yaw about z, half extents (m, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DockBox {
    /// Centre, dock frame (m).
    pub centre: Vector,
    /// Rotation about z, dock frame (rad).
    pub yaw_rad: f32,
    /// Half extents in the box's own axes (m).
    pub half: Vector,
}

/// The boxes making up prong `side` (0 = left, +y; 1 = right, −y), dock frame.
pub fn prong_boxes(side: usize) -> [DockBox; 2] {
    let s = if side == 0 { 1.0 } else { -1.0 };
    let seg = |[[x0, y0], [x1, y1]]: [[f32; 2]; 2]| {
        let (dx, dy) = (x1 - x0, s * (y1 - y0));
        DockBox {
            centre: Vector::new((x0 + x1) / 2.0, s * (y0 + y1) / 2.0, DOCK_PARTS_CENTRE_Z_M),
            yaw_rad: dy.atan2(dx),
            half: Vector::new(
                (dx * dx + dy * dy).sqrt() / 2.0,
                PRONG_THICKNESS_M / 2.0,
                DOCK_HALF_HEIGHT_M,
            ),
        }
    };
    [seg(PRONG_STRAIGHT), seg(PRONG_FLARE)]
}

/// Shutter arm hinge (vertical axis), dock frame (m): outside the right prong, in front of
/// the slot, at the dock parts' mid-height (the arm spans the same heights). *assumed*
pub const SHUTTER_PIVOT: Vector = Vector::new(0.15, -0.09, DOCK_PARTS_CENTRE_Z_M);
/// Shutter arm length from the hinge (m). *assumed*
pub const SHUTTER_LENGTH_M: f32 = 0.18;
/// Shutter arm thickness (m). *assumed*
pub const SHUTTER_THICKNESS_M: f32 = 0.016;
/// Shutter arm mass (kg). *assumed*
pub const SHUTTER_MASS_KG: f32 = 0.2;
/// Arm angle when closed (rad, about dock z from dock x): across the mouth, its inner face
/// 2 mm in front of a slotted aMussel's cap.
pub const SHUTTER_CLOSED_RAD: f32 = FRAC_PI_2;
/// Arm angle when open (rad): folded back along the outside of the right prong's flare.
pub const SHUTTER_OPEN_RAD: f32 = -0.536;
/// Slot sensor, horizontal half extents about [`DOCK_SLOT_CENTRE`] (dock x, y; m) within
/// which the aMussel's axis counts as in the slot: the whole straight part of the prongs, so
/// the closing shutter pushes a node that stopped short the rest of the way. *assumed*
pub const SLOT_SENSOR_HALF_XY_M: [f32; 2] = [0.06, 0.03];
/// Slot sensor, vertical window for the neck-coil centre, body z (m): between the bottom and
/// top of the dock parts, where prongs, plate and arm still enclose the node's body or cap (a
/// carried node rides lower when drag pulls on its long body).
pub const SLOT_SENSOR_Z_RANGE_M: [f32; 2] = [DOCK_PARTS_BOTTOM_Z_M, DOCK_PARTS_TOP_Z_M];
/// Coil alignment tolerance: horizontal distance of the aMussel axis from the slot centre
/// (m). *assumed*
pub const COIL_ALIGN_HORIZONTAL_M: f32 = 0.02;
/// Coil alignment tolerance: vertical offset of the neck coils from the dock coils (m).
/// *assumed*, equal to the mechanical vertical tolerance (thesis ±50 mm).
pub const COIL_ALIGN_VERTICAL_M: f32 = 0.05;

/// Dock origin and angle in the body frame: `(origin, α)`.
pub fn dock_origin_body(i: usize) -> (Vector, f32) {
    let a = dock_angle_rad(i);
    (
        Vector::new(
            APAD_LENGTH_M / 2.0 * a.cos(),
            APAD_LENGTH_M / 2.0 * a.sin(),
            0.0,
        ),
        a,
    )
}

/// Maps a dock-frame point of dock `i` to the body frame.
pub fn dock_to_body(i: usize, p: Vector) -> Vector {
    let (o, a) = dock_origin_body(i);
    let (s, c) = a.sin_cos();
    o + Vector::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z)
}

// ----------------------------------------------------------------------------------------
// Kinect and pan mechanism
// ----------------------------------------------------------------------------------------

/// Pan axis: vertical through the deck centre; the pan motor sits on the deck here, body
/// frame (m). *assumed*
pub const PAN_PIVOT: Vector = Vector::new(0.0, 0.0, APAD_HEIGHT_M);
/// Height of the camera's optical centre above the keel, body z (m). *assumed*: a mast
/// lifts the tube 0.30 m above the deck.
pub const KINECT_HEIGHT_M: f32 = 0.685;
/// Horizontal offset of the optical centre from the pan axis along the look direction (m).
/// *assumed*: the pan arm carries the tube out to 0.18 m from the deck edge, so the camera
/// looks down past the edge into the dock: a cap stays in view until it is 0.24 m from the
/// coil plate, instead of vanishing behind the deck 0.6 m out.
pub const KINECT_RADIAL_OFFSET_M: f32 = 0.20;
/// Downward tilt of the optical axis below the horizontal (rad). *assumed*: 22° puts the far
/// edge of the vision ROI (the upright view's far 25 % is cropped) 6 m out on flat water, so a
/// cap 4–5 m away is seen, and the image bottom on the dock's funnel.
pub const KINECT_PITCH_DOWN_RAD: f32 = 0.384;
/// Plexiglass tube radius (m). *assumed*
pub const KINECT_TUBE_RADIUS_M: f32 = 0.06;
/// Plexiglass tube length along the camera's (sideways) long axis (m). *assumed*
pub const KINECT_TUBE_LENGTH_M: f32 = 0.32;
/// GPS antenna puck on top of the tube: radius and height (m). *assumed*
pub const GPS_ANTENNA_RADIUS_M: f32 = 0.04;
/// GPS antenna height (m). *assumed*
pub const GPS_ANTENNA_HEIGHT_M: f32 = 0.02;

/// The camera's optical centre, body frame (m), with the mount panned to `pan_rad` (0 looks
/// over dock 0, `π/2` over dock 1, ...).
pub fn kinect_position_body(pan_rad: f32) -> Vector {
    let (s, c) = pan_rad.sin_cos();
    Vector::new(
        KINECT_RADIAL_OFFSET_M * c,
        KINECT_RADIAL_OFFSET_M * s,
        KINECT_HEIGHT_M,
    )
}

/// Unit optical axis, body frame, with the mount panned to `pan_rad`.
pub fn kinect_forward_body(pan_rad: f32) -> Vector {
    let (s, c) = pan_rad.sin_cos();
    let (sp, cp) = KINECT_PITCH_DOWN_RAD.sin_cos();
    Vector::new(cp * c, cp * s, -sp)
}

// ----------------------------------------------------------------------------------------
// aMussel
// ----------------------------------------------------------------------------------------

/// Main body cylinder radius (m). SPEC *assumed* (Ø 0.11 m).
pub const AMUSSEL_BODY_RADIUS_M: f32 = 0.055;
/// Main body cylinder height (m); spans z ∈ [−0.37, 0]. *assumed*: SPEC's 0.45 m read as the
/// overall height, body + neck + cap.
pub const AMUSSEL_BODY_HEIGHT_M: f32 = 0.37;
/// Neck radius (m); the neck carries the three receiver coils. *assumed*
pub const AMUSSEL_NECK_RADIUS_M: f32 = 0.025;
/// Neck height (m); spans z ∈ [0, 0.06]. *assumed*
pub const AMUSSEL_NECK_HEIGHT_M: f32 = 0.06;
/// Cap radius (m). SPEC *assumed* (Ø 0.12 m).
pub const AMUSSEL_CAP_RADIUS_M: f32 = 0.06;
/// Cap height (m); spans z ∈ [0.06, 0.08]. *assumed*
pub const AMUSSEL_CAP_HEIGHT_M: f32 = 0.02;
/// Overall height (m): 0.45, SPEC *assumed*.
pub const AMUSSEL_HEIGHT_M: f32 =
    AMUSSEL_BODY_HEIGHT_M + AMUSSEL_NECK_HEIGHT_M + AMUSSEL_CAP_HEIGHT_M;
/// Centre of the body cylinder, aMussel frame (m).
pub const AMUSSEL_BODY_CENTRE: Vector = Vector::new(0.0, 0.0, -AMUSSEL_BODY_HEIGHT_M / 2.0);
/// Centre of the neck, aMussel frame (m); also the centre of the receiver coils.
pub const AMUSSEL_NECK_CENTRE: Vector = Vector::new(0.0, 0.0, AMUSSEL_NECK_HEIGHT_M / 2.0);
/// Centre of the cap, aMussel frame (m).
pub const AMUSSEL_CAP_CENTRE: Vector =
    Vector::new(0.0, 0.0, AMUSSEL_NECK_HEIGHT_M + AMUSSEL_CAP_HEIGHT_M / 2.0);
/// Red reflective tape: covers the cap's top disc and its whole side band,
/// z ∈ [[`AMUSSEL_TAPE_BOTTOM_Z_M`], [`AMUSSEL_TAPE_TOP_Z_M`]], radius [`AMUSSEL_CAP_RADIUS_M`].
pub const AMUSSEL_TAPE_BOTTOM_Z_M: f32 = AMUSSEL_NECK_HEIGHT_M;
/// Top of the tape (the cap's top face), aMussel z (m).
pub const AMUSSEL_TAPE_TOP_Z_M: f32 = AMUSSEL_NECK_HEIGHT_M + AMUSSEL_CAP_HEIGHT_M;
/// Tape colour, linear RGB in [0, 1] (saturated red, bright in IR). *assumed*
pub const AMUSSEL_TAPE_RGB: [f32; 3] = [0.85, 0.03, 0.03];
/// Design waterline when floating with the piston fully out, aMussel z (m): the cap top is
/// then 0.10 m above the water (SPEC ≈ 0.1 m).
pub const AMUSSEL_FLOAT_WATERLINE_Z_M: f32 = -0.02;
/// Buoyancy engine stroke: the piston displaces up to ± this volume (m³). *assumed*, derived:
/// SPEC's ±60 mL cannot both sink the node and lift a Ø 0.12 m cap 0.1 m clear (the part
/// above the design waterline displaces 0.53 L), so the stroke is sized to
/// `0.45 L > 0.53 L / 2` with 0.37 L (3.7 N) of sinking margin — enough for seabed friction
/// to hold the node against a 0.2 m/s current.
pub const AMUSSEL_PISTON_MAX_M3: f32 = 0.45e-3;
/// Mass (kg), derived so that with the piston fully out the node floats at
/// [`AMUSSEL_FLOAT_WATERLINE_Z_M`] in 1025 kg/m³ water: `ρ (V_hull − V_above + V_piston)`.
/// SPEC *assumed* ≈ 3.5 kg.
pub const AMUSSEL_MASS_KG: f32 = 3.870;
/// Centre of mass, aMussel frame (m). *assumed*: batteries and piston motor at the bottom.
pub const AMUSSEL_COM: Vector = Vector::new(0.0, 0.0, -0.25);
/// Where the piston's displaced volume acts, aMussel frame (m). *assumed*
pub const AMUSSEL_PISTON_POINT: Vector = Vector::new(0.0, 0.0, -0.33);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amussel_mass_floats_the_cap_ten_centimetres_clear() {
        let area = |r: f32| std::f32::consts::PI * r * r;
        let hull = area(AMUSSEL_BODY_RADIUS_M) * AMUSSEL_BODY_HEIGHT_M
            + area(AMUSSEL_NECK_RADIUS_M) * AMUSSEL_NECK_HEIGHT_M
            + area(AMUSSEL_CAP_RADIUS_M) * AMUSSEL_CAP_HEIGHT_M;
        let above = hull
            - area(AMUSSEL_BODY_RADIUS_M) * (AMUSSEL_BODY_HEIGHT_M + AMUSSEL_FLOAT_WATERLINE_Z_M);
        let mass = 1025.0 * (hull - above + AMUSSEL_PISTON_MAX_M3);
        assert!((mass - AMUSSEL_MASS_KG).abs() < 0.01, "{mass}");
        assert!(AMUSSEL_PISTON_MAX_M3 > above / 2.0);
        assert!((AMUSSEL_TAPE_TOP_Z_M - AMUSSEL_FLOAT_WATERLINE_Z_M - 0.10).abs() < 1e-6);
        assert!((AMUSSEL_HEIGHT_M - 0.45).abs() < 1e-6);
    }

    #[test]
    fn docks_face_out_at_quarter_turns_and_coils_match_floating_heights() {
        let p = dock_to_body(1, DOCK_SLOT_CENTRE);
        assert!(p.x.abs() < 1e-6 && (p.y - (0.378 + 0.08)).abs() < 1e-6);
        let neck_world = AMUSSEL_NECK_CENTRE.z - AMUSSEL_FLOAT_WATERLINE_Z_M;
        assert!((apad_draft_m(1025.0) + neck_world - DOCK_COIL_Z_M).abs() < 0.002);
        let [straight, flare] = prong_boxes(1);
        assert!(straight.centre.y < 0.0 && flare.yaw_rad < 0.0);
    }
}
