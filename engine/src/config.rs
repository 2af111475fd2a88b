//! The world section of a scenario: area, water, seabed, waves, current, wind, sun.

use lagoon_fields::FieldError;
use serde::{Deserialize, Serialize};

use crate::current::CurrentSpec;
use crate::waves::WaveSpec;
use crate::wind::WindSpec;

/// The seabed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SeabedSpec {
    /// A flat bed `depth_m` below the still-water surface.
    Flat { depth_m: f32 },
    /// A bathymetry grid: CSV with columns `x_m,y_m,depth_m` (depth positive down, m),
    /// path relative to the scenario file. Outside the grid the edge depth continues.
    Bathymetry { file: String },
}

/// Where the sun is, for the renderer (and glare).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunSpec {
    /// Azimuth, degrees counter-clockwise from east.
    pub azimuth_deg: f32,
    /// Elevation above the horizon (degrees); negative at night.
    pub elevation_deg: f32,
}

impl Default for SunSpec {
    fn default() -> Self {
        Self {
            azimuth_deg: 135.0,
            elevation_deg: 45.0,
        }
    }
}

/// The physical world of a scenario (`World(...)` in RON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "World")]
pub struct WorldConfig {
    /// Operating area: a simple polygon of `(x_m, y_m)` world ENU vertices.
    pub area: Vec<(f32, f32)>,
    /// Water density (kg/m³); 1025 for sea water, ≈ 1020 in the Venice lagoon.
    #[serde(default = "default_water_density")]
    pub water_density_kg_m3: f32,
    pub seabed: SeabedSpec,
    #[serde(default)]
    pub waves: WaveSpec,
    #[serde(default)]
    pub current: CurrentSpec,
    #[serde(default)]
    pub wind: WindSpec,
    #[serde(default)]
    pub sun: SunSpec,
}

/// Shallowest seabed accepted, flat or any bathymetry node (m below still water).
pub const MIN_DEPTH_M: f32 = 0.2;
/// Deepest seabed accepted (m below still water).
pub const MAX_DEPTH_M: f32 = 200.0;
/// Largest |x| or |y| of an area vertex (m): a 10 km square around the origin, whose flat
/// seabed is ≈ 260 × 260 tiles.
pub const MAX_AREA_COORD_M: f32 = 5000.0;

fn default_water_density() -> f32 {
    1025.0
}

impl WorldConfig {
    /// Checks every range and consistency rule.
    /// Paths are relative to the world section.
    pub fn validate(&self) -> Result<(), FieldError> {
        let within = |v: f32| v.is_finite() && v.abs() <= MAX_AREA_COORD_M;
        if self.area.len() < 3 || self.area.iter().any(|&(x, y)| !within(x) || !within(y)) {
            return Err(FieldError::new(
                "area",
                format!(
                    "a polygon of at least 3 (x_m, y_m) vertices within ±{MAX_AREA_COORD_M} m \
                     of the origin"
                ),
            ));
        }
        if polygon_area(&self.area).abs() < 1.0 {
            return Err(FieldError::new("area", "a polygon enclosing at least 1 m²"));
        }
        let rho = self.water_density_kg_m3;
        if !(rho.is_finite() && (900.0..=1100.0).contains(&rho)) {
            return Err(FieldError::new(
                "water_density_kg_m3",
                format!("a water density in [900, 1100] kg/m³, got {rho}"),
            ));
        }
        if let SeabedSpec::Flat { depth_m } = self.seabed
            && !(depth_m.is_finite() && (MIN_DEPTH_M..=MAX_DEPTH_M).contains(&depth_m))
        {
            return Err(FieldError::new(
                "seabed.depth_m",
                format!("a depth in [{MIN_DEPTH_M}, {MAX_DEPTH_M}] m, got {depth_m}"),
            ));
        }
        self.waves.validate().map_err(|e| e.within("waves"))?;
        self.current.validate().map_err(|e| e.within("current"))?;
        self.wind.validate().map_err(|e| e.within("wind"))?;
        let sun = self.sun;
        if !(sun.azimuth_deg.is_finite()
            && sun.elevation_deg.is_finite()
            && sun.elevation_deg.abs() <= 90.0)
        {
            return Err(FieldError::new(
                "sun",
                "a finite azimuth and an elevation in [−90, 90] degrees",
            ));
        }
        Ok(())
    }

    /// Whether `(x, y)` (m) lies inside the area polygon (even-odd rule; points on an edge
    /// may fall either way).
    pub fn contains(&self, x: f32, y: f32) -> bool {
        let n = self.area.len();
        let mut inside = false;
        for i in 0..n {
            let ((xi, yi), (xj, yj)) = (self.area[i], self.area[(i + n - 1) % n]);
            if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
                inside = !inside;
            }
        }
        inside
    }

    /// Bounding box of the area, `(min, max)` corners (m).
    pub fn area_bounds(&self) -> ([f32; 2], [f32; 2]) {
        self.area
            .iter()
            .fold(([f32::MAX; 2], [f32::MIN; 2]), |(lo, hi), &(x, y)| {
                ([lo[0].min(x), lo[1].min(y)], [hi[0].max(x), hi[1].max(y)])
            })
    }
}

/// Signed area of a polygon (m²), positive when counter-clockwise.
fn polygon_area(points: &[(f32, f32)]) -> f32 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f32>()
        / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Calm water 3 m deep over the triangle (0, 0), (`far`, 0), (0, 10).
    fn triangle(far: f32) -> WorldConfig {
        WorldConfig {
            area: vec![(0.0, 0.0), (far, 0.0), (0.0, 10.0)],
            water_density_kg_m3: 1025.0,
            seabed: SeabedSpec::Flat { depth_m: 3.0 },
            waves: WaveSpec::Calm,
            current: CurrentSpec::default(),
            wind: WindSpec::default(),
            sun: SunSpec::default(),
        }
    }

    #[test]
    fn contains_follows_the_polygon_not_its_bounding_box() {
        let config = triangle(10.0);
        assert!(config.contains(1.0, 1.0));
        assert!(
            !config.contains(8.0, 8.0),
            "inside the box, outside the triangle"
        );
        assert!(!config.contains(1000.0, 1000.0));
        assert!(!config.contains(-1.0, 1.0));
    }

    #[test]
    fn an_area_beyond_ten_kilometres_is_refused_before_its_seabed_is_tiled() {
        assert_eq!(triangle(MAX_AREA_COORD_M).validate(), Ok(()));
        for far in [MAX_AREA_COORD_M + 1.0, 1.8e19, f32::INFINITY, f32::NAN] {
            let e = triangle(far).validate().expect_err("refused");
            assert_eq!(e.path, "area", "{far}");
            assert!(e.expected.contains("±5000 m"), "{far}: {e:?}");
        }
    }
}
