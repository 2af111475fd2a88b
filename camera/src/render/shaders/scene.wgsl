// Wave pre-pass (compute): the wavefield at every water-grid and object vertex, once per
// frame. Scene pass: opaque objects, then the water surface blended over them, then the sky
// where nothing was drawn; writes HDR radiance (location 0) and object ids (location 1).
// Reversed depth (1 near, 0 far).

struct Camera {
    view_proj: mat4x4<f32>,
    // xyz: optical centre (world, m); w: heading azimuth of the optical axis (rad, CCW from east).
    position: vec4<f32>,
    // Columns of world_from_optical (xyz).
    rot_x: vec4<f32>,
    rot_y: vec4<f32>,
    rot_z: vec4<f32>,
    // fx, fy, cx, cy (px).
    intrinsics: vec4<f32>,
    // x: depth of water through which objects still count as visible in the id pass (m).
    params: vec4<f32>,
    // x: number of water-grid vertices; y: number of object vertices.
    counts: vec4<u32>,
}

struct Waves {
    header: vec4<u32>,
    spatial: array<vec4<f32>, 64>,
    temporal: array<vec4<f32>, 64>,
}

struct Material {
    albedo_rgb: vec3<f32>,
    albedo_ir: f32,
    specular: f32,
    retro: f32,
    shininess: f32,
    pad: f32,
}

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var<uniform> light: Lighting;
@group(0) @binding(2) var<uniform> waves: Waves;
@group(0) @binding(3) var<uniform> materials: array<Material, 16>;

// (η, ∂η/∂x, ∂η/∂y) at world xy; components with k·spacing beyond π/2 fade out by π.
fn wave_sample(xy: vec2<f32>, spacing: f32) -> vec3<f32> {
    var out = vec3<f32>(0.0);
    let n = waves.header.x;
    for (var i = 0u; i < n; i++) {
        let s = waves.spatial[i];
        let t = waves.temporal[i];
        let fade = clamp(2.0 - s.w * spacing / 1.5707964, 0.0, 1.0);
        let arg = s.x * xy.x + s.y * xy.y;
        let sk = sin(arg);
        let ck = cos(arg);
        let cos_t = ck * t.x + sk * t.y;
        let sin_t = sk * t.x - ck * t.y;
        let a = s.z * fade;
        out.x += a * cos_t;
        out.y -= a * sin_t * s.x;
        out.z -= a * sin_t * s.y;
    }
    return out;
}

struct SceneOut {
    @location(0) radiance: vec4<f32>,
    @location(1) id: u32,
}

// ---------------------------------------------------------------- objects

struct ObjectVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) @interpolate(flat) object: u32,
    // Surface elevation above the vertex's xy (m), interpolated over the face.
    @location(4) eta: f32,
}

@vertex
fn vs_object(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) material: u32,
    @location(3) object: u32,
    // Surface elevation above the vertex's xy (m), from the wave pre-pass.
    @location(4) eta: f32,
) -> ObjectVarying {
    var o: ObjectVarying;
    o.clip = camera.view_proj * vec4<f32>(position, 1.0);
    o.world = position;
    o.normal = normal;
    o.material = material;
    o.object = object;
    o.eta = eta;
    return o;
}

