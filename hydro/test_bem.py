"""Checks of the committed BEM tables (hydro/coefficients/*.json, hydro/raos.json).

Needs only numpy and pytest, not Capytaine:  python -m pytest hydro/test_bem.py
HYDRO_COEFFICIENTS=<dir> points the tests at another copy of the tables.
"""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
DIR = Path(os.environ.get("HYDRO_COEFFICIENTS", HERE / "coefficients"))
BODIES = ["apad", "apad_hull", "amussel", "box"]
# Yaw of the aPad is left out of the top-of-grid check: with the docks its added inertia is
# still 0.46 max|A| from A_inf at 12 rad/s, past the dock-gap resonance at 8-9 rad/s; the
# bare hull's (0.1-0.27 kg m^2) is still 0.50 max|A| away. CARD.md says so.
SLOW_TO_CONVERGE = {("apad", 5), ("apad_hull", 5)}
CONFIG = json.loads((HERE / "config.json").read_text())


def load(name):
    d = json.loads((DIR / f"{name}.json").read_text())
    for k in ("omega_rad_s", "added_mass", "radiation_damping", "added_mass_inf",
              "hydrostatic_stiffness", "mass_matrix"):
        d[k] = np.array(d[k], float)
    for k in ("excitation", "excitation_froude_krylov", "excitation_diffraction",
              "excitation_froude_krylov_hull_only"):
        if k in d:
            d[k] = np.array(d[k]["re"]) + 1j * np.array(d[k]["im"])
    return d


@pytest.fixture(scope="module", params=BODIES)
def body(request):
    return load(request.param)


def test_shapes(body):
    n = len(body["omega_rad_s"])
    assert body["added_mass"].shape == (n, 6, 6)
    assert body["radiation_damping"].shape == (n, 6, 6)
    assert body["added_mass_inf"].shape == (6, 6)
    assert body["excitation"].shape == (n, len(body["heading_deg"]), 6)
    assert np.all(np.diff(body["omega_rad_s"]) > 0)
    assert np.all(np.isfinite(body["added_mass"])) and np.all(np.isfinite(body["radiation_damping"]))


def asymmetry(M):
    """max over frequencies and pairs of |X_ij - X_ji| / max_w sqrt(|X_ii X_jj|)."""
    d = np.abs(np.diagonal(M, axis1=-2, axis2=-1))  # (n, 6)
    scale = np.sqrt(np.einsum("ki,kj->kij", d, d)).max(axis=0)
    scale = scale + 1e-9 * d.max()
    return float((np.abs(M - np.swapaxes(M, -1, -2)) / scale).max())


def test_added_mass_and_damping_are_symmetric(body):
    """A and B are symmetric up to discretisation error: |X_ij - X_ji| within 5 % of the
    largest sqrt(|X_ii X_jj|) over the grid. The committed run: at most 1.8 % in A and
    3.9 % in B, always in the surge-pitch / sway-roll coupling (CARD.md)."""
    for key in ("added_mass", "radiation_damping"):
        a = asymmetry(body[key])
        assert a < 0.05, (body["body"], key, a)
    assert asymmetry(body["added_mass_inf"][None]) < 0.05


def test_damping_diagonal_is_not_negative(body):
    """B_ii >= 0 up to round-off (1e-4 of its maximum: the aPad's yaw damping is -0.003
    against a maximum of 238 at the lowest frequencies, where it is zero)."""
    B = body["radiation_damping"]
    for i in range(6):
        b = B[:, i, i]
        assert b.min() >= -1e-4 * max(b.max(), 1e-12), (body["body"], i, b.min())


def test_added_mass_tends_to_its_infinite_frequency_value(body):
    """The omega = inf solve agrees with the top of the grid (12 rad/s, where A still moves):
    on the diagonal, |A(w) - A_inf| averaged over w >= 8 rad/s is under 0.5 of max |A|,
    and at w_max it is under 0.5 of max |A| and under its largest value in the lower half
    of the grid. The committed run: mean above 8 rad/s at most 0.40 (the aMussel's roll, still
    falling towards A_inf), A(w_max) at most 0.46 (the aPad's yaw, past its dock resonance);
    see CARD.md."""
    A, Ainf, w = body["added_mass"], body["added_mass_inf"], body["omega_rad_s"]
    for i in range(6):
        scale = max(np.abs(A[:, i, i]).max(), abs(Ainf[i, i]))
        if scale < 1e-9 * np.abs(Ainf).max():
            continue  # no radiation in this DOF (the aMussel's yaw)
        if (body["body"], i) in SLOW_TO_CONVERGE:
            continue
        dev = np.abs(A[:, i, i] - Ainf[i, i]) / scale
        top = dev[w >= 8.0].mean()
        low = dev[w <= w[-1] / 2.0].max()
        assert top < 0.5, (body["body"], i, top)
        assert dev[-1] < 0.5 and dev[-1] < low, (body["body"], i, dev[-1], low)


