//! Passive objects of a scenario: floats, buoys, debris, sunken blocks — rigid bodies that
//! only the water and contacts move.

use lagoon_camera::render::snapshot::DistractorKind;
use lagoon_engine::hydrodynamics::{HydroCoefficients, WindExposure};
use lagoon_engine::hydrostatics::{HullMesh, HullPart};
use lagoon_engine::rapier3d::math::{Pose, Rotation, Vector};
use lagoon_engine::rapier3d::prelude::*;
use lagoon_engine::{EngineError, HydroBody, World};
use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

/// Shape of an object (body frame, centred on the body origin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// A box with the given half extents (m).
    Cuboid { half_extents_m: (f32, f32, f32) },
    /// A vertical cylinder (axis body z).
    Cylinder { radius_m: f32, height_m: f32 },
}

/// A passive object in the scenario file (`Object(...)` in RON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Object")]
pub struct ObjectSpec {
    /// Name used in logs and the trajectory CSV.
    pub name: String,
    pub shape: Shape,
    /// Dry mass (kg); uniform density.
    pub mass_kg: f32,
    /// Initial position of the centre, world ENU (m).
    pub position_m: (f32, f32, f32),
    /// Initial roll, pitch, yaw (degrees, applied as yaw·pitch·roll).
    #[serde(default)]
    pub rpy_deg: (f32, f32, f32),
    /// Initial velocity, world (m/s).
    #[serde(default)]
    pub velocity_m_s: (f32, f32, f32),
    /// Hydrodynamic coefficients; default: [`HydroCoefficients::bluff_body`] of the shape's box.
    #[serde(default)]
    pub hydro: Option<HydroCoefficients>,
}

/// Segments of the cylinder hull prism used for hydrostatics: 16 for large cylinders,
/// 8 (area-preserving, ~30 triangles) for small floats where cost matters more.
fn cylinder_segments(radius_m: f32) -> u16 {
    if radius_m > 0.1 { 16 } else { 8 }
}
/// Wind drag coefficient of a bluff object.
const WIND_DRAG_COEFFICIENT: f32 = 1.0;

impl ObjectSpec {
    /// How the renderer draws it: a box over 1 m as a pontoon, a smaller one as debris, a
    /// cylinder as a red buoy, each scaled from the mesh's nominal size.
    pub fn look(&self) -> (DistractorKind, f32) {
        match self.shape {
            Shape::Cuboid {
                half_extents_m: (x, y, z),
            } => {
                let half = x.max(y).max(z);
                if half > 1.0 {
                    (DistractorKind::Pontoon, half / 2.0)
                } else {
                    (DistractorKind::Debris, half / 0.2)
                }
            }
            Shape::Cylinder { radius_m, .. } => (DistractorKind::RedBuoy, radius_m / 0.15),
        }
    }

    /// Half extents of the shape's bounding box (m).
    pub fn half_extents_m(&self) -> [f32; 3] {
        match self.shape {
            Shape::Cuboid {
                half_extents_m: (x, y, z),
            } => [x, y, z],
            Shape::Cylinder { radius_m, height_m } => [radius_m, radius_m, height_m / 2.0],
        }
    }

    /// Checks ranges; returns the field and what was expected.
    pub fn validate(&self) -> Result<(), FieldError> {
        let err = |field: &str, expected: String| Err(FieldError::new(field.to_string(), expected));
        if self
            .half_extents_m()
            .iter()
            .any(|h| !(h.is_finite() && (0.005..=50.0).contains(h)))
        {
            return err(
                "shape",
                format!("dimensions between 0.01 and 100 m, got {:?}", self.shape),
            );
        }
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return err(
                "mass_kg",
                format!("a positive mass in kg, got {}", self.mass_kg),
            );
        }
        let finite3 = |(a, b, c): (f32, f32, f32)| a.is_finite() && b.is_finite() && c.is_finite();
        if !finite3(self.position_m) {
            return err(
                "position_m",
                format!("finite coordinates, got {:?}", self.position_m),
            );
        }
        if !finite3(self.rpy_deg) {
            return err("rpy_deg", format!("finite angles, got {:?}", self.rpy_deg));
        }
        if !finite3(self.velocity_m_s) {
            return err(
                "velocity_m_s",
                format!("a finite velocity, got {:?}", self.velocity_m_s),
            );
        }
        if let Some(h) = &self.hydro {
            h.validate().map_err(|e| FieldError::new("hydro", e))?;
        }
        Ok(())
    }

    /// The hull mesh and rapier collider of the shape.
    fn hull_and_collider(&self) -> Result<(HullMesh, ColliderBuilder), EngineError> {
        Ok(match self.shape {
            Shape::Cuboid {
                half_extents_m: (x, y, z),
            } => (
                HullMesh::new(vec![HullPart::cuboid(Vector::ZERO, Vector::new(x, y, z))]),
                ColliderBuilder::cuboid(x, y, z),
            ),
            Shape::Cylinder { radius_m, height_m } => {
                let part = HullPart::cylinder(
                    Vector::ZERO,
                    radius_m,
                    height_m / 2.0,
                    cylinder_segments(radius_m),
                );
                // The collider is the same prism: polyhedral contacts give the multi-point
                // manifolds that let a cylinder stand still (and sleep) on the seabed.
                let collider = ColliderBuilder::convex_hull(part.vertices()).ok_or_else(|| {
                    EngineError::Invalid(FieldError::new(
                        "shape",
                        format!(
                            "a cylinder with a non-degenerate convex hull, got {:?}",
                            self.shape
                        ),
                    ))
                })?;
                (HullMesh::new(vec![part]), collider)
            }
        })
    }

    /// Adds the object to `world` as a hydro body.
    pub fn spawn(&self, world: &mut World) -> Result<RigidBodyHandle, EngineError> {
        let (hull, collider) = self.hull_and_collider()?;
        let half = self.half_extents_m();
        let rho = world.config().water_density_kg_m3;
        let (r, p, y) = self.rpy_deg;
        let rotation = Rotation::from_euler(
            lagoon_engine::rapier3d::glamx::EulerRot::ZYX,
            y.to_radians(),
            p.to_radians(),
            r.to_radians(),
        );
        let (px, py, pz) = self.position_m;
        let (vx, vy, vz) = self.velocity_m_s;
        let density = self.mass_kg / hull_volume(&self.shape);
        let body = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(Vector::new(px, py, pz), rotation))
            .linvel(Vector::new(vx, vy, vz));
        let hydro = HydroBody {
            hull,
            coefficients: self
                .hydro
                .unwrap_or_else(|| HydroCoefficients::bluff_body(half, rho)),
            wind: WindExposure {
                frontal_area_m2: 4.0 * half[1] * half[2],
                lateral_area_m2: 4.0 * half[0] * half[2],
                drag_coefficient: WIND_DRAG_COEFFICIENT,
            },
            potential: None,
        };
        world.add_body(body, vec![collider.density(density)], Some(hydro))
    }
}

/// Exact volume of the collider shape (m³), used to give the collider the object's mass.
fn hull_volume(shape: &Shape) -> f32 {
    match *shape {
        Shape::Cuboid {
            half_extents_m: (x, y, z),
        } => 8.0 * x * y * z,
        Shape::Cylinder { radius_m, height_m } => {
            std::f32::consts::PI * radius_m * radius_m * height_m
        }
    }
}
