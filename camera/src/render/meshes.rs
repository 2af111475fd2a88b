//! Procedural triangle meshes of the aPad, the aMussels and the distractors, built from the
//! same dimensions as the physics shapes ([`lagoon_vessels::geometry`]), in world space.

use std::f32::consts::TAU;

use bytemuck::{Pod, Zeroable};
use lagoon_engine::rapier3d::glamx::glam::{Quat, Vec3};
use lagoon_vessels::geometry as g;

use super::snapshot::{ApadState, Distractor, DistractorKind, MusselState, Pose};

/// Object ids written to the ID pass (one `u32` per pixel).
pub mod object_id {
    /// Nothing drawn: sky.
    pub const SKY: u32 = 0;
    /// The water surface.
    pub const WATER: u32 = 1;
    /// Any aPad part.
    pub const APAD: u32 = 2;
    /// Any distractor.
    pub const DISTRACTOR: u32 = 3;
    /// aMussel `i`'s body and neck: `MUSSEL_BODY + i`.
    pub const MUSSEL_BODY: u32 = 0x100;
    /// aMussel `i`'s cap (the red tape): `CAP + i`.
    pub const CAP: u32 = 0x200;
}

/// Material indices into the shader's material table ([`MATERIALS`]).
pub mod material {
    /// aPad hull (white plastic).
    pub const HULL: u32 = 0;
    /// Dock coil plates, thruster pods, mast (dark grey).
    pub const DARK: u32 = 1;
    /// Delrin prongs and shutter arm.
    pub const DELRIN: u32 = 2;
    /// aMussel body and neck.
    pub const MUSSEL: u32 = 3;
    /// Red retro-reflective tape on the cap.
    pub const TAPE: u32 = 4;
    /// Floating wood.
    pub const WOOD: u32 = 5;
    /// Lily pad.
    pub const LEAF: u32 = 6;
    /// Red buoy paint (not retro-reflective).
    pub const BUOY: u32 = 7;
    /// Pontoon concrete.
    pub const PONTOON: u32 = 8;
}

/// Surface optics of one material.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Material {
    /// Diffuse albedo, linear RGB.
    pub albedo_rgb: [f32; 3],
    /// Diffuse albedo in the Kinect's near-IR band (≈ 830 nm).
    pub albedo_ir: f32,
    /// Specular reflectance at normal incidence.
    pub specular: f32,
    /// Retro-reflection gain (radiance returned towards the light source, relative to white).
    pub retro: f32,
    /// Specular exponent (Blinn–Phong).
    pub shininess: f32,
    /// Padding to 32 bytes.
    pub pad: f32,
}

const fn mat(
    albedo_rgb: [f32; 3],
    albedo_ir: f32,
    specular: f32,
    retro: f32,
    shininess: f32,
) -> Material {
    Material {
        albedo_rgb,
        albedo_ir,
        specular,
        retro,
        shininess,
        pad: 0.0,
    }
}

/// The material table, indexed by [`material`] constants.
pub const MATERIALS: [Material; 9] = [
    mat([0.70, 0.70, 0.68], 0.60, 0.05, 0.0, 40.0),
    mat([0.05, 0.05, 0.06], 0.08, 0.03, 0.0, 20.0),
    mat([0.80, 0.78, 0.72], 0.70, 0.04, 0.0, 30.0),
    mat([0.10, 0.11, 0.12], 0.15, 0.05, 0.0, 30.0),
    mat(g::AMUSSEL_TAPE_RGB, 0.90, 0.05, 12.0, 10.0),
    mat([0.22, 0.14, 0.07], 0.35, 0.01, 0.0, 5.0),
    mat([0.06, 0.20, 0.04], 0.45, 0.08, 0.0, 30.0),
    mat([0.75, 0.04, 0.03], 0.35, 0.10, 0.0, 40.0),
    mat([0.35, 0.35, 0.33], 0.35, 0.01, 0.0, 5.0),
];

/// One mesh vertex, world frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position (m).
    pub position: [f32; 3],
    /// Unit outward normal.
    pub normal: [f32; 3],
    /// [`material`] index.
    pub material: u32,
    /// [`object_id`].
    pub object: u32,
}

/// A growing triangle list in world space.
#[derive(Default)]
pub struct MeshBuilder {
    /// Triangle-list vertices (three per triangle).
    pub vertices: Vec<Vertex>,
}

/// Where the next primitives go: pose, material and object id.
#[derive(Clone, Copy)]
struct Brush {
    pose: Pose,
    material: u32,
    object: u32,
}

/// Angular segments of the aMussel cap and body (the cap's polygon radius is
/// `cos(π/48)` ≈ 0.998 of the true radius).
pub const CAP_SEGMENTS: usize = 48;

