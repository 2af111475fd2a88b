//! The Kinect v1 model: resolution, RGB and IR fields of view, the sideways mount on the
//! pan mechanism, the pinhole projection shared by the GPU and the labels.
//!
//! Field of view used (Kinect v1 figures, along the sensor's 640 × 480 axes):
//! RGB 62.0° × 48.6°, IR 58.5° × 45.6°. The Kinect is mounted **sideways**: the sensor's
//! 640-pixel x axis points *up* in the scene, its 480-pixel y axis points *right*. Frames
//! are rendered raw, as the sensor delivers them; [`raw_to_upright`] maps a raw pixel to
//! the upright 480 × 640 view (the raw image turned 90° counter-clockwise).
//!
//! Optical frame: x right, y down (raw image axes), z forward along the optical axis (m).
//! Pixel `(u, v)` covers `[u, u + 1) × [v, v + 1)`; the principal point is the image centre.

use lagoon_engine::rapier3d::glamx::glam::{Mat3, Mat4, Vec3, Vec4};
use lagoon_vessels::geometry;
use serde::{Deserialize, Serialize};

use super::snapshot::{Pose, WorldSnapshot};

/// Sensor width (px).
pub const WIDTH: u32 = 640;
/// Sensor height (px).
pub const HEIGHT: u32 = 480;
/// Near clipping distance of the rendered frustum (m).
pub const NEAR_M: f32 = 0.02;

/// Which of the two Kinect cameras.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Sensor {
    /// The colour camera.
    Rgb,
    /// The infrared camera, with the Kinect's active IR projector.
    Ir,
}

impl Sensor {
    /// Lower-case name used in file names and labels.
    pub fn name(self) -> &'static str {
        match self {
            Sensor::Rgb => "rgb",
            Sensor::Ir => "ir",
        }
    }
}

/// Pinhole intrinsics of a raw (sideways) frame, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Focal length along x (px).
    pub fx: f32,
    /// Focal length along y (px).
    pub fy: f32,
    /// Principal point x (px, from the left edge).
    pub cx: f32,
    /// Principal point y (px, from the top edge).
    pub cy: f32,
}

impl Intrinsics {
    /// Intrinsics of a `width × height` image with the given full fields of view (degrees).
    pub fn from_fov(width: u32, height: u32, fov_x_deg: f32, fov_y_deg: f32) -> Self {
        let (w, h) = (width as f32, height as f32);
        Self {
            width,
            height,
            fx: w / 2.0 / (fov_x_deg.to_radians() / 2.0).tan(),
            fy: h / 2.0 / (fov_y_deg.to_radians() / 2.0).tan(),
            cx: w / 2.0,
            cy: h / 2.0,
        }
    }

    /// Projects an optical-frame point (m) to pixel coordinates; `None` behind the camera.
    pub fn project(&self, p_cam: Vec3) -> Option<[f32; 2]> {
        (p_cam.z > 1e-6).then(|| {
            [
                self.cx + self.fx * p_cam.x / p_cam.z,
                self.cy + self.fy * p_cam.y / p_cam.z,
            ]
        })
    }

    /// The clip-from-optical matrix of this pinhole with reversed, infinite-far depth
    /// (depth 1 at [`NEAR_M`], 0 at infinity), so that GPU rasterisation matches [`Self::project`].
    pub fn clip_from_optical(&self) -> Mat4 {
        let (w, h) = (self.width as f32, self.height as f32);
        Mat4::from_cols(
            Vec4::new(2.0 * self.fx / w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, -2.0 * self.fy / h, 0.0, 0.0),
            Vec4::new(2.0 * self.cx / w - 1.0, 1.0 - 2.0 * self.cy / h, 0.0, 1.0),
            Vec4::new(0.0, 0.0, NEAR_M, 0.0),
        )
    }
}

/// The Kinect v1: fields of view and the IR camera's offset. The mount (height, radial
/// offset, tilt over the pan axis) is the aPad's, from [`lagoon_vessels::geometry`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KinectModel {
    /// RGB full field of view along the sensor x and y axes (degrees).
    pub rgb_fov_deg: [f32; 2],
    /// IR full field of view along the sensor x and y axes (degrees).
    pub ir_fov_deg: [f32; 2],
    /// Offset of the IR camera from the RGB camera along the sensor's x axis (m); the
    /// Kinect v1's baseline is ≈ 25 mm.
    pub ir_offset_m: f32,
}

impl Default for KinectModel {
    fn default() -> Self {
        Self {
            rgb_fov_deg: [62.0, 48.6],
            ir_fov_deg: [58.5, 45.6],
            ir_offset_m: 0.025,
        }
    }
}

