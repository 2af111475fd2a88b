//! Exact submerged volume and centre of buoyancy of a closed hull mesh cut by a plane.
//!
//! The hull is a union of closed, outward-wound triangle meshes ("parts") in the body
//! frame. The part of the hull below a plane is integrated with the divergence theorem:
//! every triangle (clipped to the plane) forms a signed tetrahedron with an apex *on*
//! the plane, so the cap the plane cuts contributes nothing and need not be built.
//! Parts whose bounding sphere is entirely on one side of the plane are taken whole
//! or skipped without clipping.

use rapier3d::math::Vector;

/// One closed, outward-wound triangle mesh (body frame, m).
#[derive(Clone, Debug, PartialEq)]
pub struct HullPart {
    vertices: Vec<Vector>,
    triangles: Vec<[u16; 3]>,
    volume_m3: f32,
    centroid: Vector,
    bound_centre: Vector,
    bound_radius_m: f32,
}

/// A hull: a union of non-overlapping closed parts (body frame, m).
#[derive(Clone, Debug, PartialEq)]
pub struct HullMesh {
    parts: Vec<HullPart>,
    volume_m3: f32,
    centroid: Vector,
}

/// The submerged part of a hull.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Submerged {
    /// Submerged volume (m³).
    pub volume_m3: f32,
    /// Centre of buoyancy, body frame (m); the hull centroid when nothing is submerged.
    pub centre_body: Vector,
}

/// A plane in the body frame: points `p` with `normal · (p − point) = 0`; `normal` points
/// out of the water (up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub point: Vector,
    pub normal: Vector,
}

impl Plane {
    /// Signed height of `p` above the plane (m).
    #[inline]
    pub fn height(&self, p: Vector) -> f32 {
        self.normal.dot(p - self.point)
    }
}

impl HullPart {
    /// A part from a closed, outward-wound triangle list. Returns `None` if the mesh encloses
    /// no positive volume (e.g. inward winding or not closed).
    pub fn new(vertices: Vec<Vector>, triangles: Vec<[u16; 3]>) -> Option<Self> {
        let origin = Vector::ZERO;
        let (mut volume, mut moment) = (0.0f32, Vector::ZERO);
        for t in &triangles {
            let [a, b, c] = t.map(|i| vertices[usize::from(i)]);
            let v = tet_volume(origin, a, b, c);
            volume += v;
            moment += v * (a + b + c) / 4.0;
        }
        if volume <= 0.0 || !volume.is_finite() {
            return None;
        }
        let centroid = moment / volume;
        let bound_radius_m = vertices
            .iter()
            .map(|v| v.distance(centroid))
            .fold(0.0, f32::max);
        Some(Self {
            vertices,
            triangles,
            volume_m3: volume,
            centroid,
            bound_centre: centroid,
            bound_radius_m,
        })
    }

    /// An axis-aligned box centred at `centre` with half extents `half` (m).
    pub fn cuboid(centre: Vector, half: Vector) -> Self {
        let vertices = (0..8)
            .map(|i| {
                let s = |bit: u32| if i & (1 << bit) != 0 { 1.0 } else { -1.0 };
                centre + Vector::new(s(0) * half.x, s(1) * half.y, s(2) * half.z)
            })
            .collect();
        let quads: [[u16; 4]; 6] = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Self::new(vertices, triangles).expect("a box with positive half extents is a valid hull")
    }

    /// A vertical cylinder (axis body z) centred at `centre`, as a prism with `segments` sides
    /// whose circumradius is enlarged so that its cross-section area equals `π r²`.
    pub fn cylinder(centre: Vector, radius_m: f32, half_height_m: f32, segments: u16) -> Self {
        let n = segments.max(3);
        let angle = std::f32::consts::TAU / f32::from(n);
        let r = radius_m * (std::f32::consts::TAU / (f32::from(n) * angle.sin())).sqrt();
        let mut vertices = Vec::with_capacity(usize::from(n) * 2);
        for z in [-half_height_m, half_height_m] {
            for i in 0..n {
                let a = angle * f32::from(i);
                vertices.push(centre + Vector::new(r * a.cos(), r * a.sin(), z));
            }
        }
        let mut triangles = Vec::with_capacity(usize::from(n) * 4 - 4);
        for i in 1..n - 1 {
            triangles.push([0, i + 1, i]);
            triangles.push([n, n + i, n + i + 1]);
        }
        for i in 0..n {
            let j = (i + 1) % n;
            triangles.push([i, j, n + j]);
            triangles.push([i, n + j, n + i]);
        }
        Self::new(vertices, triangles).expect("a cylinder with positive size is a valid hull")
    }

    /// Volume (m³).
    pub fn volume_m3(&self) -> f32 {
        self.volume_m3
    }

    /// Vertices (body frame, m), e.g. for a convex-hull collider of the same shape.
    pub fn vertices(&self) -> &[Vector] {
        &self.vertices
    }