impl MeshBuilder {
    fn tri(&mut self, b: Brush, p: [Vec3; 3], n: [Vec3; 3]) {
        let q = b.pose.rotation();
        for (p, n) in p.into_iter().zip(n) {
            self.vertices.push(Vertex {
                position: b.pose.transform_point(p).to_array(),
                normal: (q * n).to_array(),
                material: b.material,
                object: b.object,
            });
        }
    }

    fn quad(&mut self, b: Brush, p: [Vec3; 4], n: Vec3) {
        self.tri(b, [p[0], p[1], p[2]], [n; 3]);
        self.tri(b, [p[0], p[2], p[3]], [n; 3]);
    }

    /// An oriented box: `centre` (body frame, m), rotated by `yaw` about body z, `half` extents.
    fn cuboid(&mut self, b: Brush, centre: Vec3, yaw: f32, half: Vec3) {
        let r = Quat::from_rotation_z(yaw);
        let corner = |sx: f32, sy: f32, sz: f32| {
            centre + r * Vec3::new(sx * half.x, sy * half.y, sz * half.z)
        };
        for axis in 0..3 {
            for s in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = s;
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut pts = [Vec3::ZERO; 4];
                for (k, (a, c)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .into_iter()
                    .enumerate()
                {
                    let mut sgn = [0.0f32; 3];
                    sgn[axis] = s;
                    sgn[u] = a;
                    sgn[v] = c * s;
                    pts[k] = corner(sgn[0], sgn[1], sgn[2]);
                }
                self.quad(b, pts, r * n);
            }
        }
    }

    /// A z-aligned cylinder from `z0` to `z1` (body frame) of `radius`, with flat end discs.
    fn cylinder(&mut self, b: Brush, radius: f32, z0: f32, z1: f32, segments: usize) {
        for i in 0..segments {
            let (a0, a1) = (
                TAU * i as f32 / segments as f32,
                TAU * (i + 1) as f32 / segments as f32,
            );
            let (n0, n1) = (
                Vec3::new(a0.cos(), a0.sin(), 0.0),
                Vec3::new(a1.cos(), a1.sin(), 0.0),
            );
            let (p0, p1) = (n0 * radius, n1 * radius);
            let z = |p: Vec3, z: f32| p + Vec3::Z * z;
            self.tri(b, [z(p0, z0), z(p1, z0), z(p1, z1)], [n0, n1, n1]);
            self.tri(b, [z(p0, z0), z(p1, z1), z(p0, z1)], [n0, n1, n0]);
            self.tri(b, [Vec3::Z * z1, z(p0, z1), z(p1, z1)], [Vec3::Z; 3]);
            self.tri(b, [Vec3::Z * z0, z(p1, z0), z(p0, z0)], [-Vec3::Z; 3]);
        }
    }

    /// A UV sphere of `radius` centred at body `(0, 0, zc)`.
    fn sphere(&mut self, b: Brush, radius: f32, zc: f32) {
        let (rings, segments) = (10, 20);
        let at = |i: usize, j: usize| {
            let (t, p) = (
                std::f32::consts::PI * i as f32 / rings as f32,
                TAU * j as f32 / segments as f32,
            );
            Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
        };
        for i in 0..rings {
            for j in 0..segments {
                let n = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                let p = n.map(|n| n * radius + Vec3::Z * zc);
                self.tri(b, [p[0], p[1], p[2]], [n[0], n[1], n[2]]);
                self.tri(b, [p[0], p[2], p[3]], [n[0], n[2], n[3]]);
            }
        }
    }

