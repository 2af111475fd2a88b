//! The sampled irregular sea against the formulas it is sampled from, written out here
//! independently of `waves.rs` (DNV-RP-C205 §3.5.5 for the spectra, the Longuet-Higgins
//! `cos^{2s}` spreading function):
//!
//! ```text
//! S_PM(ω) = 5/16 Hs² ωp⁴ ω⁻⁵ exp(−5/4 (ω/ωp)⁻⁴)                    (m² s)
//! S_J(ω)  = (1 − 0.287 ln γ) S_PM(ω) γ^r,  r = exp(−(ω − ωp)² / (2 σ² ωp²)),
//!           σ = 0.07 for ω ≤ ωp, 0.09 above
//! D(Δβ)   ∝ cos^{2s}(Δβ / 2) on (−π, π]
//! ```
//!
//! The amplitudes are rescaled so that `4 √m0 = Hs` exactly, so `Hs` alone says nothing
//! about the shape: these tests check how the variance is spread over frequency and
//! direction. Each was checked to fail on a broken sampler: a flat spectrum, `ω⁻⁴` instead
//! of `ω⁻⁵`, a peak at 1.05 ωp, `γ^{r²}` or `√(γ^r)` instead of `γ^r`, σ = 0.07 on both
//! sides of the peak, a spreading exponent `s` instead of `2s`, uniform directions.

use std::f64::consts::{PI, TAU};

use lagoon_engine::rng::RngStreams;
use lagoon_engine::waves::{Spectrum, WaveComponent, WaveSpec, Wavefield};

/// Most components a spec accepts: the finest frequency sampling, 0.005 ωp per bin.
const N: usize = 512;
/// The sampled frequency range, in units of ωp.
const RANGE: [f64; 2] = [0.5, 3.0];

/// Pierson–Moskowitz density (m² s) at `omega` (rad/s) for `hs` (m) and peak `wp` (rad/s).
fn s_pm(omega: f64, hs: f64, wp: f64) -> f64 {
    5.0 / 16.0 * hs * hs * wp.powi(4) * omega.powi(-5) * (-1.25 * (omega / wp).powi(-4)).exp()
}