fn shade_object(v_in: ObjectVarying) -> vec3<f32> {
    let m = materials[v_in.material];
    let to_cam = camera.position.xyz - v_in.world;
    let dist = length(to_cam);
    let v = to_cam / dist;
    var n = normalize(v_in.normal);
    if dot(n, v) < 0.0 {
        n = -n;
    }
    let l = light.sun_dir.xyz;
    let ndl = max(dot(n, l), 0.0);
    let ir = IR_SENSOR;
    var rad: vec3<f32>;
    if ir {
        // Active illumination from the projector (at the IR camera) plus the sun's IR.
        let e_proj = light.projector.w / max(dist * dist, 0.01);
        let ndv = max(dot(n, v), 0.0);
        let diffuse = m.albedo_ir * (e_proj * ndv + light.sun_irr.w * ndl + light.sky_zenith.w * (0.6 + 0.4 * n.z));
        let retro = m.retro * m.albedo_ir * e_proj * sqrt(ndv);
        rad = vec3<f32>(diffuse + retro);
    } else {
        let ambient = mix(light.sky_horizon.rgb, light.sky_zenith.rgb, 0.5) * (0.6 + 0.4 * n.z) * 3.1415927;
        let h = normalize(l + v);
        let spec = m.specular * pow(max(dot(n, h), 0.0), m.shininess) * (m.shininess + 8.0) / 8.0 * ndl;
        // Retro-reflective tape returns sunlight towards the sun.
        let retro = m.retro * pow(max(dot(v, l), 0.0), 400.0) * ndl;
        rad = m.albedo_rgb * (light.sun_irr.rgb * (ndl + retro) + ambient) / 3.1415927
            + light.sun_irr.rgb * spec;
    }
    // Below the surface: attenuated on the way down to it and up to the camera.
    let depth = v_in.eta - v_in.world.z;
    if depth > 0.0 {
        var c = light.water.w;
        var body = light.water.rgb;
        if ir {
            c += 4.0;
            body = vec3<f32>(0.0);
        }
        // Down to the object, then up along the refracted view ray (Snell, n = 1.33).
        let cos_t = sqrt(1.0 - (1.0 - v.z * v.z) / 1.7689);
        let path = depth * (1.0 + 1.0 / cos_t);
        let tr = exp(-c * path);
        rad = rad * tr + body * (1.0 - tr);
    }
    return rad;
}

@fragment
fn fs_object(v_in: ObjectVarying) -> SceneOut {
    var o: SceneOut;
    o.radiance = vec4<f32>(shade_object(v_in), 1.0);
    o.id = v_in.object;
    return o;
}

// Ids only (the unoccluded-cap pass).
@fragment
fn fs_id(v_in: ObjectVarying) -> @location(0) u32 {
    return v_in.object;
}

// ---------------------------------------------------------------- water

struct WaterVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) slope: vec2<f32>,
}

// `surface`: world x, y and elevation η (m) from the wave pre-pass; `slope`: ∂η/∂x, ∂η/∂y.
fn water_vertex(surface: vec3<f32>, slope: vec2<f32>, lowered_m: f32) -> WaterVarying {
    var o: WaterVarying;
    o.world = vec3<f32>(surface.xy, surface.z - lowered_m);
    o.clip = camera.view_proj * vec4<f32>(o.world, 1.0);
    o.slope = slope;
    return o;
}

@vertex
fn vs_water(@location(0) surface: vec3<f32>, @location(1) slope: vec2<f32>) -> WaterVarying {
    return water_vertex(surface, slope, 0.0);
}

// The id surface: the water lowered by `params.x`, so that objects just under the surface
// keep their ids (the colour pass draws the true surface).
@vertex
fn vs_water_id(@location(0) surface: vec3<f32>, @location(1) slope: vec2<f32>) -> WaterVarying {
    return water_vertex(surface, slope, camera.params.x);
}

@fragment
fn fs_water_id(v_in: WaterVarying) -> SceneOut {
    var o: SceneOut;
    o.radiance = vec4<f32>(0.0);
    o.id = 1u;
    return o;
}

// Capillary ripples: small slopes for sparkle, not part of the physics' surface.
fn ripple_slope(xy: vec2<f32>) -> vec2<f32> {
    let d = array<vec3<f32>, 4>(
        vec3<f32>(0.8, 0.6, 31.0), vec3<f32>(-0.5, 0.87, 47.0),
        vec3<f32>(0.2, -0.98, 63.0), vec3<f32>(-0.94, -0.34, 89.0));
    var s = vec2<f32>(0.0);
    for (var i = 0u; i < 4u; i++) {
        s += d[i].xy * 0.025 * cos(d[i].z * dot(d[i].xy, xy) + f32(i) * 1.7);
    }
    return s;
}

