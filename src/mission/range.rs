//! The aPad's own range estimate for the shore charger's rule: how fast its pack drains
//! while it moves, from its own gauge, how fast its transits go, from its own navigation
//! estimate, and whether a leg and the way on to the charger fit in what the gauge reads
//! less a reserve.
//!
//! The rate is what its transits have cost lately (hotel loads and thrusters: the pack does
//! not feed the coils, whose aMussels charge at the time scale θ, as the thesis' simulated
//! aMussels did), so a damaged thruster pushing at its limit shows in it; the speed is what
//! its transits have made good lately, so a damaged thruster that slows it lengthens every
//! leg it prices.

/// Moving time logged before the estimate is used (s).
pub const MIN_LOGGED_S: f64 = 30.0;

/// Time constant of the rate's exponential average over moving time (s): long enough to
/// smooth a docking manoeuvre, short enough to see a fault within a leg.
pub const DRAIN_TAU_S: f64 = 300.0;

/// The pack's drain while the aPad moves, from its own gauge, and the speed its transits
/// make good, from its own navigation estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrainLog {
    /// The drain (state of charge per second of moving).
    rate: Average,
    /// The drain on transits alone (state of charge per second): thrusters held at the
    /// transit speed draw more than a loiter's or a docking's short pushes.
    transit_rate: Average,
    /// Speed over ground on transits (m/s).
    speed: Average,
}

/// An exponential average over logged time, time constant [`DRAIN_TAU_S`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Average {
    value: f64,
    /// Time logged (s).
    logged_s: f64,
}

impl Average {
    fn log(&mut self, dt_s: f64, sample: f64) {
        if dt_s <= 0.0 {
            return;
        }
        let weight = if self.logged_s == 0.0 {
            1.0
        } else {
            (dt_s / DRAIN_TAU_S).min(1.0)
        };
        self.value += weight * (sample - self.value);
        self.logged_s += dt_s;
    }

    /// The average, once [`MIN_LOGGED_S`] is logged.
    fn get(&self) -> Option<f64> {
        (self.logged_s >= MIN_LOGGED_S).then_some(self.value)
    }
}

impl DrainLog {
    /// Logs `moving_s` seconds of moving over which the gauge fell by `dropped` (a rise,
    /// e.g. on a charger, logs as no drain).
    pub fn log(&mut self, moving_s: f64, dropped: f64) {
        if moving_s > 0.0 {
            self.rate.log(moving_s, dropped.max(0.0) / moving_s);
        }
    }

    /// Logs `moving_s` seconds of a transit over which its estimate moved `metres` and its
    /// gauge fell by `dropped` (as [`Self::log`], which it does not replace).
    pub fn log_transit(&mut self, moving_s: f64, metres: f64, dropped: f64) {
        if moving_s > 0.0 {
            self.speed.log(moving_s, metres / moving_s);
            self.transit_rate.log(moving_s, dropped.max(0.0) / moving_s);
        }
    }

    /// The drain of a leg (state of charge per second): the transits', once
    /// [`MIN_LOGGED_S`] of them is logged, else that of all moving, once that much is.
    pub fn rate_per_s(&self) -> Option<f64> {
        self.transit_rate.get().or(self.rate.get())
    }

    /// How long a leg of `metres` takes (s): at the speed its transits have made good
    /// lately, once [`MIN_LOGGED_S`] of transit is logged, and never faster than
    /// `planned_m_s`, the speed it is sent at.
    pub fn leg_s(&self, metres: f64, planned_m_s: f64) -> f64 {
        let speed = self.speed.get().map_or(planned_m_s, |v| v.min(planned_m_s));
        metres / speed
    }
}

/// Whether moving for `leg_s` seconds at `rate_per_s` would leave the gauge's `charge` below
/// `reserve`; never without a rate.
pub fn short_of_range(charge: f64, rate_per_s: Option<f64>, leg_s: f64, reserve: f64) -> bool {
    rate_per_s.is_some_and(|r| charge - r * leg_s < reserve)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_waits_for_half_a_minute_then_follows_the_gauge() {
        let mut d = DrainLog::default();
        for _ in 0..299 {
            d.log(0.1, 1e-5);
        }
        assert_eq!(d.rate_per_s(), None, "29.9 s logged");
        d.log(0.1, 1e-5);
        let r = d.rate_per_s().expect("30 s logged");
        assert!((r - 1e-4).abs() < 1e-12, "{r}");
        // A rise (plugged in) logs as no drain, and moves the average towards it.
        d.log(3.0, -0.01);
        let after = d.rate_per_s().unwrap();
        assert!((after - 1e-4 * (1.0 - 0.01)).abs() < 1e-12, "{after}");
        // Standing still logs nothing.
        d.log(0.0, 0.5);
        assert_eq!(d.rate_per_s(), Some(after));
    }

    #[test]
    fn a_fault_that_doubles_the_drain_shows_within_a_leg() {
        let mut d = DrainLog::default();
        for _ in 0..6000 {
            d.log(0.1, 1e-5);
        }
        for _ in 0..3000 {
            d.log(0.1, 2e-5);
        }
        // 300 s after the change: 1 - 1/e of the way.
        let r = d.rate_per_s().unwrap();
        assert!((r - 1e-4 * (2.0 - (-1.0f64).exp())).abs() < 2e-7, "{r}");
    }

    #[test]
    fn a_leg_takes_as_long_as_the_transits_have_lately_gone() {
        let mut d = DrainLog::default();
        assert_eq!(
            d.leg_s(30.0, 0.3),
            100.0,
            "nothing logged: the planned speed"
        );
        for _ in 0..600 {
            d.log_transit(0.1, 0.03, 0.0);
        }
        assert_eq!(d.leg_s(30.0, 0.2), 150.0, "never faster than it is sent");
        // Thrusters damaged: its transits make a tenth of the speed from now on.
        for _ in 0..30_000 {
            d.log_transit(0.1, 0.003, 0.0);
        }
        let slow = d.leg_s(30.0, 0.3);
        assert!((slow - 1000.0).abs() < 1.0, "{slow}");
    }

    #[test]
    fn a_leg_drains_at_the_transits_rate_once_known() {
        let mut d = DrainLog::default();
        for _ in 0..600 {
            d.log(0.1, 1e-5);
        }
        assert_eq!(d.rate_per_s(), Some(1e-4), "no transit yet: all moving");
        for _ in 0..400 {
            d.log(0.1, 3e-5);
            d.log_transit(0.1, 0.03, 3e-5);
        }
        let r = d.rate_per_s().unwrap();
        assert!((r - 3e-4).abs() < 1e-12, "{r}");
    }

    #[test]
    fn a_leg_is_short_of_range_when_it_would_end_below_the_reserve() {
        // 1e-4 per s over 500 s uses 0.05.
        assert!(!short_of_range(0.16, Some(1e-4), 500.0, 0.1));
        assert!(short_of_range(0.14, Some(1e-4), 500.0, 0.1));
        assert!(!short_of_range(0.01, None, 500.0, 0.1), "no rate yet");
    }
}
