// Post pass (compute): motion blur, tube droplets and splash
// blobs, sun glare (veil, tube haze, bloom), vignetting, exposure with saturation, shot and
// read noise, gamma; packs RGBA8 (IR: grey in all channels) into a buffer for readback.

struct Post {
    // fx, fy, cx, cy (px).
    intrinsics: vec4<f32>,
    // width, height, noise seed, droplet count.
    size: vec4<u32>,
    // exposure gain, full-well (e⁻), read noise (e⁻), unused.
    sensor: vec4<f32>,
    // veil strength, tube-haze strength, bloom strength, vignetting.
    glare: vec4<f32>,
    // motion blur vector (px), blur taps, unused.
    blur: vec4<f32>,
    // sun direction in the optical frame (xyz); w: sun visibility (0 at night / overcast).
    sun_cam: vec4<f32>,
    // Droplets and splash blobs: centre x, y (px), radius (px), kind (0 droplet, 1 splash).
    droplets: array<vec4<f32>, 48>,
}

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> light: Lighting;
@group(0) @binding(2) var<uniform> post: Post;
@group(0) @binding(3) var<storage, read_write> out_pixels: array<u32>;

fn optical_ray(p: vec2<f32>) -> vec3<f32> {
    let k = post.intrinsics;
    return normalize(vec3<f32>((p.x - k.z) / k.x, (p.y - k.w) / k.y, 1.0));
}

fn clamp_px(p: vec2<f32>) -> vec2<i32> {
    let max_p = vec2<i32>(i32(post.size.x) - 1, i32(post.size.y) - 1);
    return clamp(vec2<i32>(floor(p)), vec2<i32>(0), max_p);
}

// Scene radiance at pixel position p (px).
fn radiance(p: vec2<f32>) -> vec3<f32> {
    return textureLoad(hdr, clamp_px(p), 0).rgb;
}

// Approximately standard normal: the Irwin–Hall sum of the four bytes of one hash
// (cheap on CPU rasterisers).
fn gauss(idx: u32, stream: u32) -> f32 {
    let h = hash_u32(idx * 3u + stream ^ hash_u32(post.size.z));
    let sum = f32((h & 255u) + ((h >> 8u) & 255u) + ((h >> 16u) & 255u) + (h >> 24u));
    return (sum / 255.0 - 2.0) * 1.7320508;
}

@compute @workgroup_size(8, 8)
fn cs_post(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= post.size.x || gid.y >= post.size.y {
        return;
    }
    let p = vec2<f32>(gid.xy) + 0.5;
    let taps = u32(post.blur.z);
    var col = vec3<f32>(0.0);
    if taps > 1u {
        for (var i = 0u; i < taps; i++) {
            let f = f32(i) / f32(taps - 1u) - 0.5;
            col += radiance(p + post.blur.xy * f);
        }
        col /= f32(taps);
    } else {
        col = radiance(p);
    }
    // Sun glare: veil around the sun direction (in or out of view) and haze in the tube.
    let ray = optical_ray(p);
    // 1 − cos θ ≈ θ²/2 for the angle θ to the sun; the veil falls off as θ⁻².
    let one_minus_cos = 1.0 - dot(ray, post.sun_cam.xyz);
    let sun_vis = post.sun_cam.w;
    let front = max(post.sun_cam.z, 0.0);
    var veil = sun_vis * (post.glare.x * 0.0055 / (one_minus_cos + 0.0002) + post.glare.y * front * front * front);
    // Water on the tube: droplets act as small inverted lenses, splash blobs blur and
    // scatter light. The loop only finds the covering drop; one lookup follows.
    var offset = vec2<f32>(0.0);
    var gain = 1.0;
    var haze = 0.0;
    var boost = 1.0;
    for (var i = 0u; i < post.size.w; i++) {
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
    if boost > 1.0 {
        col = radiance(p + offset) * gain + haze * 0.3 * light.sky_horizon.rgb;
        veil *= boost;
    }
    // Bloom from very bright neighbours (glints).
    var bloom = vec3<f32>(0.0);
    if post.glare.z > 0.0 {
        let taps = array<vec2<f32>, 4>(vec2<f32>(6.0, 6.0), vec2<f32>(-6.0, 6.0), vec2<f32>(6.0, -6.0), vec2<f32>(-6.0, -6.0));
        for (var k = 0u; k < 4u; k++) {
            bloom += max(radiance(p + taps[k]) - 1.5, vec3<f32>(0.0));
        }
    }
    let sun_tint = select(light.sun_irr.rgb / max(light.sun_irr.g, 1e-4), vec3<f32>(1.0), light.mode.x == 1u);
    col += veil * sun_tint + bloom * post.glare.z * 0.06;
    // Vignetting.
    let c = (p - post.intrinsics.zw) / post.intrinsics.zw;
    col *= 1.0 - post.glare.w * 0.5 * dot(c, c) * 0.5;
    // Sensor: exposure, shot and read noise in electrons (one Gaussian of their summed
    // variance), saturation at full well, gamma 2.
    let idx = gid.y * post.size.x + gid.x;
    let full_well = post.sensor.y;
    var dn = vec3<f32>(0.0);
    let channels = select(3u, 1u, light.mode.x == 1u);
    for (var ch = 0u; ch < channels; ch++) {
        let e = max(col[ch] * post.sensor.x * full_well, 0.0);
        let noisy = e + sqrt(e + post.sensor.z * post.sensor.z) * gauss(idx, ch);
        dn[ch] = sqrt(clamp(noisy / full_well, 0.0, 1.0));
    }
    if channels == 1u {
        dn = vec3<f32>(dn.x);
    }
    let q = vec3<u32>(round(dn * 255.0));
    out_pixels[idx] = q.x | (q.y << 8u) | (q.z << 16u) | (255u << 24u);
}