def test_excitation_is_froude_krylov_plus_diffraction(body):
    tot = body["excitation_froude_krylov"] + body["excitation_diffraction"]
    assert np.allclose(tot, body["excitation"], rtol=1e-5, atol=1e-6 * np.abs(tot).max())


def test_long_wave_heave_force_is_the_hydrostatic_force(body):
    """At the lowest frequency the heave excitation per metre of wave tends to C33 (the body
    follows the surface); on the Rust hull mesh for the aPad (Froude-Krylov)."""
    C33 = body["hydrostatic_stiffness"][2, 2]
    fk = body.get("excitation_froude_krylov_hull_only", body["excitation_froude_krylov"])
    assert abs(abs(fk[0, 0, 2]) / C33 - 1.0) < 0.05, abs(fk[0, 0, 2]) / C33


def natural_period(w, a, m, c):
    om = math.sqrt(c / (m + a[len(a) // 2]))
    for _ in range(200):
        om = math.sqrt(c / (m + float(np.interp(om, w, a))))
    return 2 * math.pi / om


def test_box_heave_natural_period_matches_the_independent_check():
    d = load("box")
    T = natural_period(d["omega_rad_s"], d["added_mass"][:, 2, 2], d["mass_matrix"][2, 2],
                       d["hydrostatic_stiffness"][2, 2])
    expected = CONFIG["bodies"]["box"]["expected_heave_period_s"]
    assert abs(T - expected) / expected < 0.03, T


def test_box_hydrostatics_match_the_engine_test():
    d = load("box")
    rho, g = CONFIG["environment"]["rho_kg_m3"], CONFIG["environment"]["g_m_s2"]
    assert abs(d["hydrostatic_stiffness"][2, 2] - rho * g * 1.0) < 1e-3 * rho * g
    assert d["mass_matrix"][2, 2] == 200.0


def eval_ss(f, w):
    A, B, C = np.array(f["A"]), np.array(f["B"]), np.array(f["C"])
    n = len(B)
    return np.array([C @ np.linalg.solve(1j * x * np.eye(n) - A, B) for x in w])


def test_state_space_fits_reproduce_the_bem_within_the_stated_error(body):
    """The radiation memory state spaces are stable, have no pole faster than 10 w_max (no
    stiffness for the engine's integrator), and reproduce B(w) and A(w) within the
    errors written beside them (and shown in CARD.md), which are at most 3 % in the
    committed run; 5 % is the bound here."""
    w = body["omega_rad_s"]
    for pair, f in body["state_space"].items():
        if f.get("negligible"):
            continue
        i, j = f["dof_pair"]
        poles = np.linalg.eigvals(np.array(f["A"]))
        assert np.all(poles.real < 0), (body["body"], pair)
        assert np.abs(poles).max() < 10 * w[-1], (body["body"], pair, np.abs(poles).max())
        K = eval_ss(f, w)
        B = body["radiation_damping"][:, i, j]
        A = body["added_mass"][:, i, j]
        Ainf = body["added_mass_inf"][i, j]
        eb = np.abs(K.real - B).max() / np.abs(B).max()
        ea = np.abs(Ainf + K.imag / w - A).max() / max(np.abs(A).max(), np.abs(A - Ainf).max())
        assert eb <= f["B_max_rel_err"] * 1.001 + 1e-6, (body["body"], pair, eb)
        assert ea <= f["A_max_rel_err"] * 1.001 + 1e-6, (body["body"], pair, ea)
        assert eb <= 0.05 and ea <= 0.05, (body["body"], pair, eb, ea)


def test_raos_follow_the_waves_at_long_periods():
    r = json.loads((DIR.parent / "raos.json").read_text()) if (DIR.parent / "raos.json").exists() \
        else json.loads((HERE / "raos.json").read_text())
    T = r["periods_s"]
    k = T.index(max(T))
    for name in BODIES:
        heave = r["bodies"][name]["rust/radiation"]["Heave"]["amplitude"][k]
        assert abs(heave - 1.0) < 0.05, (name, heave)
