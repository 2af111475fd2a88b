//! Ground truth: pixel boxes match the analytic pinhole projection; caps under water or
//! behind a hull are reported not visible.

use lagoon_camera::render::labels::CapLabel;
use lagoon_camera::render::scenes::{floating_apad, floating_mussel};
use lagoon_camera::render::snapshot::{CameraState, Environment, WaveState, WorldSnapshot};
use lagoon_camera::render::{KinectModel, Renderer, Sensor, label_frame};
use lagoon_engine::SunSpec;
use lagoon_engine::waves::Wavefield;

fn calm_scene(mussels: &[([f32; 2], f32)], extra_apad: Option<[f32; 2]>) -> WorldSnapshot {
    let field = Wavefield::calm(5.0);
    let clock = field.at_time(0.0);
    let mut apads = vec![floating_apad(&clock, [0.0, 0.0], 0.0)];
    apads.extend(extra_apad.map(|xy| floating_apad(&clock, xy, 0.0)));
    WorldSnapshot {
        time_s: 0.0,
        camera: CameraState {
            apad: 0,
            pan_rad: 0.0,
            angular_velocity_rad_s: [0.0; 3],
        },
        apads,
        mussels: mussels
            .iter()
            .enumerate()
            .map(|(i, &(xy, sink))| floating_mussel(&clock, i as u32, xy, sink, 0.0))
            .collect(),
        waves: WaveState::of(&field, 0.0),
        sun: SunSpec {
            azimuth_deg: 150.0,
            elevation_deg: 45.0,
        },
        environment: Environment {
            vignetting: 0.0,
            ..Environment::default()
        },
        distractors: Vec::new(),
    }
}

fn labels_of(renderer: &mut Renderer, scene: &WorldSnapshot, sensor: Sensor) -> Vec<CapLabel> {
    let frame = renderer.render(scene, sensor, 1, true).expect("render");
    label_frame(scene, &frame).expect("labels").caps
}

#[test]
fn cap_boxes_match_the_pinhole_projection_within_one_pixel() {
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let scene = calm_scene(
        &[
            ([1.2, 0.25], 0.0),
            ([2.5, -0.6], 0.0),
            ([5.0, 0.9], 0.0),
            ([11.0, -1.5], 0.0),
        ],
        None,
    );
    for sensor in [Sensor::Rgb, Sensor::Ir] {
        let caps = labels_of(&mut renderer, &scene, sensor);
        assert_eq!(caps.len(), 4, "{sensor:?}: all caps in view");
        for cap in &caps {
            let bbox = cap.bbox_px.expect("visible");
            let p = cap.projected_bbox_px;
            for (got, want) in bbox.iter().zip(&p) {
                assert!(
                    (got - want).abs() <= 1.0,
                    "{sensor:?} cap {}: box {bbox:?} vs projection {p:?}",
                    cap.mussel_id
                );
            }
            assert!(cap.visible && !cap.truncated, "{cap:?}");
            assert!(cap.visible_fraction > 0.97, "unoccluded cap: {cap:?}");
        }
        assert!(caps[0].distance_m < caps[3].distance_m);
    }
}

#[test]
fn caps_under_water_or_behind_a_hull_are_not_visible() {
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    // Cap 0 floats normally, cap 1 is 0.3 m down, cap 2 hides behind a second aPad's hull.
    let scene = calm_scene(
        &[([2.0, 0.6], 0.0), ([2.5, -0.5], 0.3), ([3.8, 0.0], 0.0)],
        Some([3.0, 0.0]),
    );
    let caps = labels_of(&mut renderer, &scene, Sensor::Rgb);
    assert_eq!(caps.len(), 3);
    assert!(
        caps[0].visible && caps[0].visible_fraction > 0.97,
        "{:?}",
        caps[0]
    );
    for hidden in &caps[1..] {
        assert!(!hidden.visible, "{hidden:?}");
        assert_eq!(hidden.visible_pixels, 0, "{hidden:?}");
        assert!(
            hidden.unoccluded_pixels > 20,
            "it is in the field of view: {hidden:?}"
        );
    }
}

#[test]
fn caps_in_the_sun_glint_are_flagged_glare() {
    use lagoon_camera::render::scenes::FixedScene;
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let mut scene = FixedScene::Glare.snapshot();
    let (field, t) = FixedScene::Glare.sea();
    let clock = field.at_time(t);
    // On the sun's glitter path (the sun stands 5° left of the camera's heading) and well off it.
    let (sin_a, cos_a) = scene.sun.azimuth_deg.to_radians().sin_cos();
    scene.mussels = vec![
        floating_mussel(&clock, 0, [3.0 * cos_a, 3.0 * sin_a], 0.0, 0.0),
        floating_mussel(&clock, 1, [3.0, -0.8], 0.0, 0.0),
    ];
    let caps = labels_of(&mut renderer, &scene, Sensor::Rgb);
    assert_eq!(caps.len(), 2);
    assert!(caps[0].glare, "in the glint: {:?}", caps[0]);
    assert!(!caps[1].glare, "off the glint: {:?}", caps[1]);
    let calm = calm_scene(&[([2.0, 0.3], 0.0)], None);
    assert!(
        labels_of(&mut renderer, &calm, Sensor::Rgb)
            .iter()
            .all(|c| !c.glare)
    );
}
