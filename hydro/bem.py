#!/usr/bin/env python3
"""Hydrodynamic coefficients of the aPad, the aMussel and the engine's validation box from a
BEM solver (Capytaine, linear potential flow), written as committed JSON tables.

    python hydro/bem.py                 # all bodies: coefficients/<body>.json, raos.json, card
    python hydro/bem.py --convergence   # a few frequencies at 3 mesh resolutions
    python hydro/bem.py --bodies box    # only some bodies (the others' files are kept)

Conventions (also in hydro/CARD.md):
- Frame: each body's own Rust body frame axes (x forward, y left, z up), moments and
  rotations about the body's centre of mass (the reference point of every matrix).
- Time dependence exp(-i omega t) (Capytaine's): a complex amplitude X means
  Re(X exp(-i omega t)) = |X| cos(omega t - arg X). The incident wave has elevation
  Re(a exp(i(k x cos(beta) + k y sin(beta) - omega t))) with the body at rest at the origin,
  i.e. eta(0, t) = a cos(omega t); beta is the direction the waves travel to, from body +x.
- Equation of motion: [-omega^2 (M + A) - i omega (B + D_lin) + C] xi = F.

Runs single-threaded; re-running gives byte-identical files (fixed rounding, sorted keys).
"""

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
os.environ.setdefault("CAPYTAINE_PROGRESS_BAR", "False")

import numpy as np

HERE = Path(__file__).resolve().parent
DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
# DOF pairs whose radiation memory gets a state-space fit (indices into DOFS).
FIT_PAIRS = [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5), (0, 4), (1, 3)]
FIT_ORDERS = [2, 3, 4]
SIG = 7  # significant digits written


# ----------------------------------------------------------------------------------------
# Output formatting
# ----------------------------------------------------------------------------------------

