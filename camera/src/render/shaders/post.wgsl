// Post pass (compute): sky where nothing was drawn, motion blur, tube droplets and splash
// blobs, sun glare (veil, tube haze, bloom), vignetting, exposure with saturation, shot and
// read noise, gamma; packs RGBA8 (IR: grey in all channels) into a buffer for readback.

struct Post {
    // Columns of world_from_optical (xyz).
    rot_x: vec4<f32>,
    rot_y: vec4<f32>,
    rot_z: vec4<f32>,
    // fx, fy, cx, cy (px).
    intrinsics: vec4<f32>,
    // width, height, noise seed, droplet count.
    size: vec4<u32>,
    // exposure gain, full-well (e⁻), read noise (e⁻), 1/gamma.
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
@group(0) @binding(1) var ids: texture_2d<u32>;
@group(0) @binding(2) var<uniform> light: Lighting;
@group(0) @binding(3) var<uniform> post: Post;
@group(0) @binding(4) var<storage, read_write> out_pixels: array<u32>;

fn optical_ray(p: vec2<f32>) -> vec3<f32> {
    let k = post.intrinsics;
    return normalize(vec3<f32>((p.x - k.z) / k.x, (p.y - k.w) / k.y, 1.0));
}

fn clamp_px(p: vec2<f32>) -> vec2<i32> {
    let max_p = vec2<i32>(i32(post.size.x) - 1, i32(post.size.y) - 1);
    return clamp(vec2<i32>(floor(p)), vec2<i32>(0), max_p);
}

// Scene radiance at pixel position p (px): the scene pass, or the sky where it drew nothing.
fn radiance(p: vec2<f32>) -> vec3<f32> {
    let q = clamp_px(p);
    if textureLoad(ids, q, 0).x == 0u {
        let r = optical_ray(vec2<f32>(q) + 0.5);
        let world = post.rot_x.xyz * r.x + post.rot_y.xyz * r.y + post.rot_z.xyz * r.z;
        return sky_radiance(world, light);
    }
    return textureLoad(hdr, q, 0).rgb;
}

fn gauss(idx: u32, stream: u32) -> f32 {
    let h1 = hash_u32(idx * 4u + stream ^ hash_u32(post.size.z + stream * 0x9e3779b9u));
    let h2 = hash_u32(h1 ^ 0x85ebca6bu);
    let u1 = max(f32(h1) / 4294967296.0, 1e-7);
    let u2 = f32(h2) / 4294967296.0;
    return sqrt(-2.0 * log(u1)) * cos(6.2831853 * u2);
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
    let theta = acos(clamp(dot(ray, post.sun_cam.xyz), -1.0, 1.0));
    let sun_vis = post.sun_cam.w;
    let facing = pow(max(post.sun_cam.z, 0.0), 3.0);
    var veil = sun_vis * (post.glare.x * 0.02 / pow(theta + 0.01, 1.5) + post.glare.y * facing);
    // Water on the tube: droplets act as small inverted lenses; splash blobs scatter light.
    for (var i = 0u; i < post.size.w; i++) {
        let d = post.droplets[i];
        let off = (p - d.xy) / d.z;
        let r2 = dot(off, off);
        if r2 < 1.0 {
            if d.w < 0.5 {
                let lens = radiance(d.xy - off * d.z * 0.6);
                col = lens * (0.9 - 0.5 * smoothstep(0.5, 1.0, r2));
                veil *= 2.0;
            } else {
                let a = (1.0 - r2) * 0.85;
                var haze = vec3<f32>(0.0);
                for (var k = 0u; k < 4u; k++) {
                    let ang = f32(k) * 1.5707964 + 0.4;
                    haze += radiance(d.xy + vec2<f32>(cos(ang), sin(ang)) * d.z * 0.5);
                }
                col = mix(col, haze * 0.25 * 1.1 + light.sky_horizon.rgb * 0.3, a);
                veil *= 1.0 + 2.0 * a;
            }
        }
    }
    // Bloom from very bright neighbours (glints).
    var bloom = vec3<f32>(0.0);
    if post.glare.z > 0.0 {
        for (var k = 0u; k < 8u; k++) {
            let ang = f32(k) * 0.7853982;
            let dir = vec2<f32>(cos(ang), sin(ang));
            bloom += max(textureLoad(hdr, clamp_px(p + dir * 5.0), 0).rgb - 1.5, vec3<f32>(0.0));
            bloom += 0.5 * max(textureLoad(hdr, clamp_px(p + dir * 14.0), 0).rgb - 1.5, vec3<f32>(0.0));
        }
    }
    let sun_tint = select(light.sun_irr.rgb / max(light.sun_irr.g, 1e-4), vec3<f32>(1.0), light.mode.x == 1u);
    col += veil * sun_tint + bloom * post.glare.z * 0.02;
    // Vignetting.
    let c = (p - post.intrinsics.zw) / post.intrinsics.zw;
    col *= 1.0 - post.glare.w * 0.5 * dot(c, c) * 0.5;
    // Sensor: exposure, shot and read noise in electrons, saturation at full well.
    let idx = gid.y * post.size.x + gid.x;
    let full_well = post.sensor.y;
    var dn = vec3<f32>(0.0);
    let channels = select(3u, 1u, light.mode.x == 1u);
    for (var ch = 0u; ch < channels; ch++) {
        let e = max(col[ch] * post.sensor.x * full_well, 0.0);
        let noisy = e + sqrt(e) * gauss(idx, ch) + post.sensor.z * gauss(idx, ch + 3u);
        dn[ch] = pow(clamp(noisy / full_well, 0.0, 1.0), post.sensor.w);
    }
    if channels == 1u {
        dn = vec3<f32>(dn.x);
    }
    let q = vec3<u32>(round(dn * 255.0));
    out_pixels[idx] = q.x | (q.y << 8u) | (q.z << 16u) | (255u << 24u);
}