    /// Adds the part of this mesh below `plane` to `(volume, moment)`.
    fn accumulate_below(&self, plane: &Plane, heights: &mut Vec<f32>, acc: &mut (f32, Vector)) {
        let d = plane.height(self.bound_centre);
        if d <= -self.bound_radius_m {
            acc.0 += self.volume_m3;
            acc.1 += self.volume_m3 * self.centroid;
            return;
        }
        if d >= self.bound_radius_m {
            return;
        }
        heights.clear();
        heights.extend(self.vertices.iter().map(|&v| plane.height(v)));
        let apex = plane.point;
        let (mut volume6, mut moment24) = (0.0f32, Vector::ZERO);
        let mut tet = |a: Vector, b: Vector, c: Vector| {
            let v6 = (a - apex).dot((b - apex).cross(c - apex));
            volume6 += v6;
            moment24 += v6 * (apex + a + b + c);
        };
        for &[i, j, k] in &self.triangles {
            let (i, j, k) = (usize::from(i), usize::from(j), usize::from(k));
            let (hi, hj, hk) = (heights[i], heights[j], heights[k]);
            let (pi, pj, pk) = (self.vertices[i], self.vertices[j], self.vertices[k]);
            let below = u8::from(hi < 0.0) | u8::from(hj < 0.0) << 1 | u8::from(hk < 0.0) << 2;
            let cut = |p: Vector, hp: f32, q: Vector, hq: f32| p + (q - p) * (hp / (hp - hq));
            // The lone vertex (alone on its side of the plane) first, winding kept.
            let (a, ha, b, hb, c, hc, lone_below) = match below {
                0 => continue,
                0b111 => {
                    tet(pi, pj, pk);
                    continue;
                }
                0b001 => (pi, hi, pj, hj, pk, hk, true),
                0b010 => (pj, hj, pk, hk, pi, hi, true),
                0b100 => (pk, hk, pi, hi, pj, hj, true),
                0b110 => (pi, hi, pj, hj, pk, hk, false),
                0b101 => (pj, hj, pk, hk, pi, hi, false),
                _ => (pk, hk, pi, hi, pj, hj, false),
            };
            let (ab, ac) = (cut(a, ha, b, hb), cut(a, ha, c, hc));
            if lone_below {
                tet(a, ab, ac);
            } else {
                tet(ab, b, c);
                tet(ab, c, ac);
            }
        }
        acc.0 += volume6 / 6.0;
        acc.1 += moment24 / 24.0;
    }
}

impl HullMesh {
    /// A hull made of `parts`, which must not overlap.
    pub fn new(parts: Vec<HullPart>) -> Self {
        let volume_m3 = parts.iter().map(|p| p.volume_m3).sum();
        let moment = parts
            .iter()
            .fold(Vector::ZERO, |m, p| m + p.volume_m3 * p.centroid);
        let centroid = if volume_m3 > 0.0 {
            moment / volume_m3
        } else {
            Vector::ZERO
        };
        Self {
            parts,
            volume_m3,
            centroid,
        }
    }

    /// Total volume (m³).
    pub fn volume_m3(&self) -> f32 {
        self.volume_m3
    }

    /// Centroid of the whole hull, body frame (m).
    pub fn centroid(&self) -> Vector {
        self.centroid
    }

    /// Radius of a sphere about the body origin containing the whole hull (m).
    pub fn bounding_radius_m(&self) -> f32 {
        self.parts
            .iter()
            .map(|p| p.bound_centre.length() + p.bound_radius_m)
            .fold(0.0, f32::max)
    }

    /// The part of the hull below `plane` (body frame). `scratch` is reused between calls
    /// to avoid allocation.
    pub fn submerged(&self, plane: &Plane, scratch: &mut Vec<f32>) -> Submerged {
        let mut acc = (0.0f32, Vector::ZERO);
        for part in &self.parts {
            part.accumulate_below(plane, scratch, &mut acc);
        }
        if acc.0 <= 0.0 {
            return Submerged {
                volume_m3: 0.0,
                centre_body: self.centroid,
            };
        }
        Submerged {
            volume_m3: acc.0.min(self.volume_m3),
            centre_body: acc.1 / acc.0,
        }
    }
}

/// Signed volume of the tetrahedron `(o, a, b, c)`.
#[inline]
fn tet_volume(o: Vector, a: Vector, b: Vector, c: Vector) -> f32 {
    (a - o).dot((b - o).cross(c - o)) / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_at(z: f32, normal: Vector) -> Plane {
        Plane {
            point: Vector::new(0.0, 0.0, z),
            normal: normal.normalize(),
        }
    }

    #[test]
    fn box_cut_by_horizontal_plane() {
        let hull = HullMesh::new(vec![HullPart::cuboid(
            Vector::ZERO,
            Vector::new(0.5, 0.4, 0.2),
        )]);
        assert!((hull.volume_m3() - 0.32).abs() < 1e-6);
        let s = hull.submerged(&plane_at(0.05, Vector::Z), &mut Vec::new());
        assert!((s.volume_m3 - 1.0 * 0.8 * 0.25).abs() < 1e-6, "{s:?}");
        assert!((s.centre_body.z - (-0.2 + 0.125)).abs() < 1e-6);
        assert!(s.centre_body.x.abs() < 1e-6 && s.centre_body.y.abs() < 1e-6);
        let none = hull.submerged(&plane_at(-0.3, Vector::Z), &mut Vec::new());
        assert_eq!(none.volume_m3, 0.0);
        let all = hull.submerged(&plane_at(0.3, Vector::Z), &mut Vec::new());
        assert!((all.volume_m3 - 0.32).abs() < 1e-6);
    }

    #[test]
    fn tilted_plane_through_centre_halves_the_box_and_shifts_buoyancy() {
        let hull = HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::splat(0.5))]);
        let s = hull.submerged(&plane_at(0.0, Vector::new(0.3, 0.0, 1.0)), &mut Vec::new());
        assert!((s.volume_m3 - 0.5).abs() < 1e-5);
        // The plane rises towards −x, so more of the −x side is under water.
        assert!(s.centre_body.x < -0.01);
    }

    #[test]
    fn cylinder_volume_is_exact() {
        let c = HullPart::cylinder(Vector::ZERO, 0.055, 0.225, 12);
        let exact = std::f32::consts::PI * 0.055 * 0.055 * 0.45;
        assert!((c.volume_m3() - exact).abs() / exact < 1e-4);
    }
}