@fragment
fn fs_water(v_in: WaterVarying) -> SceneOut {
    let to_cam = camera.position.xyz - v_in.world;
    let dist = length(to_cam);
    let v = to_cam / dist;
    let ripple = ripple_slope(v_in.world.xy) * clamp(3.0 / dist, 0.0, 1.0);
    let s = v_in.slope + ripple;
    let n = normalize(vec3<f32>(-s.x, -s.y, 1.0));
    let ndv = max(dot(n, v), 0.001);
    let fresnel = 0.02 + 0.98 * pow(1.0 - ndv, 5.0);
    var r = reflect(-v, n);
    r.z = abs(r.z);
    let ir = IR_SENSOR;
    let l = light.sun_dir.xyz;
    let h = normalize(l + v);
    let glint_lobe = pow(max(dot(n, h), 0.0), 600.0) * 75.0 * step(0.0, l.z);
    var rad = fresnel * sky_radiance(r, light, false);
    if ir {
        rad += vec3<f32>(fresnel * light.sun_irr.w * glint_lobe);
        // The projector's own specular return where the surface faces the camera.
        let e_proj = light.projector.w / max(dist * dist, 0.01);
        rad += vec3<f32>(0.02 * e_proj * pow(ndv, 400.0) * 20.0);
    } else {
        rad += fresnel * light.sun_irr.rgb * glint_lobe;
    }
    var o: SceneOut;
    // Blended as rad + (1 − F) · (what lies below: an object or the water body).
    o.radiance = vec4<f32>(rad, fresnel);
    o.id = 1u;
    return o;
}

// ---------------------------------------------------------------- sky

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen, at the far plane (depth 0).
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return vec4<f32>(xy, 0.0, 1.0);
}

@fragment
fn fs_sky(@builtin(position) frag: vec4<f32>) -> SceneOut {
    let k = camera.intrinsics;
    let r = vec3<f32>((frag.x - k.z) / k.x, (frag.y - k.w) / k.y, 1.0);
    let world = normalize(camera.rot_x.xyz * r.x + camera.rot_y.xyz * r.y + camera.rot_z.xyz * r.z);
    var o: SceneOut;
    o.radiance = vec4<f32>(sky_radiance(world, light, true), 1.0);
    o.id = 0u;
    return o;
}

// ---------------------------------------------------------------- wave pre-pass

// The static polar grid: (r, θ, spacing) per vertex (see water.rs).
@group(1) @binding(0) var<storage, read> grid: array<f32>;
// Per grid vertex: (x, y, η, 0) and (∂η/∂x, ∂η/∂y, 0, 0); the water's vertex buffer.
@group(1) @binding(1) var<storage, read_write> surface: array<vec4<f32>>;
// The object vertices (meshes.rs `Vertex`: position, normal, material, object; 8 words).
@group(1) @binding(2) var<storage, read> object_vertices: array<f32>;
// Per object vertex: η above its xy (m); the objects' second vertex buffer.
@group(1) @binding(3) var<storage, read_write> object_eta: array<f32>;

@compute @workgroup_size(64)
fn cs_water(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= camera.counts.x {
        return;
    }
    let g = vec3<f32>(grid[3u * i], grid[3u * i + 1u], grid[3u * i + 2u]);
    let azimuth = camera.position.w + g.y;
    let xy = camera.position.xy + g.x * vec2<f32>(cos(azimuth), sin(azimuth));
    let w = wave_sample(xy, g.z);
    surface[2u * i] = vec4<f32>(xy, w.x, 0.0);
    surface[2u * i + 1u] = vec4<f32>(w.yz, 0.0, 0.0);
}

@compute @workgroup_size(64)
fn cs_objects(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= camera.counts.y {
        return;
    }
    let xy = vec2<f32>(object_vertices[8u * i], object_vertices[8u * i + 1u]);
    object_eta[i] = wave_sample(xy, 0.0).x;
}
