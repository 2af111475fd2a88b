// Shared by scene.wgsl and post.wgsl: sensor constant, lighting uniform, sky model, hashing.

// The sensor, fixed when a pipeline is created (true for the IR camera's pipelines): a CPU
// rasteriser executes both sides of a branch on a uniform, but drops a constant's dead side.
override IR_SENSOR: bool = false;

struct Lighting {
    // xyz: unit vector towards the sun (world); w: sun-disc radiance.
    sun_dir: vec4<f32>,
    // rgb: direct sun irradiance after clouds; w: the same in the IR band.
    sun_irr: vec4<f32>,
    // rgb: sky radiance at the zenith; w: IR sky radiance.
    sky_zenith: vec4<f32>,
    // rgb: sky radiance at the horizon; w: cloud cover 0..1.
    sky_horizon: vec4<f32>,
    // rgb: upwelling radiance of the water body; w: attenuation coefficient (1/m).
    water: vec4<f32>,
    // xyz: IR projector position (world, m); w: projector radiant intensity (0 in RGB).
    projector: vec4<f32>,
    // x: 0 = RGB, 1 = IR (the shaders use IR_SENSOR); y: cloud-pattern seed; z, w: unused.
    mode: vec4<u32>,
}

fn hash_u32(x: u32) -> u32 {
    var h = x;
    h = (h ^ 61u) ^ (h >> 16u);
    h = h * 9u;
    h = h ^ (h >> 4u);
    h = h * 0x27d4eb2du;
    h = h ^ (h >> 15u);
    return h;
}

fn hash2(p: vec2<i32>, seed: u32) -> f32 {
    let h = hash_u32(bitcast<u32>(p.x) * 73856093u ^ bitcast<u32>(p.y) * 19349663u ^ seed * 83492791u);
    return f32(h) / 4294967296.0;
}

fn value_noise(p: vec2<f32>, seed: u32) -> f32 {
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let u = f * f * (3.0 - 2.0 * f);
    let a = hash2(i, seed);
    let b = hash2(i + vec2<i32>(1, 0), seed);
    let c = hash2(i + vec2<i32>(0, 1), seed);
    let d = hash2(i + vec2<i32>(1, 1), seed);
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}

// Cloud density 0..1 along a world direction above the horizon.
fn cloud_density(dir: vec3<f32>, l: Lighting) -> f32 {
    let cover = l.sky_horizon.w;
    if cover <= 0.0 {
        return 0.0;
    }
    let p = dir.xy / max(dir.z, 0.05) * 1.5;
    let n = 0.55 * value_noise(p, l.mode.y) + 0.3 * value_noise(p * 2.7, l.mode.y + 1u)
        + 0.15 * value_noise(p * 7.1, l.mode.y + 2u);
    return smoothstep(1.0 - cover, 1.0 - cover + 0.35, n) * smoothstep(0.0, 0.15, dir.z);
}

// Sky radiance along a world direction (RGB, or IR replicated in all channels). With
// `detailed` false the cloud pattern is replaced by its mean (for reflections in the water).
fn sky_radiance(dir_in: vec3<f32>, l: Lighting, detailed: bool) -> vec3<f32> {
    let dir = normalize(vec3<f32>(dir_in.xy, max(dir_in.z, 0.0)));
    let ir = IR_SENSOR;
    let t = sqrt(clamp(dir.z, 0.0, 1.0));
    var base = mix(l.sky_horizon.rgb, l.sky_zenith.rgb, t);
    if ir {
        base = vec3<f32>(l.sky_zenith.w * (0.6 + 0.4 * (1.0 - t)));
    }
    let mu = dot(dir, l.sun_dir.xyz);
    let sun = select(l.sun_irr.rgb, vec3<f32>(l.sun_irr.w), ir);
    var clouds = 0.6 * l.sky_horizon.w * smoothstep(0.0, 0.15, dir.z);
    if detailed {
        clouds = cloud_density(dir, l);
    }
    // Clouds: grey-white, lit by the sun and the sky.
    let cloud_rgb = (base * 1.6 + sun * 0.12) * (0.8 + 0.2 * t);
    var rad = mix(base, cloud_rgb, clouds);
    // Aureole and disc, dimmed behind clouds.
    let visible = 1.0 - 0.9 * clouds;
    rad += sun * (2.5 * exp((mu - 1.0) * 800.0) + 0.25 * exp((mu - 1.0) * 25.0)) * visible;
    if mu > 0.99996 {
        rad += sun * l.sun_dir.w * visible;
    }
    return rad;
}
