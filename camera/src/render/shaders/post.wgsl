// Post pass (one full-screen triangle): motion blur, tube droplets and splash blobs, sun
// glare (veil, tube haze, bloom), vignetting, exposure with saturation, shot and read noise,
// gamma; writes RGBA8 packed in one u32 per pixel (IR: grey in all channels).

struct Post {
    // fx, fy, cx, cy (px).
    intrinsics: vec4<f32>,
    // width, height, hashed noise seed, unused.
    size: vec4<u32>,
    // exposure gain, full-well (e⁻), read noise (e⁻), unused.
    sensor: vec4<f32>,
    // veil strength, tube-haze strength, bloom strength, vignetting.
    glare: vec4<f32>,
    // motion blur vector (px), blur taps, fog extinction coefficient (1/m).
    blur: vec4<f32>,
    // sun direction in the optical frame (xyz); w: sun visibility (0 at night / overcast).
    sun_cam: vec4<f32>,
    // Droplets and splash blobs: centre x, y (px), radius (px), kind (0 droplet, 1 splash).
    droplets: array<vec4<f32>, 48>,
    // Per 32 × 32 px cell (20 × 15, row-major, two cells per entry): bit i of the cell's
    // two words set where droplet i may cover part of the cell.
    drop_cells: array<vec4<u32>, 150>,
}

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> light: Lighting;
@group(0) @binding(2) var<uniform> post: Post;
// The scene's reversed, infinite-far depth: NEAR_M / optical z (0 for the sky).
@group(0) @binding(3) var depth: texture_depth_2d;

// The near plane of that depth (m; kinect.rs `NEAR_M`, set by the renderer).
override NEAR_M: f32;

// The ray through pixel position p (px) in the optical frame, with optical z = 1.
fn optical_ray_unnormalised(p: vec2<f32>) -> vec3<f32> {
    let k = post.intrinsics;
    return vec3<f32>((p.x - k.z) / k.x, (p.y - k.w) / k.y, 1.0);
}

fn optical_ray(p: vec2<f32>) -> vec3<f32> {
    return normalize(optical_ray_unnormalised(p));
}

fn clamp_px(p: vec2<f32>) -> vec2<i32> {
    let max_p = vec2<i32>(i32(post.size.x) - 1, i32(post.size.y) - 1);
    return clamp(vec2<i32>(floor(p)), vec2<i32>(0), max_p);
}

// Scene radiance at pixel position p (px), seen through the fog in the air: attenuated by
// exp(−σ·d) over the distance d to what the pixel shows, plus the horizon sky's light (IR:
// the IR sky) scattered in. σ = 0 gives the radiance exactly (the sky's d is finite there).
fn radiance(p: vec2<f32>) -> vec3<f32> {
    let px = clamp_px(p);
    let rad = textureLoad(hdr, px, 0).rgb;
    let z = NEAR_M / max(textureLoad(depth, px, 0), 1e-9);
    let d = z * length(optical_ray_unnormalised(vec2<f32>(px) + 0.5));
    let t = exp(-post.blur.w * d);
    let airlight = select(light.sky_horizon.rgb, vec3<f32>(light.sky_zenith.w), IR_SENSOR);
    return rad * t + airlight * (1.0 - t);
}

// Approximately standard normal: the Irwin–Hall sum of the four bytes of one hash
// (cheap on CPU rasterisers).
fn gauss(idx: u32, stream: u32) -> f32 {
    let h = hash_u32(idx * 3u + stream ^ post.size.z);
    let sum = f32((h & 255u) + ((h >> 8u) & 255u) + ((h >> 16u) & 255u) + (h >> 24u));
    return (sum / 255.0 - 2.0) * 1.7320508;
}

@vertex
fn vs_post(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return vec4<f32>(xy, 0.0, 1.0);
}

// One channel's digital number 0..1 from its radiance: exposure, shot and read noise in
// electrons (one Gaussian of their summed variance, noise stream `ch`), saturation at full
// well, gamma 2.
fn sense(radiance: f32, idx: u32, ch: u32) -> f32 {
    let full_well = post.sensor.y;
    let e = max(radiance * post.sensor.x * full_well, 0.0);
    let noisy = e + sqrt(e + post.sensor.z * post.sensor.z) * gauss(idx, ch);
    return sqrt(clamp(noisy / full_well, 0.0, 1.0));
}