/// A camera placed in the world for one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// Optical centre (m, world).
    pub position_m: [f32; 3],
    /// Columns: the optical x, y, z axes expressed in the world frame.
    pub world_from_optical: [[f32; 3]; 3],
}

impl CameraPose {
    /// The rotation as a matrix.
    pub fn rotation(&self) -> Mat3 {
        Mat3::from_cols_array_2d(&self.world_from_optical)
    }

    /// A world point (m) expressed in the optical frame.
    pub fn optical_from_world(&self, p_world: Vec3) -> Vec3 {
        self.rotation().transpose() * (p_world - Vec3::from_array(self.position_m))
    }

    /// View matrix `optical_from_world`.
    pub fn view(&self) -> Mat4 {
        let r = self.rotation().transpose();
        Mat4::from_mat3(r) * Mat4::from_translation(-Vec3::from_array(self.position_m))
    }
}

impl KinectModel {
    /// Intrinsics of `sensor` at 640 × 480.
    pub fn intrinsics(&self, sensor: Sensor) -> Intrinsics {
        let [fx, fy] = match sensor {
            Sensor::Rgb => self.rgb_fov_deg,
            Sensor::Ir => self.ir_fov_deg,
        };
        Intrinsics::from_fov(WIDTH, HEIGHT, fx, fy)
    }

    /// Pose of `sensor` for the snapshot's camera aPad and pan angle.
    pub fn camera_pose(&self, snapshot: &WorldSnapshot, sensor: Sensor) -> CameraPose {
        let apad = &snapshot.apads[snapshot.camera.apad].world_from_body;
        self.camera_pose_on(apad, snapshot.camera.pan_rad, sensor)
    }

    /// Pose of `sensor` on an aPad at `world_from_apad` with the pan at `pan_rad`.
    pub fn camera_pose_on(
        &self,
        world_from_apad: &Pose,
        pan_rad: f32,
        sensor: Sensor,
    ) -> CameraPose {
        let forward = geometry::kinect_forward_body(pan_rad);
        let (sp, cp) = pan_rad.sin_cos();
        let right = Vec3::new(sp, -cp, 0.0);
        let up = right.cross(forward);
        // Sideways: optical x = scene up, optical y = scene right.
        let q = world_from_apad.rotation();
        let (x, y, z) = (q * up, q * right, q * forward);
        let mut position = world_from_apad.transform_point(geometry::kinect_position_body(pan_rad));
        if sensor == Sensor::Ir {
            position += self.ir_offset_m * x;
        }
        CameraPose {
            position_m: position.to_array(),
            world_from_optical: [x.to_array(), y.to_array(), z.to_array()],
        }
    }
}

/// Maps a raw (sideways) pixel position to the upright view (480 wide, 640 high):
/// scene-up is the raw +x axis, so upright `(x, y) = (v, width − u)`.
pub fn raw_to_upright(raw_px: [f32; 2], intrinsics: &Intrinsics) -> [f32; 2] {
    [raw_px[1], intrinsics.width as f32 - raw_px[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gpu_projection_matches_the_pinhole() {
        let k = KinectModel::default().intrinsics(Sensor::Rgb);
        let p = Vec3::new(0.3, -0.2, 2.5);
        let [u, v] = k.project(p).unwrap();
        let clip = k.clip_from_optical() * p.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        assert!(((ndc.x + 1.0) / 2.0 * 640.0 - u).abs() < 1e-3);
        assert!(((1.0 - ndc.y) / 2.0 * 480.0 - v).abs() < 1e-3);
        assert!((ndc.z - NEAR_M / 2.5).abs() < 1e-6);
        assert!((k.fx - 532.6).abs() < 0.2, "fx {}", k.fx);
    }

    #[test]
    fn sideways_mount_puts_scene_up_along_raw_x() {
        let model = KinectModel::default();
        let pose = model.camera_pose_on(
            &Pose::from_position_rpy([0.0; 3], 0.0, 0.0, 0.0),
            0.0,
            Sensor::Rgb,
        );
        let r = pose.rotation();
        assert!(
            r.x_axis.z > 0.8,
            "optical x should point up: {:?}",
            r.x_axis
        );
        assert!(
            r.y_axis.y < -0.99,
            "optical y should point right (−y body): {:?}",
            r.y_axis
        );
        assert!(
            r.z_axis.x > 0.8 && r.z_axis.z < 0.0,
            "looks forward and down: {:?}",
            r.z_axis
        );
    }
}