    /// The aPad: hull, thruster pods, four docks (coil plate, two prongs, shutter arm), the
    /// pan mast. The camera's own tube is left out (the lens sits inside it).
    pub fn apad(&mut self, apad: &ApadState) {
        let b = |material| Brush {
            pose: apad.world_from_body,
            material,
            object: object_id::APAD,
        };
        self.cuboid(
            b(material::HULL),
            g::APAD_HULL_CENTRE,
            0.0,
            g::APAD_HULL_HALF_M,
        );
        for t in &g::APAD_THRUSTERS {
            let half = Vec3::new(
                g::THRUSTER_POD_LENGTH_M / 2.0,
                g::THRUSTER_POD_RADIUS_M,
                g::THRUSTER_POD_RADIUS_M,
            );
            self.cuboid(b(material::DARK), t.position, t.direction_rad, half);
        }
        for dock in 0..g::DOCK_COUNT {
            let (_, alpha) = g::dock_origin_body(dock);
            let part = |builder: &mut Self, material, centre: Vec3, yaw: f32, half: Vec3| {
                builder.cuboid(
                    b(material),
                    g::dock_to_body(dock, centre),
                    alpha + yaw,
                    half,
                );
            };
            part(
                self,
                material::DARK,
                g::DOCK_COIL_PLATE_CENTRE,
                0.0,
                g::DOCK_COIL_PLATE_HALF_M,
            );
            for side in 0..2 {
                for seg in g::prong_boxes(side) {
                    part(self, material::DELRIN, seg.centre, seg.yaw_rad, seg.half);
                }
            }
            let closed = apad.shutter_closed[dock].clamp(0.0, 1.0);
            let angle =
                g::SHUTTER_OPEN_RAD + closed * (g::SHUTTER_CLOSED_RAD - g::SHUTTER_OPEN_RAD);
            let (s, c) = angle.sin_cos();
            let centre = g::SHUTTER_PIVOT + Vec3::new(c, s, 0.0) * (g::SHUTTER_LENGTH_M / 2.0);
            let half = Vec3::new(
                g::SHUTTER_LENGTH_M / 2.0,
                g::SHUTTER_THICKNESS_M / 2.0,
                g::DOCK_HALF_HEIGHT_M,
            );
            part(self, material::DELRIN, centre, angle, half);
        }
        let mast_top = g::KINECT_HEIGHT_M - g::KINECT_TUBE_RADIUS_M;
        let mast_half = Vec3::new(0.015, 0.015, (mast_top - g::PAN_PIVOT.z) / 2.0);
        self.cuboid(
            b(material::DARK),
            g::PAN_PIVOT + Vec3::Z * mast_half.z,
            0.0,
            mast_half,
        );
    }

    /// aMussel `index`'s body and neck (the cap is drawn by [`Self::cap`]).
    pub fn mussel_body(&mut self, index: usize, mussel: &MusselState) {
        let pose = mussel.world_from_body;
        let body = Brush {
            pose,
            material: material::MUSSEL,
            object: object_id::MUSSEL_BODY + index as u32,
        };
        self.cylinder(
            body,
            g::AMUSSEL_BODY_RADIUS_M,
            -g::AMUSSEL_BODY_HEIGHT_M,
            0.0,
            24,
        );
        self.cylinder(
            body,
            g::AMUSSEL_NECK_RADIUS_M,
            0.0,
            g::AMUSSEL_NECK_HEIGHT_M,
            16,
        );
    }

    /// The taped cap of aMussel `index`, with its own object id.
    pub fn cap(&mut self, index: usize, mussel: &MusselState) {
        let cap = Brush {
            pose: mussel.world_from_body,
            material: material::TAPE,
            object: object_id::CAP + index as u32,
        };
        self.cylinder(
            cap,
            g::AMUSSEL_CAP_RADIUS_M,
            g::AMUSSEL_TAPE_BOTTOM_Z_M,
            g::AMUSSEL_TAPE_TOP_Z_M,
            CAP_SEGMENTS,
        );
    }

    /// One distractor.
    pub fn distractor(&mut self, d: &Distractor) {
        let s = d.scale;
        let b = |material| Brush {
            pose: d.world_from_body,
            material,
            object: object_id::DISTRACTOR,
        };
        match d.kind {
            DistractorKind::Debris => self.cuboid(
                b(material::WOOD),
                Vec3::new(0.0, 0.0, 0.005),
                0.0,
                Vec3::new(0.2, 0.05, 0.02) * s,
            ),
            DistractorKind::LilyPad => {
                self.cylinder(b(material::LEAF), 0.15 * s, -0.004, 0.006, 20)
            }
            DistractorKind::RedBuoy => self.sphere(b(material::BUOY), 0.15 * s, 0.05 * s),
            DistractorKind::Pontoon => self.cuboid(
                b(material::PONTOON),
                Vec3::ZERO,
                0.0,
                Vec3::new(2.0, 0.75, 0.2) * s,
            ),
        }
    }
}

/// World-space points on the cap's top and bottom rims of `mussel` (for analytic projection).
pub fn cap_rim_points(mussel: &MusselState, per_rim: usize) -> Vec<Vec3> {
    let pose = mussel.world_from_body;
    (0..per_rim)
        .flat_map(|i| {
            let a = TAU * i as f32 / per_rim as f32;
            let p = Vec3::new(a.cos(), a.sin(), 0.0) * g::AMUSSEL_CAP_RADIUS_M;
            [g::AMUSSEL_TAPE_BOTTOM_Z_M, g::AMUSSEL_TAPE_TOP_Z_M]
                .map(|z| pose.transform_point(p + Vec3::Z * z))
        })
        .collect()
}

/// World position of the centre of `mussel`'s cap (m).
pub fn cap_centre(mussel: &MusselState) -> Vec3 {
    mussel
        .world_from_body
        .transform_point(g::AMUSSEL_CAP_CENTRE)
}