// The sensor pixel at the fragment, packed RGBA8 (IR: grey in all channels). Branch-free
// where it can be: a CPU rasteriser runs both sides of every branch.
@fragment
fn fs_post(@builtin(position) frag: vec4<f32>) -> @location(0) u32 {
    let gid = vec2<u32>(frag.xy);
    let p = vec2<f32>(gid.xy) + 0.5;
    let ir = IR_SENSOR;
    // Sun glare: veil around the sun direction (in or out of view) and haze in the tube.
    let ray = optical_ray(p);
    // 1 − cos θ ≈ θ²/2 for the angle θ to the sun; the veil falls off as θ⁻².
    let one_minus_cos = 1.0 - dot(ray, post.sun_cam.xyz);
    let sun_vis = post.sun_cam.w;
    let front = max(post.sun_cam.z, 0.0);
    var veil = sun_vis * (post.glare.x * 0.0055 / (one_minus_cos + 0.0002) + post.glare.y * front * front * front);
    // Water on the tube: droplets act as small inverted lenses, splash blobs blur and
    // scatter light. The loop only finds the covering drop (the last one, among those the
    // pixel's cell lists).
    var offset = vec2<f32>(0.0);
    var gain = 1.0;
    var haze = 0.0;
    var boost = 1.0;
    let cell = (gid.y / 32u) * 20u + gid.x / 32u;
    let words = post.drop_cells[cell / 2u];
    var bits = select(words.xy, words.zw, (cell & 1u) == 1u);
    loop {
        var i: u32;
        if bits.x != 0u {
            i = firstTrailingBit(bits.x);
            bits.x &= bits.x - 1u;
        } else if bits.y != 0u {
            i = 32u + firstTrailingBit(bits.y);
            bits.y &= bits.y - 1u;
        } else {
            break;
        }
        let d = post.droplets[i];
        let off = (p - d.xy) / d.z;
        let r2 = dot(off, off);
        if r2 < 1.0 {
            if d.w < 0.5 {
                offset = -1.6 * off * d.z;
                gain = 0.9 - 0.5 * smoothstep(0.5, 1.0, r2);
                haze = 0.0;
                boost = 2.0;
            } else {
                let a = (1.0 - r2) * 0.85;
                offset = -0.3 * off * d.z;
                gain = 1.0 + 0.1 * a;
                haze = a;
                boost = 1.0 + 2.0 * a;
            }
        }
    }
    veil *= boost;
    // Motion blur over `taps` samples along the blur vector; one sample through a drop.
    let taps = select(max(u32(post.blur.z), 1u), 1u, boost > 1.0);
    var col = vec3<f32>(0.0);
    for (var i = 0u; i < taps; i++) {
        let f = select(0.0, f32(i) / f32(taps - 1u) - 0.5, taps > 1u);
        col += radiance(p + offset + post.blur.xy * f);
    }
    col = col / f32(taps) * gain + haze * 0.3 * light.sky_horizon.rgb;
    // Bloom from very bright neighbours (glints), weighted by the glare strength below.
    // Unconditional on purpose: the texture loads inside an `if` made lavapipe (Mesa 22.3)
    // leak ≈ 1.4 MB per frame, for no gain (a CPU rasteriser runs both sides anyway).
    let bright = vec3<f32>(1.5);
    var bloom = max(radiance(p + vec2<f32>(6.0, 6.0)) - bright, vec3<f32>(0.0));
    bloom += max(radiance(p + vec2<f32>(-6.0, 6.0)) - bright, vec3<f32>(0.0));
    bloom += max(radiance(p + vec2<f32>(6.0, -6.0)) - bright, vec3<f32>(0.0));
    bloom += max(radiance(p + vec2<f32>(-6.0, -6.0)) - bright, vec3<f32>(0.0));
    let sun_tint = select(light.sun_irr.rgb / max(light.sun_irr.g, 1e-4), vec3<f32>(1.0), ir);
    col += veil * sun_tint + bloom * post.glare.z * 0.06;
    // Vignetting.
    let c = (p - post.intrinsics.zw) / post.intrinsics.zw;
    col *= 1.0 - post.glare.w * 0.5 * dot(c, c) * 0.5;
    // Sensor; IR repeats its one channel.
    let idx = gid.y * post.size.x + gid.x;
    let dn = vec3<f32>(
        sense(col.x, idx, 0u),
        sense(select(col.y, col.x, ir), idx, select(1u, 0u, ir)),
        sense(select(col.z, col.x, ir), idx, select(2u, 0u, ir)),
    );
    let q = vec3<u32>(round(dn * 255.0));
    return q.x | (q.y << 8u) | (q.z << 16u) | (255u << 24u);
}
