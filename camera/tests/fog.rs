//! Fog in the air (`Environment::fog_per_m`): what a pixel shows fades towards the horizon
//! sky's light with its distance, exp(−σ·d); the sky itself becomes that light.

use lagoon_camera::render::meshes::object_id;
use lagoon_camera::render::scenes::FixedScene;
use lagoon_camera::render::{Frame, KinectModel, Renderer};

fn render(renderer: &mut Renderer, fog_per_m: f32) -> Frame {
    let scene = FixedScene::Calm;
    let mut snapshot = scene.snapshot();
    snapshot.environment.fog_per_m = fog_per_m;
    renderer
        .render(&snapshot, scene.sensor(), 42, true)
        .expect("render")
}

/// The first channel of every pixel with id `id` (the same noise seed in every frame).
fn channel(frame: &Frame, ids: &[u32], id: u32) -> Vec<f32> {
    let step = frame.pixels.len() / ids.len();
    ids.iter()
        .enumerate()
        .filter(|(_, i)| **i == id)
        .map(|(p, _)| f32::from(frame.pixels[p * step]))
        .collect()
}

#[test]
fn fog_fades_far_things_more_than_near_ones() {
    let mut renderer = Renderer::new(KinectModel::default()).expect("renderer");
    let clear = render(&mut renderer, 0.0);
    let ids = clear
        .ground_truth
        .as_ref()
        .expect("id passes")
        .scene
        .clone();
    assert_eq!(clear.pixels, render(&mut renderer, 0.0).pixels);
    let thick = render(&mut renderer, 1.0);
    let fog = render(&mut renderer, 0.15);

    // In fog of 3.9 m visibility the sky (infinitely far) and the aMussel 9 m away
    // (exp(−9) of its light left) both show the airlight alone.
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let airlight = mean(&channel(&thick, &ids, object_id::SKY));
    let far_body = object_id::MUSSEL_BODY + 2;
    let (far_clear, far_thick) = (
        mean(&channel(&clear, &ids, far_body)),
        mean(&channel(&thick, &ids, far_body)),
    );
    assert!(
        (far_clear - airlight).abs() > 20.0 && (far_thick - airlight).abs() < 3.0,
        "airlight {airlight:.1}; the far aMussel {far_clear:.1} clear, {far_thick:.1} in fog"
    );

    // Each aMussel body moves towards the airlight by 1 − exp(−σ·d) of the way in radiance
    // (the sensor's digital number is √radiance up to noise: compare squares), d its
    // distance from the camera.
    let sigma = 0.15;
    let snapshot = FixedScene::Calm.snapshot();
    let faded = |i: usize| {
        let id = object_id::MUSSEL_BODY + i as u32;
        let (c, f) = (channel(&clear, &ids, id), channel(&fog, &ids, id));
        let moved: Vec<f32> = c
            .iter()
            .zip(&f)
            .filter(|(c, _)| (airlight - **c).abs() > 20.0)
            .map(|(c, f)| (f * f - c * c) / (airlight * airlight - c * c))
            .collect();
        assert!(moved.len() > 20, "aMussel {i}: {} pixels", moved.len());
        let body = snapshot.mussels[i].world_from_body.position_m;
        let cam = fog.camera.position_m;
        let d = (0..3)
            .map(|k| (body[k] - cam[k]).powi(2))
            .sum::<f32>()
            .sqrt();
        (
            moved.iter().sum::<f32>() / moved.len() as f32,
            1.0 - (-sigma * d).exp(),
            d,
        )
    };
    for i in [0, 2] {
        let (moved, expected, d) = faded(i);
        eprintln!("aMussel {i} at {d:.2} m: faded {moved:.3}, 1 − exp(−σd) = {expected:.3}");
        assert!(
            (moved - expected).abs() < 0.08,
            "aMussel {i} at {d:.2} m: faded {moved:.3}, expected {expected:.3}"
        );
    }
}
