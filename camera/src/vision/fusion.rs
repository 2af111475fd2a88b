//! Measurement variances and the fusion of the hue and detector measurements (thesis
//! eqs 2.14–2.19). Coordinates are normalised upright image coordinates ([−1, 1], y down).

use super::ekf::Measurement;

/// Detector variance `ζ_nn` on both axes (eq. 2.14).
pub const DETECTOR_VARIANCE: f64 = 0.075;

/// Hue variance on both axes, growing with distance: `ζ_hue = (1.2 − e_y) / 2`, so
/// 0.1 at the bottom edge (`e_y = 1`, near) and 1.1 at the top (`e_y = −1`, far) (eq. 2.15).
/// `e_y` is clamped to [−1, 1].
pub fn hue_variance(e_y: f64) -> f64 {
    (1.2 - e_y.clamp(-1.0, 1.0)) / 2.0
}

/// A hue measurement at `e` with its distance-dependent variance.
pub fn hue_measurement(e: [f64; 2]) -> Measurement {
    let v = hue_variance(e[1]);
    Measurement {
        e,
        variance: [v, v],
    }
}

/// A detector measurement at `e` with the constant variance [`DETECTOR_VARIANCE`].
pub fn detector_measurement(e: [f64; 2]) -> Measurement {
    Measurement {
        e,
        variance: [DETECTOR_VARIANCE; 2],
    }
}

/// Fuses the two sources per axis (eqs 2.16–2.19):
/// `e = (ζ_hue e_nn + ζ_nn e_hue) / (ζ_hue + ζ_nn)`, `ζ = ζ_hue ζ_nn / (ζ_hue + ζ_nn)`.
/// With one source only, that source's value and variance; with none, `None`.
pub fn fuse(hue: Option<&Measurement>, detector: Option<&Measurement>) -> Option<Measurement> {
    match (hue, detector) {
        (None, None) => None,
        (Some(one), None) | (None, Some(one)) => Some(*one),
        (Some(h), Some(n)) => {
            let axis = |i: usize| {
                let (zh, zn) = (h.variance[i], n.variance[i]);
                ((zh * n.e[i] + zn * h.e[i]) / (zh + zn), zh * zn / (zh + zn))
            };
            let ((ex, zx), (ey, zy)) = (axis(0), axis(1));
            Some(Measurement {
                e: [ex, ey],
                variance: [zx, zy],
            })
        }
    }
}