def rnd(x):
    """Rounds floats (also in nested lists/dicts) to SIG significant digits."""
    if isinstance(x, dict):
        return {k: rnd(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [rnd(v) for v in x]
    if isinstance(x, np.ndarray):
        return rnd(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if not math.isfinite(x):
            return str(x)
        if x == 0.0:
            return 0.0
        return float(f"{x:.{SIG - 1}e}")
    return x


def write_json(path, data):
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(rnd(data), sort_keys=True, indent=1, ensure_ascii=True)
    path.write_text(text + "\n")


# ----------------------------------------------------------------------------------------
# Meshing: boxes cut at the waterline, touching faces removed
# ----------------------------------------------------------------------------------------

class Box:
    """A box with vertical z axis, yawed by `yaw` about z, in the world frame (still water
    at z = 0); only its part below z = 0 is kept. `cuts` lets faces aligned with a world axis
    be subdivided at the given world coordinates (x, y, z lists)."""

    def __init__(self, centre, half, yaw=0.0, cuts=None, tag="part"):
        c = np.array(centre, float)
        h = np.array(half, float)
        bottom, top = c[2] - h[2], min(c[2] + h[2], 0.0)
        self.wet = bottom < 0.0
        self.open_top = c[2] + h[2] >= -1e-12
        c[2], h[2] = (bottom + top) / 2.0, (top - bottom) / 2.0
        self.c, self.h, self.yaw, self.tag = c, h, yaw, tag
        cy, sy = math.cos(yaw), math.sin(yaw)
        self.u = np.array([[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]])
        self.cuts = cuts

    def contains(self, p, tol=1e-7):
        d = self.u @ (p - self.c)
        return bool(np.all(np.abs(d) <= self.h + tol))

    def faces(self):
        """(corner, e1, e2) per face, outward normal along e1 x e2."""
        c, (hx, hy, hz), (ux, uy, uz) = self.c, self.h, self.u
        lo = c - hx * ux - hy * uy - hz * uz
        out = [
            (c + hx * ux - hy * uy - hz * uz, 2 * hy * uy, 2 * hz * uz),  # +x
            (lo, 2 * hz * uz, 2 * hy * uy),  # -x
            (c - hx * ux + hy * uy - hz * uz, 2 * hz * uz, 2 * hx * ux),  # +y
            (lo, 2 * hx * ux, 2 * hz * uz),  # -y
            (lo, 2 * hy * uy, 2 * hx * ux),  # bottom
        ]
        if not self.open_top:
            out.append((c - hx * ux - hy * uy + hz * uz, 2 * hx * ux, 2 * hy * uy))
        return out


def _breaks(p0, e, size, cuts):
    length = float(np.linalg.norm(e))
    u = e / length
    ts = {0.0, length}
    if cuts is not None:
        k = int(np.argmax(np.abs(u)))
        if abs(abs(u[k]) - 1.0) < 1e-9:
            for cut in cuts[k]:
                t = (cut - p0[k]) / u[k]
                if 1e-9 < t < length - 1e-9:
                    ts.add(t)
    ts = sorted(ts)
    out = [0.0]
    for a, b in zip(ts[:-1], ts[1:]):
        n = max(1, math.ceil((b - a) / size - 1e-9))
        out.extend(np.linspace(a, b, n + 1)[1:].tolist())
    return np.array(out) / length


def box_panels(boxes, size):
    """Quads (n, 4, 3) of the union of `boxes` and the index of the box of each quad. A panel
    whose centre lies inside or on another box is dropped (touching faces cancel)."""
    quads, owner = [], []
    for i, box in enumerate(boxes):
        if not box.wet:
            continue
        for p0, e1, e2 in box.faces():
            s = _breaks(p0, e1, size, box.cuts)
            t = _breaks(p0, e2, size, box.cuts)
            for a0, a1 in zip(s[:-1], s[1:]):
                for b0, b1 in zip(t[:-1], t[1:]):
                    q = np.array([p0 + a0 * e1 + b0 * e2, p0 + a1 * e1 + b0 * e2,
                                  p0 + a1 * e1 + b1 * e2, p0 + a0 * e1 + b1 * e2])
                    centre = q.mean(axis=0)
                    if any(j != i and other.wet and other.contains(centre)
                           for j, other in enumerate(boxes)):
                        continue
                    quads.append(q)
                    owner.append(i)
    return np.array(quads), np.array(owner)


def quads_to_mesh(quads, name):
    import capytaine as cpt
    vertices = quads.reshape(-1, 3)
    faces = np.arange(len(vertices)).reshape(-1, 4)
    return cpt.Mesh(vertices, faces, name=name)


def symmetric_mesh(quads, name):
    """A mesh with the xOz and yOz reflection symmetries built from the quads of x > 0, y > 0
    (checks that they are exactly a quarter)."""
    import capytaine as cpt
    centres = quads.mean(axis=1)
    on_plane = (np.abs(centres[:, 0]) < 1e-9) | (np.abs(centres[:, 1]) < 1e-9)
    assert not on_plane.any(), "a panel straddles a symmetry plane"
    quarter = quads[(centres[:, 0] > 0) & (centres[:, 1] > 0)]
    assert 4 * len(quarter) == len(quads), (len(quarter), len(quads))
    q = quads_to_mesh(quarter, f"quarter_of_{name}")
    half = cpt.ReflectionSymmetricMesh(q, plane="xOz", name=f"half_of_{name}")
    return cpt.ReflectionSymmetricMesh(half, plane="yOz", name=name)


# ----------------------------------------------------------------------------------------
# Bodies: geometry, draft, mass properties and Rust hydrostatics
# ----------------------------------------------------------------------------------------

def apad_boxes(spec, draft):
    """The aPad's hull box and, per dock, coil plate and prong segments (geometry.rs), in the
    world frame: body origin (keel centre) at z = -draft."""
    L, W, H = spec["hull_length_m"], spec["hull_width_m"], spec["hull_height_m"]
    d = spec["docks"]
    zb, zt = d["parts_bottom_z_m"], d["parts_top_z_m"]
    zc, hz = (zb + zt) / 2.0 - draft, (zt - zb) / 2.0
    px, py = d["coil_plate_half_xy_m"]
    cuts = ([0.0, -py, py], [0.0, -py, py], [-draft])
    boxes = [Box((0.0, 0.0, H / 2.0 - draft), (L / 2.0, W / 2.0, H / 2.0), cuts=cuts, tag="hull")]
    t = d["prong_thickness_m"]
    if not spec.get("include_docks", True):
        return boxes
    for i in range(d["count"]):
        a = i * math.pi / 2.0
        ca, sa = math.cos(a), math.sin(a)
        origin = np.array([L / 2.0 * ca, L / 2.0 * sa])

        def to_body(x, y):
            return origin + np.array([ca * x - sa * y, sa * x + ca * y])

        cx, cy = d["coil_plate_centre_dock_m"]
        boxes.append(Box((*to_body(cx, cy), zc), (px, py, hz), yaw=a, cuts=cuts, tag="plate"))
        for side in (1.0, -1.0):
            for (x0, y0), (x1, y1) in (d["prong_straight_dock_m"], d["prong_flare_dock_m"]):
                dx, dy = x1 - x0, side * (y1 - y0)
                centre = to_body((x0 + x1) / 2.0, side * (y0 + y1) / 2.0)
                boxes.append(Box((*centre, zc), (math.hypot(dx, dy) / 2.0, t / 2.0, hz),
                                 yaw=a + math.atan2(dy, dx), tag="prong"))
    return boxes


def body_spec(cfg, name):
    """The config entry of `name`; `"base": other` takes the other's entry and overrides it."""
    spec = cfg["bodies"][name]
    if "base" in spec:
        spec = {**cfg["bodies"][spec["base"]], **{k: v for k, v in spec.items() if k != "base"}}
    return spec


def build_body(name, spec, env, size_factor=1.0):
    """Everything bem.py needs about one body: Capytaine body, mass matrix, Rust stiffness."""
    import capytaine as cpt
    rho, g = env["rho_kg_m3"], env["g_m_s2"]
    size = spec["panel_size_m"] * size_factor
    kind = spec["kind"]
    info = {"panel_size_m": size}
    lid = None
    hull_only = None
    if kind == "apad":
        L, W = spec["hull_length_m"], spec["hull_width_m"]
        m = spec["mass_kg"]
        draft = m / (rho * L * W)  # geometry.rs apad_draft_m: the hull box alone displaces m
        boxes = apad_boxes(spec, draft)
        quads, owner = box_panels(boxes, size)
        mesh = symmetric_mesh(quads, name)
        hull_only = quads_to_mesh(quads[owner == 0], f"{name}_hull_only")
        com = np.array(spec["com_body_m"]) + np.array([0.0, 0.0, -draft])
        gy = np.array(spec["gyration_m"])
        inertia = m * gy ** 2
        # Rust hydrostatics: the HullMesh is the box only (prongs and plates are massless
        # colliders without volume).
        V, Awp = L * W * draft, L * W
        Ixx_wp, Iyy_wp = L * W ** 3 / 12.0, W * L ** 3 / 12.0
        zB = -draft / 2.0
        ballast = None
        tags = [boxes[i].tag for i in owner]
        info.update(draft_m=draft, keel_world_z_m=-draft,
                    panels={t: int(tags.count(t)) for t in sorted(set(tags))},
                    wetted_box_volume_m3=float(sum(
                        8 * np.prod(b.h) for b in boxes if b.wet)),
                    prongs_plates_wetted_volume_m3=float(sum(
                        8 * np.prod(b.h) for b in boxes if b.wet and b.tag != "hull")))
        damping = np.diag(spec["linear_damping_effective"])
    elif kind == "amussel":
        r, hb = spec["body_radius_m"], spec["body_height_m"]
        m, vp = spec["mass_kg"], spec["piston_volume_m3"]
        # Archimedes with the piston fully out (floating): rho (V_wet + V_piston) = m.
        v_wet = m / rho - vp
        draft = v_wet / (math.pi * r * r)
        waterline_body_z = -hb + draft
        n_sect = spec["azimuthal_sectors"]
        nz = max(2, math.ceil(draft / size))
        nr = max(2, math.ceil(r / size))
        # polygon circumradius enlarged to keep the area pi r^2 (as HullPart::cylinder does)
        rp = r * math.sqrt(2 * math.pi / (n_sect * math.sin(2 * math.pi / n_sect)))
        prof = [(rp * i / nr, 0.0, -draft) for i in range(nr + 1)]
        prof += [(rp, 0.0, -draft + draft * j / nz) for j in range(1, nz + 1)]
        mesh = cpt.RotationSymmetricMesh.from_profile_points(np.array(prof), n=n_sect, name=name)
        com = np.array(spec["com_body_m"]) - np.array([0.0, 0.0, waterline_body_z])
        h = spec["overall_height_m"]
        ixx = m * (3 * r * r + h * h) / 12.0
        inertia = np.array([ixx, ixx, m * r * r / 2.0])
        V, Awp = v_wet, math.pi * r * r
        Ixx_wp = Iyy_wp = math.pi * r ** 4 / 4.0
        zp = spec["piston_point_body_m"][2] - waterline_body_z
        zB = (v_wet * (-draft / 2.0) + vp * zp) / (v_wet + vp)
        V = v_wet + vp
        ballast = {"volume_m3": vp, "world_z_m": zp}
        hull_v = math.pi * (r * r * hb + spec["neck_radius_m"] ** 2 * spec["neck_height_m"]
                            + spec["cap_radius_m"] ** 2 * spec["cap_height_m"])
        s = v_wet / hull_v  # the engine's submerged fraction, scales the damping constants
        info.update(draft_m=draft, waterline_body_z_m=waterline_body_z,
                    panels={"hull": int(mesh.nb_faces)}, submerged_fraction=s,
                    wetted_volume_m3=v_wet)
        damping = s * np.diag(spec["linear_damping_full"])
    elif kind == "box":
        hx, hy, hz = spec["half_extents_m"]
        m = spec["mass_kg"]
        draft = m / (rho * 4 * hx * hy)
        boxes = [Box((0.0, 0.0, hz - draft), (hx, hy, hz), cuts=([0.0], [0.0], []), tag="hull")]
        quads, _ = box_panels(boxes, size)
        mesh = symmetric_mesh(quads, name)
        if spec.get("lid"):
            z_lid = spec.get("lid_z_m", 0.0)
            lid_box = Box((0.0, 0.0, z_lid - 1.0), (hx, hy, 1.0), cuts=([0.0], [0.0], []))
            lq = []
            # top face of a box whose top is at z_lid (the lid, normal up; Capytaine turns it)
            p0 = np.array([-hx, -hy, z_lid])
            e1, e2 = np.array([2 * hx, 0, 0]), np.array([0, 2 * hy, 0])
            s_ = _breaks(p0, e1, size, lid_box.cuts)
            t_ = _breaks(p0, e2, size, lid_box.cuts)
            for a0, a1 in zip(s_[:-1], s_[1:]):
                for b0, b1 in zip(t_[:-1], t_[1:]):
                    lq.append([p0 + a0 * e1 + b0 * e2, p0 + a1 * e1 + b0 * e2,
                               p0 + a1 * e1 + b1 * e2, p0 + a0 * e1 + b1 * e2])
            lid = symmetric_mesh(np.array(lq), f"lid_of_{name}")
            info["lid_z_m"] = z_lid
            info["lid_panels"] = int(lid.nb_faces)
        com = np.array([0.0, 0.0, hz - draft])
        inertia = m * np.array([4 * (hy * hy + hz * hz), 4 * (hx * hx + hz * hz),
                                4 * (hx * hx + hy * hy)]) / 12.0
        V, Awp = 4 * hx * hy * draft, 4 * hx * hy
        Ixx_wp, Iyy_wp = 2 * hx * (2 * hy) ** 3 / 12.0, 2 * hy * (2 * hx) ** 3 / 12.0
        zB = -draft / 2.0
        ballast = None
        info.update(draft_m=draft, panels={"hull": int(mesh.nb_faces)})
        damping = np.zeros((6, 6))
    else:
        raise ValueError(kind)

    M = np.diag([m, m, m, *inertia])
    # Hydrostatic stiffness about the centre of mass, from the Rust hull (and ballast):
    # C33 = rho g Awp, C44 = rho g Ixx_wp + rho g V zB - m g zG (world z), idem C55.
    C = np.zeros((6, 6))
    C[2, 2] = rho * g * Awp
    C[3, 3] = rho * g * (Ixx_wp + V * zB) - m * g * com[2]
    C[4, 4] = rho * g * (Iyy_wp + V * zB) - m * g * com[2]
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid, center_of_mass=com, mass=m, name=name,
                            dofs=cpt.rigid_body_dofs(rotation_center=com))
    if hull_only is not None:
        hull_only = cpt.FloatingBody(mesh=hull_only, center_of_mass=com, mass=m,
                                     name=f"{name}_hull",
                                     dofs=cpt.rigid_body_dofs(rotation_center=com))
    info.update(panels_total=int(mesh.nb_faces), buoyancy_volume_m3=V,
                centre_of_buoyancy_world_z_m=zB, waterplane_area_m2=Awp,
                waterplane_inertia_m4=[Ixx_wp, Iyy_wp])
    if ballast:
        info["ballast"] = ballast
    return {"name": name, "body": body, "hull_only": hull_only, "M": M, "C": C,
            "D": damping, "com_world": com, "info": info, "mass": m, "inertia": inertia}


# ----------------------------------------------------------------------------------------
# Solving
# ----------------------------------------------------------------------------------------

_SOLVER = []


def solver_instance():
    """One solver for the whole run (building the Green function tables takes a while)."""
    import capytaine as cpt
    if not _SOLVER:
        _SOLVER.append(cpt.BEMSolver())
    return _SOLVER[0]


def make_deterministic(seed=0):
    """Capytaine's finite-depth Green function fits a Prony decomposition on randomly
    jittered points (unseeded numpy RNG, `capytaine.tools.prony_decomposition.RNG`) and
    caches it per kh: results then differ by ~1e-4 from run to run. Seed it and clear the
    cache so that every solve is reproducible and independent of what ran before."""
    import capytaine.tools.prony_decomposition as prony
    from capytaine.green_functions.delhommeau import Delhommeau
    prony.RNG = np.random.default_rng(seed)
    Delhommeau.find_best_exponential_decomposition.cache_clear()


def solve(bd, env, omegas, headings_deg, with_inf=True):
    import capytaine as cpt
    import xarray as xr
    body = bd["body"]
    solver = solver_instance()
    make_deterministic()
    common = {"water_depth": [env["water_depth_m"]], "rho": [env["rho_kg_m3"]],
              "g": [env["g_m_s2"]]}
    out = {}
    t0 = time.time()
    ds = solver.fill_dataset(xr.Dataset(coords={
        "omega": np.asarray(omegas, float), "radiating_dof": DOFS,
        "wave_direction": np.radians(headings_deg), **common}), body,
        _check_wavelength=False, progress_bar=False, hydrostatics=False)
    out["t_finite_s"] = time.time() - t0

    def mat(da):
        v = np.asarray(da.sel(radiating_dof=DOFS, influenced_dof=DOFS).values)
        return v.reshape(-1, 6, 6)

    out["A"] = mat(ds["added_mass"].transpose("omega", "radiating_dof", "influenced_dof"))
    out["B"] = mat(ds["radiation_damping"].transpose("omega", "radiating_dof", "influenced_dof"))
    # added_mass[omega, radiating j, influenced i] -> store as A[omega][i][j] (force i, motion j)
    out["A"] = np.swapaxes(out["A"], -1, -2)
    out["B"] = np.swapaxes(out["B"], -1, -2)
    fk = ds["Froude_Krylov_force"].transpose("omega", "wave_direction", "influenced_dof")
    df = ds["diffraction_force"].transpose("omega", "wave_direction", "influenced_dof")
    out["FK"] = np.asarray(fk.sel(influenced_dof=DOFS).values).reshape(
        len(omegas), len(headings_deg), 6)
    out["DF"] = np.asarray(df.sel(influenced_dof=DOFS).values).reshape(
        len(omegas), len(headings_deg), 6)
    if bd["hull_only"] is not None:
        from capytaine.bem.airy_waves import froude_krylov_force
        fkh = np.zeros_like(out["FK"])
        for i, w in enumerate(omegas):
            for j, b in enumerate(np.radians(headings_deg)):
                pb = cpt.DiffractionProblem(body=bd["hull_only"], omega=w, wave_direction=b,
                                            water_depth=env["water_depth_m"],
                                            rho=env["rho_kg_m3"], g=env["g_m_s2"])
                f = froude_krylov_force(pb)
                fkh[i, j] = [f[d] for d in DOFS]
        out["FK_hull"] = fkh
    if with_inf:
        make_deterministic(1)
        t0 = time.time()
        dsi = solver.fill_dataset(xr.Dataset(coords={
            "omega": [np.inf], "radiating_dof": DOFS, **common}), body,
            _check_wavelength=False, progress_bar=False, hydrostatics=False)
        out["t_inf_s"] = time.time() - t0
        ai = dsi["added_mass"].transpose("omega", "radiating_dof", "influenced_dof")
        out["A_inf"] = np.swapaxes(mat(ai), -1, -2)[0]
    return out


# ----------------------------------------------------------------------------------------
# Radiation memory: frequency-domain identification of K(s) = s N(s) / D(s)
# ----------------------------------------------------------------------------------------

def fit_retardation(omega, A, B, A_inf, order, iters=20):
    """Fits K(i w) = B(w) + i w (A(w) - A_inf) with a strictly proper, stable rational
    function of `order` with a zero at s = 0 (Sanathanan-Koerner iterations, unstable poles
    reflected). Returns state-space (A, B, C) in controllable canonical form, real time."""
    K = B + 1j * omega * (A - A_inf)
    ws = float(np.max(omega))  # frequency scaling for conditioning
    s = 1j * omega / ws
    n = order
    nb = n - 1  # numerator s * (b0 + b1 s + ... + b_{n-2} s^{n-2})
    scale = max(np.max(np.abs(K)), 1e-30)
    Kn = K / scale
    den_prev = np.ones_like(s)
    a = None
    for _ in range(iters):
        # s * sum_k b_k s^k - K * sum_{k<n} a_k s^k = K s^n
        cols = [s * s ** k for k in range(nb)] + [-Kn * s ** k for k in range(n)]
        Mtx = np.array(cols).T / den_prev[:, None]
        rhs = Kn * s ** n / den_prev
        Mr = np.vstack([Mtx.real, Mtx.imag])
        rr = np.concatenate([rhs.real, rhs.imag])
        x, *_ = np.linalg.lstsq(Mr, rr, rcond=None)
        a = x[nb:]
        poly = np.concatenate([[1.0], a[::-1]])  # s^n + a_{n-1} s^{n-1} + ... + a0
        roots = np.roots(poly)
        roots = np.where(roots.real > 0, -roots.real + 1j * roots.imag, roots)
        poly = np.real(np.poly(roots))
        a = poly[1:][::-1]
        den_prev = np.polyval(poly, s)
    # final numerator with the stable denominator fixed
    den = np.polyval(np.concatenate([[1.0], a[::-1]]), s)
    cols = [s * s ** k / den for k in range(nb)]
    Mtx = np.array(cols).T
    Mr = np.vstack([Mtx.real, Mtx.imag])
    rr = np.concatenate([Kn.real, Kn.imag])
    b, *_ = np.linalg.lstsq(Mr, rr, rcond=None)
    # state space in scaled time, then real time (A = ws A', B = ws B', C = C')
    Ac = np.zeros((n, n))
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = -a
    Bc = np.zeros(n)
    Bc[-1] = 1.0
    Cc = np.zeros(n)
    Cc[1:1 + nb] = b * scale  # numerator coefficients of s^1..s^{n-1}
    ss = {"A": Ac * ws, "B": Bc * ws, "C": Cc, "D": 0.0}
    return ss


def refine_fit(omega, A, B, A_inf, ss):
    """Nonlinear least-squares polish of an SK fit: the companion coefficients minimise the
    errors in B(w) and A(w), each relative to its largest magnitude."""
    from scipy.optimize import least_squares
    ws = float(np.max(omega))
    n = len(ss["B"])
    a0 = -np.array(ss["A"])[-1, :] / ws
    b0 = np.array(ss["C"])[1:]
    sb = max(np.max(np.abs(B)), 1e-30)
    sa = max(np.max(np.abs(A)), np.max(np.abs(A - A_inf)), 1e-30)
    s = 1j * omega / ws

    def residual(x):
        a, b = x[:n], x[n:]
        K = s * np.polyval(b[::-1], s) / np.polyval(np.concatenate([[1.0], a[::-1]]), s)
        return np.concatenate([(K.real - B) / sb, (A_inf + K.imag / omega - A) / sa])

    r = least_squares(residual, np.concatenate([a0, b0]), method="lm", max_nfev=20000)
    a, b = r.x[:n], r.x[n:]
    Ac = np.zeros((n, n))
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = -a
    Bc = np.zeros(n)
    Bc[-1] = 1.0
    Cc = np.zeros(n)
    Cc[1:] = b
    return {"A": Ac * ws, "B": Bc * ws, "C": Cc, "D": 0.0}


def modal_form(ss):
    """The same transfer function in real modal (block-diagonal) form: a 2x2 block
    [[sigma, w], [-w, sigma]] per complex pole pair, 1x1 per real pole, poles sorted by
    imaginary part then real part. Far better conditioned than the companion form for single
    precision and for rounding to 7 digits."""
    A, B, C = np.array(ss["A"]), np.array(ss["B"]), np.array(ss["C"])
    lam, V = np.linalg.eig(A)
    order = np.lexsort((lam.real, -np.abs(lam.imag)))
    cols, blocks = [], []
    done = np.zeros(len(lam), bool)
    for k in order:
        if done[k]:
            continue
        if abs(lam[k].imag) > 1e-9 * max(1.0, abs(lam[k])):
            k2 = int(np.argmin(np.abs(lam - np.conj(lam[k])) + done * 1e30 + (np.arange(len(lam)) == k) * 1e30))
            if lam[k].imag < 0:
                k, k2 = k2, k
            v = V[:, k]
            cols += [v.real, v.imag]
            blocks.append(np.array([[lam[k].real, lam[k].imag], [-lam[k].imag, lam[k].real]]))
            done[k] = done[k2] = True
        else:
            cols.append(V[:, k].real)
            blocks.append(np.array([[lam[k].real]]))
            done[k] = True
    T = np.array(cols).T
    Am = np.zeros_like(A)
    i = 0
    for b in blocks:
        n = len(b)
        Am[i:i + n, i:i + n] = b
        i += n
    Bm = np.linalg.solve(T, B)
    Cm = C @ T
    # scale each state so that B and C have equal magnitude per block (balancing)
    i = 0
    for b in blocks:
        n = len(b)
        nb, nc = np.linalg.norm(Bm[i:i + n]), np.linalg.norm(Cm[i:i + n])
        if nb > 0 and nc > 0:
            f = math.sqrt(nc / nb)
            Bm[i:i + n] *= f
            Cm[i:i + n] /= f
        i += n
    return {"A": Am, "B": Bm, "C": Cm, "D": 0.0}


def eval_ss(ss, omega):
    A, B, C = np.array(ss["A"]), np.array(ss["B"]), np.array(ss["C"])
    n = len(B)
    return np.array([C @ np.linalg.solve(1j * w * np.eye(n) - A, B) for w in omega])


def fit_errors(ss, omega, A, B, A_inf):
    K = eval_ss(ss, omega)
    B_fit = K.real
    A_fit = A_inf + K.imag / omega
    nb = max(np.max(np.abs(B)), 1e-30)
    na = max(np.max(np.abs(A)), np.max(np.abs(A - A_inf)), 1e-30)
    return {"B_max_rel_err": float(np.max(np.abs(B_fit - B)) / nb),
            "A_max_rel_err": float(np.max(np.abs(A_fit - A)) / na),
            "poles_max_real": float(np.max(np.linalg.eigvals(np.array(ss["A"])).real)),
            "poles_max_abs": float(np.max(np.abs(np.linalg.eigvals(np.array(ss["A"])))))}


def fit_all(omega, A, B, A_inf, orders=FIT_ORDERS, tol=0.03):
    fits = {}
    ref = max(np.max(np.abs(A)), np.max(np.abs(B)))
    for i, j in FIT_PAIRS:
        a_ij, b_ij, ainf = A[:, i, j], B[:, i, j], A_inf[i, j]
        if max(np.max(np.abs(b_ij)), np.max(np.abs(a_ij - ainf))) < 1e-9 * ref:
            fits[f"{DOFS[i]}-{DOFS[j]}"] = {"dof_pair": [i, j], "order": 0,
                                             "negligible": True}
            continue
        best = None
        for order in orders:
            ss = fit_retardation(omega, a_ij, b_ij, ainf, order)
            err = fit_errors(ss, omega, a_ij, b_ij, ainf)
            score = max(err["B_max_rel_err"], err["A_max_rel_err"])
            ss2 = refine_fit(omega, a_ij, b_ij, ainf, ss)
            err2 = fit_errors(ss2, omega, a_ij, b_ij, ainf)
            score2 = max(err2["B_max_rel_err"], err2["A_max_rel_err"])
            fast = 10.0 * float(np.max(omega))  # no stiff poles beyond the data's reach
            if err2["poles_max_real"] < 0 and err2["poles_max_abs"] < fast and score2 < score:
                ss, err, score = ss2, err2, score2
            if err["poles_max_real"] >= 0 or err["poles_max_abs"] >= fast:
                continue
            if best is None or score < best[0] - 1e-3:
                best = (score, order, ss, err)
            if score <= tol:
                break
        score, order, ss, err = best
        # as written: modal form, rounded; the stated errors are those of the written matrices
        ss = {k: np.array(v) if k != "D" else 0.0 for k, v in rnd(modal_form(ss)).items()}
        err = fit_errors(ss, omega, a_ij, b_ij, ainf)
        fits[f"{DOFS[i]}-{DOFS[j]}"] = {"dof_pair": [i, j], "order": order, "form": "real modal",
                                         "A": ss["A"], "B": ss["B"], "C": ss["C"],
                                         "D": 0.0, **err}
    return fits


# ----------------------------------------------------------------------------------------
# Post-processing: RAOs and natural periods
# ----------------------------------------------------------------------------------------

def rao(omega, M, A, B, C, F, D=None):
    """xi per unit wave amplitude at each omega (n, 6) for excitation F (n, 6)."""
    out = np.zeros((len(omega), 6), complex)
    for k, w in enumerate(omega):
        Bk = B[k] + (D if D is not None else 0.0)
        H = -w * w * (M + A[k]) - 1j * w * Bk + C
        out[k] = np.linalg.solve(H, F[k])
    return out


def natural_period(omega, Aii, Mii, Cii):
    if Cii <= 0:
        return None
    w = math.sqrt(Cii / (Mii + Aii[len(Aii) // 2]))
    for _ in range(100):
        a = float(np.interp(w, omega, Aii))
        w_new = math.sqrt(Cii / (Mii + a))
        if abs(w_new - w) < 1e-10:
            break
        w = w_new
    return {"period_s": 2 * math.pi / w, "omega_rad_s": w,
            "added_mass_at_omega_n": float(np.interp(w, omega, Aii))}


def cplx(z):
    z = np.asarray(z)
    return {"re": z.real, "im": z.imag}


# ----------------------------------------------------------------------------------------
# Main modes
# ----------------------------------------------------------------------------------------

def frequency_grid(cfg):
    f = cfg["frequencies"]
    w = np.linspace(f["omega_min_rad_s"], f["omega_max_rad_s"], f["count"])
    w = np.concatenate([w, [2 * math.pi / T for T in f["rao_periods_s"]]])
    return np.unique(np.round(w, 12))


def run_body(name, cfg):
    env = cfg["environment"]
    spec = body_spec(cfg, name)
    bd = build_body(name, spec, env)
    omegas = frequency_grid(cfg)
    heads = cfg["headings_deg"]
    print(f"[{name}] {bd['info']['panels_total']} panels, {len(omegas)} frequencies, "
          f"{len(heads)} headings", flush=True)
    t0 = time.time()
    res = solve(bd, env, omegas, heads)
    elapsed = time.time() - t0
    print(f"[{name}] solved in {elapsed:.0f} s", flush=True)
    # the fits use the values as written, so that --refit gives the same file
    omegas = np.array(rnd(omegas))
    A, B, A_inf = (np.array(rnd(res[k])) for k in ("A", "B", "A_inf"))
    asym = float(np.max(np.abs(A - np.swapaxes(A, 1, 2))) / np.max(np.abs(A)))
    fits = fit_all(omegas, A, B, A_inf, **fit_settings(cfg))
    info = bd["info"]
    data = {
        "body": name,
        "solver": {"name": "capytaine", "version": __import__("capytaine").__version__,
                   "green_function": "Delhommeau (default)", "method": "indirect (default)",
                   "symmetries": "xOz and yOz reflections" if spec["kind"] != "amussel"
                   else "rotation about z"},
        "conventions": {
            "frame": "body frame axes of the Rust code: x forward, y left, z up; origin and "
                     "reference point of every matrix = centre of mass",
            "dof_order": DOFS,
            "matrix_index": "X[i][j]: force/moment along DOF i from motion of DOF j",
            "time": "complex amplitudes X mean Re(X exp(-i omega t)); eta(0,t) = a cos(omega t)",
            "heading": "direction the waves travel to, deg from body +x, counter-clockwise",
            "excitation": "N (N m) per metre of wave amplitude",
            "radiation_force": "F_rad = -A_inf dnu/dt - y, y = C x, dx/dt = A x + B nu_j "
                               "(state_space[pair]); nu_j = velocity of DOF j",
        },
        "environment": env,
        "omega_rad_s": omegas,
        "added_mass": A, "radiation_damping": B, "added_mass_inf": A_inf,
        "heading_deg": heads,
        "excitation_froude_krylov": cplx(res["FK"]),
        "excitation_diffraction": cplx(res["DF"]),
        "excitation": cplx(res["FK"] + res["DF"]),
        "hydrostatic_stiffness": bd["C"],
        "hydrostatic_stiffness_source": "Rust hull mesh (and ballast) about the centre of mass",
        "mass_matrix": bd["M"],
        "mass_kg": bd["mass"], "inertia_kg_m2": bd["inertia"],
        "centre_of_mass_world_m": bd["com_world"],
        "linear_damping_rust": bd["D"],
        "mesh": info,
        "state_space": fits,
        "symmetry_rel_err_A": asym,
    }
    if "FK_hull" in res:
        data["excitation_froude_krylov_hull_only"] = cplx(res["FK_hull"])
    write_json(HERE / "coefficients" / f"{name}.json", data)
    return data, elapsed


def fit_settings(cfg):
    f = cfg.get("retardation_fit", {})
    return {"orders": f.get("orders", FIT_ORDERS), "tol": f.get("target_max_rel_err", 0.03)}


def refit(cfg, name):
    """Redoes the state-space fits of a written coefficients file (no BEM solve)."""
    p = HERE / "coefficients" / f"{name}.json"
    data = json.loads(p.read_text())
    w = np.array(data["omega_rad_s"])
    A, B, A_inf = (np.array(data[k]) for k in ("added_mass", "radiation_damping", "added_mass_inf"))
    data["state_space"] = fit_all(w, A, B, A_inf, **fit_settings(cfg))
    write_json(p, data)


def load_coefficients(name):
    d = json.loads((HERE / "coefficients" / f"{name}.json").read_text())
    for k in ("omega_rad_s", "added_mass", "radiation_damping", "added_mass_inf",
              "hydrostatic_stiffness", "mass_matrix", "linear_damping_rust"):
        d[k] = np.array(d[k])
    for k in ("excitation", "excitation_froude_krylov", "excitation_diffraction",
              "excitation_froude_krylov_hull_only"):
        if k in d:
            d[k] = np.array(d[k]["re"]) + 1j * np.array(d[k]["im"])
    return d


def raos_and_periods(cfg):
    periods = cfg["frequencies"]["rao_periods_s"]
    out = {"periods_s": periods, "bodies": {}, "conventions": {
        "amplitude": "m per m of wave amplitude (translations), rad per m (rotations)",
        "phase_deg": "arg of xi: motion = |xi| a cos(omega t - phase), wave eta(0,t) = a cos(omega t)",
        "heading_deg": 0.0,
        "variants": {
            "rust": "excitation = Froude-Krylov on the Rust hull mesh + diffraction on the full "
                    "wetted surface; C from the Rust hull; mass from the Rust constants",
            "full": "excitation = Froude-Krylov + diffraction, both on the full wetted surface",
        },
        "damping": {"radiation": "BEM B(omega) only", "radiation+rust_linear":
                    "BEM B(omega) + the Rust linear damping constants at the floating draft"}}}
    natural = {}
    for name in cfg["bodies"]:
        p = HERE / "coefficients" / f"{name}.json"
        if not p.exists():
            continue
        d = load_coefficients(name)
        w, A, B, C, M = (d["omega_rad_s"], d["added_mass"], d["radiation_damping"],
                         d["hydrostatic_stiffness"], d["mass_matrix"])
        h0 = d["heading_deg"].index(0.0)
        idx = [int(np.argmin(np.abs(w - 2 * math.pi / T))) for T in periods]
        assert all(abs(w[i] - 2 * math.pi / T) < 1e-5 for i, T in zip(idx, periods))
        variants = {"full": d["excitation"][:, h0, :]}
        if "excitation_froude_krylov_hull_only" in d:
            variants["rust"] = (d["excitation_froude_krylov_hull_only"][:, h0, :]
                                + d["excitation_diffraction"][:, h0, :])
        else:
            variants["rust"] = variants["full"]
        body_out = {}
        for vname, F in variants.items():
            for dname, D in (("radiation", None), ("radiation+rust_linear", d["linear_damping_rust"])):
                xi = rao(w, M, A, B, C, F, D)[idx]
                body_out[f"{vname}/{dname}"] = {
                    dof: {"amplitude": np.abs(xi[:, k]),
                          "phase_deg": np.degrees(np.angle(xi[:, k]))}
                    for k, dof in enumerate(DOFS)}
                body_out[f"{vname}/{dname}"]["_complex"] = {
                    dof: cplx(xi[:, k]) for k, dof in enumerate(DOFS)}
        out["bodies"][name] = body_out
        natural[name] = {dof: natural_period(w, A[:, k, k], M[k, k], C[k, k])
                         for k, dof in ((2, "Heave"), (3, "Roll"), (4, "Pitch"))}
    if "apad" in out["bodies"] and "amussel" in out["bodies"]:
        rel = {}
        for v in out["bodies"]["apad"]:
            za = out["bodies"]["apad"][v]["_complex"]["Heave"]
            zm = out["bodies"]["amussel"][v]["_complex"]["Heave"]
            z = (np.array(zm["re"]) + 1j * np.array(zm["im"])) - (
                np.array(za["re"]) + 1j * np.array(za["im"]))
            rel[v] = {"amplitude": np.abs(z), "phase_deg": np.degrees(np.angle(z)), **cplx(z)}
        out["relative_heave_amussel_minus_apad"] = rel
    out["natural_periods"] = natural
    write_json(HERE / "raos.json", out)
    return out


def written(names):
    """(name, coefficients JSON as read) for each of `names` whose file has been written."""
    for name in names:
        p = HERE / "coefficients" / f"{name}.json"
        if p.exists():
            yield name, json.loads(p.read_text())


def card_tables(cfg, timings):
    """Markdown for the generated part of CARD.md."""
    lines = []
    raos = json.loads((HERE / "raos.json").read_text())
    lines.append("### Meshes and hydrostatics (as run)\n")
    lines.append("| body | panels (hull mesh) | by part | panel size (m) | draft (m) | C33 (N/m) | C44 (N m/rad) | C55 (N m/rad) |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for name, d in written(cfg["bodies"]):
        mi, C = d["mesh"], d["hydrostatic_stiffness"]
        parts = ", ".join(f"{k} {v}" for k, v in sorted(mi["panels"].items()))
        if "lid_panels" in mi:
            parts += f"; lid {mi['lid_panels']} at z = {mi['lid_z_m']:.4f} m"
        lines.append(f"| {name} | {mi['panels_total']} | {parts} | {mi['panel_size_m']:.4g} | "
                     f"{mi['draft_m']:.5f} | {C[2][2]:.1f} | {C[3][3]:.3f} | {C[4][4]:.3f} |")
    lines.append("\n### Natural periods (uncoupled, (m + A(omega_n)) / C solved self-consistently)\n")
    lines.append("| body | DOF | T_n (s) | A(omega_n) | m or I | C |")
    lines.append("|---|---|---|---|---|---|")
    for name, per in raos["natural_periods"].items():
        d = json.loads((HERE / "coefficients" / f"{name}.json").read_text())
        for k, dof in ((2, "Heave"), (3, "Roll"), (4, "Pitch")):
            n = per[dof]
            if n is None:
                continue
            lines.append(f"| {name} | {dof} | {n['period_s']:.3f} | {n['added_mass_at_omega_n']:.4g} | "
                         f"{d['mass_matrix'][k][k]:.4g} | {d['hydrostatic_stiffness'][k][k]:.4g} |")
    lines.append("\n### Added mass A_inf and A at 2 s and 1.5 s vs the Rust constants\n")
    lines.append("| body | DOF | A_inf | A(T=2 s) | A(T=1.5 s) | Rust effective added mass |")
    lines.append("|---|---|---|---|---|---|")
    for name in ("apad", "apad_hull", "amussel"):
        p = HERE / "coefficients" / f"{name}.json"
        if not p.exists():
            continue
        d = load_coefficients(name)
        w = d["omega_rad_s"]
        i2 = int(np.argmin(np.abs(w - math.pi))); i15 = int(np.argmin(np.abs(w - 2 * math.pi / 1.5)))
        spec = body_spec(cfg, name)
        if spec["kind"] == "apad":
            rust = spec["rust_added_mass_effective"]
        else:
            rust = [d["mesh"]["submerged_fraction"] * a for a in spec["rust_added_mass_full"]]
        for k, dof in enumerate(DOFS):
            lines.append(f"| {name} | {dof} | {d['added_mass_inf'][k, k]:.4g} | "
                         f"{d['added_mass'][i2, k, k]:.4g} | {d['added_mass'][i15, k, k]:.4g} | {rust[k]:.3g} |")
    lines.append("\n### RAO targets, heading 0 (waves travelling along +x), variant `rust` "
                 "(see raos.json), no viscous damping / with the Rust linear damping\n")
    per = raos["periods_s"]
    lines.append("| quantity | " + " | ".join(f"T = {T:g} s" for T in per) + " |")
    lines.append("|---|" + "---|" * len(per))
    rows = [("apad", "Heave", "m/m", 1.0), ("apad", "Pitch", "deg/m", 180 / math.pi),
            ("apad", "Surge", "m/m", 1.0), ("apad_hull", "Heave", "m/m", 1.0),
            ("apad_hull", "Pitch", "deg/m", 180 / math.pi), ("apad_hull", "Surge", "m/m", 1.0),
            ("amussel", "Heave", "m/m", 1.0),
            ("amussel", "Pitch", "deg/m", 180 / math.pi), ("box", "Heave", "m/m", 1.0)]
    for name, dof, unit, f in rows:
        b = raos["bodies"].get(name)
        if not b:
            continue
        a0 = b["rust/radiation"][dof]["amplitude"]
        a1 = b["rust/radiation+rust_linear"][dof]["amplitude"]
        cells = [f"{x * f:.3f} / {y * f:.3f}" for x, y in zip(a0, a1)]
        lines.append(f"| {name} {dof.lower()} ({unit}) | " + " | ".join(cells) + " |")
    if "relative_heave_amussel_minus_apad" in raos:
        r = raos["relative_heave_amussel_minus_apad"]
        cells = [f"{x:.3f} / {y:.3f}" for x, y in zip(r["rust/radiation"]["amplitude"],
                                                       r["rust/radiation+rust_linear"]["amplitude"])]
        lines.append("| relative heave aMussel - aPad (m/m) | " + " | ".join(cells) + " |")
    if "apad" in raos["bodies"]:
        b = raos["bodies"]["apad"]
        lines.append("\nVariant `full` (Froude-Krylov on the prongs and plates too; C still the Rust hull's), "
                     "no viscous damping:\n")
        lines.append("| quantity | " + " | ".join(f"T = {T:g} s" for T in per) + " |")
        lines.append("|---|" + "---|" * len(per))
        for dof, unit, f in (("Heave", "m/m", 1.0), ("Pitch", "deg/m", 180 / math.pi),
                             ("Surge", "m/m", 1.0)):
            a0 = b["full/radiation"][dof]["amplitude"]
            lines.append(f"| apad {dof.lower()} ({unit}) | " + " | ".join(f"{x * f:.3f}" for x in a0) + " |")
    lines.append("\n### Radiation memory fits (state space per DOF pair)\n")
    lines.append("| body | pair | order | max err B / max|B| | max err A / max|A| |")
    lines.append("|---|---|---|---|---|")
    for name, d in written(cfg["bodies"]):
        for pair, f in sorted(d["state_space"].items(), key=lambda kv: kv[1]["dof_pair"]):
            if f.get("negligible"):
                lines.append(f"| {name} | {pair} | - | (no radiation: not fitted) | |")
                continue
            lines.append(f"| {name} | {pair} | {f['order']} | {100 * f['B_max_rel_err']:.2f} % | "
                         f"{100 * f['A_max_rel_err']:.2f} % |")
    return "\n".join(lines) + "\n"


def replace_section(text, tag, body):
    begin, end = f"<!-- BEGIN {tag} (written by bem.py) -->", f"<!-- END {tag} -->"
    if begin in text and end in text:
        pre, rest = text.split(begin, 1)
        _, post = rest.split(end, 1)
        return pre + begin + "\n" + body + end + post
    return text + "\n" + begin + "\n" + body + end + "\n"


def convergence(cfg, bodies):
    env = cfg["environment"]
    conv = cfg["convergence"]
    omegas = conv["omegas_rad_s"]
    factors = conv["panel_size_factors"]
    result = {}
    for name in bodies:
        spec = body_spec(cfg, name)
        runs = []
        for f in factors:
            bd = build_body(name, spec, env, size_factor=f)
            t0 = time.time()
            res = solve(bd, env, omegas, [0.0, 90.0], with_inf=False)
            dt = time.time() - t0
            print(f"[{name}] factor {f}: {bd['info']['panels_total']} panels, {dt:.0f} s", flush=True)
            runs.append({"factor": f, "panels": bd["info"]["panels_total"],
                         "A": res["A"], "B": res["B"],
                         # heading 0 for surge, heave, pitch; 90 deg for roll
                         "F": np.where(np.arange(6) == 3, res["FK"][:, 1, :] + res["DF"][:, 1, :],
                                       res["FK"][:, 0, :] + res["DF"][:, 0, :])})
        finest = runs[-1]
        rows = []
        for r in runs[:-1]:
            row = {"factor": r["factor"], "panels": r["panels"]}
            for k in (0, 2, 3, 4):
                a = np.abs(r["A"][:, k, k] - finest["A"][:, k, k]) / np.max(np.abs(finest["A"][:, k, k]))
                b = np.abs(r["B"][:, k, k] - finest["B"][:, k, k]) / np.max(np.abs(finest["B"][:, k, k]))
                fe = np.abs(np.abs(r["F"][:, k]) - np.abs(finest["F"][:, k])) / np.max(np.abs(finest["F"][:, k]))
                row[DOFS[k]] = {"A_rel": a, "B_rel_to_max": b, "F_rel_to_max": fe}
            rows.append(row)
        result[name] = {"omegas_rad_s": omegas,
                        "runs": [{"factor": r["factor"], "panels": r["panels"]} for r in runs],
                        "relative_change_vs_finest": rows}
    path = HERE / "coefficients" / "convergence.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    old.update(rnd(result))
    write_json(path, old)
    return old


def convergence_table(conv):
    lines = ["| body | panels (factor) vs finest | DOF | max change A / max A | max change B / max B | max change abs(F) / max abs(F) |",
             "|---|---|---|---|---|---|"]
    for name, c in conv.items():
        fin = c["runs"][-1]
        for row in c["relative_change_vs_finest"]:
            for dof in ("Surge", "Heave", "Roll", "Pitch"):
                v = row[dof]
                lines.append(f"| {name} | {row['panels']} ({row['factor']}) vs {fin['panels']} ({fin['factor']}) | {dof} | "
                             f"{100 * max(v['A_rel']):.2f} % | {100 * max(v['B_rel_to_max']):.2f} % | "
                             f"{100 * max(v['F_rel_to_max']):.2f} % |")
    omegas = next(iter(conv.values()))["omegas_rad_s"]
    lines.append(f"\nFrequencies: {omegas} rad/s; excitation at heading 0 (roll: 90 deg); maxima over "
                 "those frequencies; finest mesh = smallest panel-size factor. Per-frequency values "
                 "in coefficients/convergence.json.")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(HERE / "config.json"))
    ap.add_argument("--bodies", nargs="*", help="subset of the config's bodies")
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--no-card", action="store_true", help="do not rewrite CARD.md's tables")
    ap.add_argument("--refit", action="store_true",
                    help="only redo the state-space fits, RAOs and card from the written files")
    args = ap.parse_args()
    cfg = json.loads(Path(args.config).read_text())
    bodies = args.bodies or list(cfg["bodies"])
    card = HERE / "CARD.md"
    t_start = time.time()
    if args.convergence:
        conv = convergence(cfg, bodies)
        if not args.no_card and card.exists():
            card.write_text(replace_section(card.read_text(), "CONVERGENCE", convergence_table(conv)))
        print(f"convergence done in {time.time() - t_start:.0f} s")
        return
    timings = {}
    for name in bodies:
        if args.refit:
            refit(cfg, name)
        else:
            _, timings[name] = run_body(name, cfg)
    raos_and_periods(cfg)
    total = time.time() - t_start
    print(f"total {total:.0f} s")
    if not args.no_card and card.exists():
        card.write_text(replace_section(card.read_text(), "TABLES", card_tables(cfg, timings)))


if __name__ == "__main__":
    main()
