//! The aMussel's GPS: a fix only on the surface, whose error shrinks while it stays there
//! (SPEC §1, thesis §2.6.2: > 20 m at first, < 10 m after ≈ 10 min).
//!
//! Error magnitude `e(t) = e_∞ + (e_0 − e_∞) exp(−t / τ)` with `t` the time since the fix
//! started (since surfacing); its direction random-walks; white jitter is added per fix.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use lagoon_engine::rng::StreamRng;

/// GPS error model parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GpsParams {
    /// Error at the first fix (m). *assumed*, SPEC: > 20 m.
    pub initial_error_m: f32,
    /// Error after a long time on the surface (m). *assumed*
    pub final_error_m: f32,
    /// Time constant of the improvement (s). *assumed*: 6 m after 10 min.
    pub time_constant_s: f32,
    /// White jitter per fix, per axis (m). *assumed*
    pub jitter_std_m: f32,
    /// Random-walk rate of the error direction (rad/√s). *assumed*
    pub direction_walk_rad: f32,
}

impl Default for GpsParams {
    fn default() -> Self {
        Self {
            initial_error_m: 25.0,
            final_error_m: 3.0,
            time_constant_s: 300.0,
            jitter_std_m: 0.5,
            direction_walk_rad: 0.02,
        }
    }
}

/// One aMussel's GPS receiver.
#[derive(Clone, Debug)]
pub struct SurfaceGps {
    params: GpsParams,
    rng: StreamRng,
    on_surface_s: f32,
    direction_rad: f32,
    last_fix: Option<[f32; 2]>,
}

impl SurfaceGps {
    /// A receiver drawing from `rng`.
    pub fn new(params: GpsParams, mut rng: StreamRng) -> Self {
        let direction_rad = rng.random_range(0.0..std::f32::consts::TAU);
        Self {
            params,
            rng,
            on_surface_s: 0.0,
            direction_rad,
            last_fix: None,
        }
    }

    /// Error magnitude after `t_s` on the surface (m), without jitter.
    pub fn error_envelope_m(&self, t_s: f32) -> f32 {
        let p = &self.params;
        p.final_error_m + (p.initial_error_m - p.final_error_m) * (-t_s / p.time_constant_s).exp()
    }

    /// The last fix (m, world), kept while submerged.
    pub fn last_fix(&self) -> Option<[f32; 2]> {
        self.last_fix
    }

    /// Time spent on the surface since the fix started (s).
    pub fn on_surface_s(&self) -> f32 {
        self.on_surface_s
    }

    /// Advances by `dt_s`; on the surface returns a fix of the true position `truth` (m).
    /// Submerging loses the fix; the next surfacing starts again at the initial error.
    pub fn step(&mut self, truth: [f32; 2], surfaced: bool, dt_s: f32) -> Option<[f32; 2]> {
        if !surfaced {
            self.on_surface_s = 0.0;
            return None;
        }
        self.on_surface_s += dt_s;
        let walk: f32 = StandardNormal.sample(&mut self.rng);
        self.direction_rad += self.params.direction_walk_rad * dt_s.sqrt() * walk;
        let e = self.error_envelope_m(self.on_surface_s);
        let (jx, jy): (f32, f32) = (
            StandardNormal.sample(&mut self.rng),
            StandardNormal.sample(&mut self.rng),
        );
        let (s, c) = self.direction_rad.sin_cos();
        let fix = [
            truth[0] + e * c + self.params.jitter_std_m * jx,
            truth[1] + e * s + self.params.jitter_std_m * jy,
        ];
        self.last_fix = Some(fix);
        Some(fix)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lagoon_engine::rng::RngStreams;

    #[test]
    fn error_is_large_at_first_and_small_after_ten_minutes() {
        let mut gps = SurfaceGps::new(GpsParams::default(), RngStreams::new(3).stream("gps.0"));
        let err = |f: [f32; 2]| (f[0] - 5.0).hypot(f[1] + 2.0);
        let first = gps.step([5.0, -2.0], true, 1.0).map(err);
        assert!(first.is_some_and(|e| e > 20.0), "{first:?}");
        let mut last = None;
        for _ in 0..600 {
            last = gps.step([5.0, -2.0], true, 1.0).map(err);
        }
        assert!(last.is_some_and(|e| e < 10.0), "{last:?}");
        assert!(gps.step([5.0, -2.0], false, 1.0).is_none());
        assert!(
            gps.step([5.0, -2.0], true, 1.0)
                .map(err)
                .is_some_and(|e| e > 20.0)
        );
    }
}
