//! How wide a cap can be at each row of the image. The Kinect sits at a fixed height and
//! tilt on the aPad, so on flat water each upright row looks at one range, and a cap there
//! has one width. A blob or box much wider than that is something larger: a red buoy or a
//! lily pad (Ø 0.3 m, scaled 0.7–1.4) is at least 1.75 times as wide as a cap (Ø 0.12 m)
//! at the same range. Hue thresholding and the detector both drop such candidates.

use lagoon_vessels::geometry as g;

use super::detection::BoxPx;
use crate::render::Sensor;
use crate::render::kinect::{Intrinsics, KinectModel};

/// Density of the water the aPad's still-water draft is taken in (kg/m³).
const SEA_WATER_KG_M3: f32 = 1025.0;

/// The cap-width prior of one camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapSizePrior {
    /// Height of the optical centre above the plane of floating caps' tops (m).
    pub camera_height_m: f32,
    /// Tilt of the optical axis below the horizontal (rad).
    pub pitch_down_rad: f32,
    /// Cap diameter (m).
    pub cap_diameter_m: f32,
    /// Widest a candidate may be, as a multiple of a cap's width at its row.
    pub max_width_ratio: f32,
    /// The camera's raw-frame intrinsics.
    pub intrinsics: Intrinsics,
}

impl CapSizePrior {
    /// The prior of the aPad's Kinect `sensor`: the camera 0.685 m above the keel of a hull
    /// floating at its still-water draft, over caps whose tops float 0.10 m above the
    /// water; widest candidate 1.75 caps.
    pub fn kinect(sensor: Sensor) -> Self {
        let cap_top_above_water_m = g::AMUSSEL_TAPE_TOP_Z_M - g::AMUSSEL_FLOAT_WATERLINE_Z_M;
        Self {
            camera_height_m: g::KINECT_HEIGHT_M
                - g::apad_draft_m(SEA_WATER_KG_M3)
                - cap_top_above_water_m,
            pitch_down_rad: g::KINECT_PITCH_DOWN_RAD,
            cap_diameter_m: 2.0 * g::AMUSSEL_CAP_RADIUS_M,
            max_width_ratio: 1.75,
            intrinsics: KinectModel::default().intrinsics(sensor),
        }
    }

    /// A cap's width (upright px, the raw frame's y extent) on flat water at the upright
    /// row of raw column `u` (px); 0 for rows at or above the horizon.
    pub fn cap_width_px(&self, u: f32) -> f32 {
        let k = &self.intrinsics;
        // Raw +x is scene-up, so raw columns left of the principal point look lower.
        let below_axis = ((k.cx - u) / k.fx).atan();
        let depression = self.pitch_down_rad + below_axis;
        if depression <= 0.0 {
            return 0.0;
        }
        // Range along the optical axis to the caps' plane at that row.
        let depth_m = self.camera_height_m / depression.sin() * below_axis.cos();
        k.fy * self.cap_diameter_m / depth_m
    }

    /// Whether a box (raw px) is no wider than [`Self::max_width_ratio`] caps at its row.
    pub fn admits(&self, b: &BoxPx) -> bool {
        b[3] - b[1] <= self.max_width_ratio * self.cap_width_px((b[0] + b[2]) / 2.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn width_is_the_pinhole_projection_of_a_cap_on_the_optical_axis() {
        let p = CapSizePrior::kinect(Sensor::Rgb);
        let k = p.intrinsics;
        // On the axis the range is h / sin(pitch) and the depth equals the range.
        let expected = k.fy * p.cap_diameter_m * p.pitch_down_rad.sin() / p.camera_height_m;
        assert!((p.cap_width_px(k.cx) - expected).abs() < 1e-3);
        // The camera sits 0.54 m over the cap tops: 0.685 above the keel, 0.043 draft, 0.10.
        assert!(
            (p.camera_height_m - 0.542).abs() < 0.001,
            "{}",
            p.camera_height_m
        );
    }

    #[test]
    fn nearer_rows_see_wider_caps_and_the_horizon_none() {
        let p = CapSizePrior::kinect(Sensor::Rgb);
        let (near, mid, far) = (
            p.cap_width_px(40.0),
            p.cap_width_px(320.0),
            p.cap_width_px(470.0),
        );
        assert!(near > mid && mid > far && far > 0.0, "{near} {mid} {far}");
        // Raw column 320 + fx tan(pitch) is the horizon.
        let horizon = p.intrinsics.cx + p.intrinsics.fx * p.pitch_down_rad.tan();
        assert_eq!(p.cap_width_px(horizon + 1.0), 0.0);
    }

    #[test]
    fn the_training_config_holds_the_same_prior() {
        // training/train.py mines hard negatives and selects epochs with this prior.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../training/config.json");
        let config: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).expect("config")).expect("json");
        let p = &config["size_prior"];
        let close = |key: &str, v: f32| {
            let got = p[key].as_f64().expect(key) as f32;
            assert!((got - v).abs() < 1e-3, "{key}: config {got}, Rust {v}");
        };
        for (sensor, name) in [(Sensor::Rgb, "Rgb"), (Sensor::Ir, "Ir")] {
            let prior = CapSizePrior::kinect(sensor);
            close("camera_height_m", prior.camera_height_m);
            close("pitch_down_rad", prior.pitch_down_rad);
            close("cap_diameter_m", prior.cap_diameter_m);
            close("max_width_ratio", prior.max_width_ratio);
            close("principal_u_px", prior.intrinsics.cx);
            let focal = &p["focal_px"][name];
            for (i, f) in [prior.intrinsics.fx, prior.intrinsics.fy]
                .into_iter()
                .enumerate()
            {
                let got = focal[i].as_f64().expect("focal") as f32;
                assert!(
                    (got - f).abs() < 0.01,
                    "{name} focal {i}: config {got}, Rust {f}"
                );
            }
        }
    }

    #[test]
    fn admits_caps_and_rejects_a_buoy_twice_as_wide() {
        let p = CapSizePrior::kinect(Sensor::Rgb);
        let u = 320.0;
        let w = p.cap_width_px(u);
        let at = |width: f32| [u - 5.0, 240.0 - width / 2.0, u + 5.0, 240.0 + width / 2.0];
        assert!(p.admits(&at(w)));
        assert!(p.admits(&at(1.7 * w)));
        assert!(!p.admits(&at(2.0 * w)));
    }
}