/// JONSWAP peak-enhancement exponent `r(ω)` (dimensionless).
fn jonswap_r(omega: f64, wp: f64) -> f64 {
    let sigma = if omega <= wp { 0.07 } else { 0.09 };
    (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp()
}

/// JONSWAP density (m² s); `gamma = 1` is Pierson–Moskowitz.
fn s_jonswap(omega: f64, hs: f64, wp: f64, gamma: f64) -> f64 {
    (1.0 - 0.287 * gamma.ln()) * s_pm(omega, hs, wp) * gamma.powf(jonswap_r(omega, wp))
}

/// `∫_a^b f` by composite Simpson on 2000 panels.
fn integral(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 2000;
    let h = (b - a) / f64::from(n);
    let inner: f64 = (1..n)
        .map(|i| f(a + h * f64::from(i)) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + inner + f(b)) * h / 3.0
}

fn irregular(tp_s: f32, direction_deg: f32, spreading_s: f32, spectrum: Spectrum) -> WaveSpec {
    WaveSpec::Irregular {
        hs_m: 0.4,
        tp_s,
        direction_deg,
        spreading_s,
        components: N,
        spectrum,
    }
}

fn sample(spec: &WaveSpec, seed: u64) -> Vec<WaveComponent> {
    spec.validate().unwrap();
    Wavefield::from_spec(spec, 50.0, &mut RngStreams::new(seed).stream("waves"))
        .components()
        .to_vec()
}

/// Variance `a²/2` of a component (m²).
fn variance(c: &WaveComponent) -> f64 {
    f64::from(c.amplitude_m).powi(2) / 2.0
}

/// Checks the share of the variance in each of eight equal frequency bands of the sampled
/// range (64 component bins each) against the analytic `∫ S dω` over the band divided by
/// `∫ S dω` over the range.
fn check_band_variance(tp_s: f32, spectrum: Spectrum, density: impl Fn(f64) -> f64) {
    let wp = TAU / f64::from(tp_s);
    let comps = sample(&irregular(tp_s, 0.0, 10.0, spectrum), 7);
    assert_eq!(comps.len(), N);
    let total: f64 = comps.iter().map(variance).sum();
    let (lo, hi) = (RANGE[0] * wp, RANGE[1] * wp);
    let analytic_total = integral(&density, lo, hi);
    let bands = 8;
    let per_band = N / bands;
    let width = (hi - lo) / bands as f64;
    for b in 0..bands {
        let (a, z) = (lo + width * b as f64, lo + width * (b + 1) as f64);
        let members = &comps[b * per_band..(b + 1) * per_band];
        assert!(
            members
                .iter()
                .all(|c| (a - 1e-5..=z + 1e-5).contains(&f64::from(c.omega_rad_s)))
        );
        let sampled = members.iter().map(variance).sum::<f64>() / total;
        let expected = integral(&density, a, z) / analytic_total;
        // One random frequency in each of 64 bins of 0.005 ωp: the quadrature error is
        // well below 1 % of a band's share.
        assert!(
            (sampled - expected).abs() <= 0.01 * expected + 1e-4,
            "{spectrum:?} Tp {tp_s} s, band [{:.3}, {:.3}] ωp: variance share {sampled:.5}, \
             analytic {expected:.5}",
            a / wp,
            z / wp
        );
    }
}

#[test]
fn jonswap_variance_per_band_follows_the_analytic_spectrum() {
    for tp in [2.5, 6.0] {
        check_band_variance(tp, Spectrum::Jonswap { gamma: 3.3 }, |w| {
            s_jonswap(w, 0.4, TAU / f64::from(tp), 3.3)
        });
    }
}

#[test]
fn pierson_moskowitz_variance_per_band_follows_the_analytic_spectrum() {
    for tp in [2.5, 6.0] {
        check_band_variance(tp, Spectrum::PiersonMoskowitz, |w| {
            s_pm(w, 0.4, TAU / f64::from(tp))
        });
    }
}

/// The component frequencies: one per equal-width bin of the sampled range, in order.
#[test]
fn one_frequency_per_bin_of_the_sampled_range() {
    let tp = 3.0;
    let wp = TAU / tp;
    let bin = (RANGE[1] - RANGE[0]) * wp / N as f64;
    let comps = sample(
        &irregular(tp as f32, 0.0, 10.0, Spectrum::PiersonMoskowitz),
        3,
    );
    for (i, c) in comps.iter().enumerate() {
        let lo = RANGE[0] * wp + bin * i as f64;
        let w = f64::from(c.omega_rad_s);
        assert!(
            w >= lo - 1e-5 && w <= lo + bin + 1e-5,
            "component {i}: ω {w} outside its bin [{lo}, {}]",
            lo + bin
        );
    }
}

/// The density estimate `a²/(2 Δω)` is largest in the bin holding `ωp = 2π / Tp`.
#[test]
fn spectral_peak_is_at_the_peak_period() {
    for (tp, spectrum) in [
        (2.5f32, Spectrum::Jonswap { gamma: 3.3 }),
        (6.0, Spectrum::Jonswap { gamma: 2.0 }),
        (4.0, Spectrum::PiersonMoskowitz),
    ] {
        let wp = TAU / f64::from(tp);
        let bin = (RANGE[1] - RANGE[0]) * wp / N as f64;
        let comps = sample(&irregular(tp, 0.0, 10.0, spectrum), 11);
        let peak = comps
            .iter()
            .max_by(|a, b| variance(a).total_cmp(&variance(b)))
            .unwrap();
        let w = f64::from(peak.omega_rad_s);
        // PM is flat at its peak (S'' small): allow a few bins either side there.
        let bins = if matches!(spectrum, Spectrum::PiersonMoskowitz) {
            8.0
        } else {
            2.0
        };
        assert!(
            (w - wp).abs() <= bins * bin,
            "{spectrum:?} Tp {tp} s: peak at {w:.4} rad/s, ωp {wp:.4} rad/s"
        );
    }
}

/// Same seed, same frequencies: the JONSWAP/PM ratio of the variance of each component is
/// `γ^{r(ω)}` up to one constant (the Hs normalisation), so dividing by the ratio far from
/// the peak (where `r ≈ 0`) gives `γ^{r(ω)}` itself, ≈ γ at the peak.
#[test]
fn peak_enhancement_of_gamma_3_3_over_pierson_moskowitz() {
    let (tp, gamma) = (3.0f32, 3.3f64);
    let wp = TAU / f64::from(tp);
    let pm = sample(
        &irregular(tp, 0.0, 10.0, Spectrum::Jonswap { gamma: 1.0 }),
        5,
    );
    let j = sample(
        &irregular(
            tp,
            0.0,
            10.0,
            Spectrum::Jonswap {
                gamma: gamma as f32,
            },
        ),
        5,
    );
    let pm_named = sample(&irregular(tp, 0.0, 10.0, Spectrum::PiersonMoskowitz), 5);
    assert_eq!(pm, pm_named, "JONSWAP with γ = 1 is Pierson–Moskowitz");
    let ratio = |i: usize| {
        assert_eq!(j[i].omega_rad_s, pm[i].omega_rad_s);
        variance(&j[i]) / variance(&pm[i])
    };
    let far = N - 1;
    assert!(jonswap_r(f64::from(pm[far].omega_rad_s), wp) < 1e-30);
    for (i, c) in pm.iter().enumerate() {
        let w = f64::from(c.omega_rad_s);
        let expected = gamma.powf(jonswap_r(w, wp));
        let got = ratio(i) / ratio(far);
        assert!(
            (got - expected).abs() <= 1e-4 * expected,
            "component {i} at {:.3} ωp: enhancement {got:.5}, γ^r {expected:.5}",
            w / wp
        );
    }
    let peak = (0..N)
        .min_by(|&a, &b| {
            let d = |i: usize| (f64::from(pm[i].omega_rad_s) - wp).abs();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let enhancement = ratio(peak) / ratio(far);
    assert!(
        (enhancement - gamma).abs() < 0.02 * gamma,
        "peak enhancement {enhancement}, γ {gamma}"
    );
}

/// Circular moments `E[cos nΔ]` of `cos^{2s}(Δ/2)`: `Γ(s+1)² / (Γ(s+1+n) Γ(s+1−n))`,
/// i.e. `s/(s+1)` for n = 1 and `s(s−1)/((s+1)(s+2))` for n = 2.
fn spreading_moments(s: f64) -> [f64; 2] {
    [s / (s + 1.0), s * (s - 1.0) / ((s + 1.0) * (s + 2.0))]
}

/// Variance-weighted circular mean direction (rad), mean resultant length and second
/// moment `E[cos 2(β − β̄)]` of the components of several seeds.
fn direction_moments(spec: &WaveSpec, seeds: u64) -> (f64, f64, f64) {
    let comps: Vec<WaveComponent> = (0..seeds).flat_map(|seed| sample(spec, seed)).collect();
    let w: f64 = comps.iter().map(variance).sum();
    let moment = |f: &dyn Fn(f64) -> f64| {
        comps
            .iter()
            .map(|c| variance(c) * f(f64::from(c.direction_rad)))
            .sum::<f64>()
            / w
    };
    let (c, s) = (moment(&|b| b.cos()), moment(&|b| b.sin()));
    let mean = s.atan2(c);
    (mean, c.hypot(s), moment(&|b| (2.0 * (b - mean)).cos()))
}

#[test]
fn directional_spreading_follows_cos_2s_of_half_the_angle() {
    // 170° puts the spread across ±π, where directions wrap.
    let mean_deg = 170.0f32;
    for s in [2.0f32, 10.0, 40.0] {
        let spec = irregular(3.0, mean_deg, s, Spectrum::Jonswap { gamma: 3.3 });
        let (mean, r1, r2) = direction_moments(&spec, 32);
        let [e1, e2] = spreading_moments(f64::from(s));
        let off = (mean - f64::from(mean_deg).to_radians() + PI).rem_euclid(TAU) - PI;
        let spread = (2.0 * (1.0 - r1)).sqrt();
        let expected_spread = (2.0 * (1.0 - e1)).sqrt();
        println!(
            "s {s}: mean off by {:.2}°, R {r1:.4} (analytic {e1:.4}), E[cos 2Δ] {r2:.4} \
             (analytic {e2:.4}), circular spread {:.2}° (analytic {:.2}°)",
            off.to_degrees(),
            spread.to_degrees(),
            expected_spread.to_degrees()
        );
        assert!(
            off.abs() < 1f64.to_radians(),
            "s {s}: mean direction off by {off} rad"
        );
        assert!((r1 - e1).abs() < 0.02, "s {s}: R {r1}, analytic {e1}");
        assert!(
            (r2 - e2).abs() < 0.03,
            "s {s}: E[cos 2Δ] {r2}, analytic {e2}"
        );
        assert!(
            (spread - expected_spread).abs() < 0.05 * expected_spread,
            "s {s}: circular spread {spread} rad, analytic {expected_spread} rad"
        );
    }
}

#[test]
fn long_crested_sea_travels_in_the_mean_direction() {
    let comps = sample(&irregular(3.0, -30.0, 0.0, Spectrum::PiersonMoskowitz), 1);
    let expected = (-30.0f64).to_radians().rem_euclid(TAU);
    for c in comps {
        assert!((f64::from(c.direction_rad) - expected).abs() < 1e-6);
    }
}
