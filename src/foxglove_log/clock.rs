//! The logs' clock: absolute UTC, the scenario's start time plus the simulated time, counted
//! in whole nanoseconds (the engine's clock, [`lagoon_engine::World::time_ns`]).

use std::fmt;

use chrono::{DateTime, SecondsFormat, Utc};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

/// The default start: the first decision logged in the 2018 pool trials (thesis §3.6, line
/// 2948 of `shared/reference/thesis.txt`: "[2018-10-11 12:43:07.349]"; the thesis gives no
/// time zone, so it is taken as UTC).
pub const DEFAULT_START_UTC: &str = "2018-10-11T12:43:07.349Z";

/// The latest start accepted: log stamps count seconds in 32 bits (Foxglove's `Time`, up
/// to 2106), and a run may last years after its start.
const LATEST_START_UTC: &str = "2100-01-01T00:00:00Z";

/// The UTC instant a scenario starts at, the epoch of its logs' times. Scenario files give
/// it in RFC 3339 (`start_utc: "2018-10-11T12:43:07.349Z"`, any offset), from 1970 to 2100.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StartUtc {
    unix_ns: u64,
}

impl StartUtc {
    /// Parses an RFC 3339 date and time; the error says what was expected.
    pub fn parse(text: &str) -> Result<Self, String> {
        let expected = "an RFC 3339 UTC time from 1970 to 2100, e.g. \"2018-10-11T12:43:07Z\"";
        let time = DateTime::parse_from_rfc3339(text)
            .map_err(|e| format!("{expected}, got {text:?} ({e})"))?;
        let latest = DateTime::parse_from_rfc3339(LATEST_START_UTC).expect("a valid constant");
        match time.timestamp_nanos_opt() {
            Some(ns) if ns >= 0 && time <= latest => Ok(Self { unix_ns: ns as u64 }),
            _ => Err(format!("{expected}, got {text:?}")),
        }
    }

    /// Nanoseconds since 1970-01-01T00:00:00Z.
    pub fn unix_ns(self) -> u64 {
        self.unix_ns
    }
}

impl Default for StartUtc {
    fn default() -> Self {
        Self::parse(DEFAULT_START_UTC).expect("a valid constant")
    }
}

impl fmt::Display for StartUtc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let time = DateTime::<Utc>::from_timestamp_nanos(self.unix_ns as i64);
        f.write_str(&time.to_rfc3339_opts(SecondsFormat::AutoSi, true))
    }
}

impl Serialize for StartUtc {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for StartUtc {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        Self::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// Simulated time `time_s` (s, negative clamped to 0) in whole nanoseconds: exact for the
/// engine's clock, whose seconds are whole nanoseconds (up to 104 days).
pub fn sim_ns(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

/// Turns simulated seconds into the logs' absolute UTC times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogClock {
    start: StartUtc,
}

impl LogClock {
    /// The clock of a run that starts at `start`.
    pub fn new(start: StartUtc) -> Self {
        Self { start }
    }

    /// The run's start.
    pub fn start(&self) -> StartUtc {
        self.start
    }

    /// Simulated time `time_s` as UTC nanoseconds since 1970 (an MCAP log time).
    pub fn ns(&self, time_s: f64) -> u64 {
        self.start.unix_ns + sim_ns(time_s)
    }

    /// Simulated time `time_s` as a Foxglove `Time`.
    pub fn timestamp(&self, time_s: f64) -> foxglove::messages::Timestamp {
        let ns = self.ns(time_s);
        foxglove::messages::Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
    }

    /// Simulated time `time_s` as the JSON of a Foxglove `Time` (`{sec, nsec}`).
    pub fn stamp(&self, time_s: f64) -> Value {
        let ns = self.ns(time_s);
        serde_json::json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_start_is_the_2018_trial_and_prints_back() {
        let start = StartUtc::default();
        assert_eq!(start.unix_ns(), 1_539_261_787_349_000_000);
        assert_eq!(start.to_string(), DEFAULT_START_UTC);
        let offset = StartUtc::parse("2018-10-11T14:43:07.349+02:00").unwrap();
        assert_eq!(offset, start, "an offset is the same instant");
    }

    #[test]
    fn bad_starts_say_what_was_expected() {
        for bad in [
            "yesterday",
            "1969-12-31T23:59:59Z",
            "2101-01-01T00:00:00Z",
            "",
        ] {
            let error = StartUtc::parse(bad).unwrap_err();
            assert!(error.contains("RFC 3339"), "{bad}: {error}");
        }
    }

    #[test]
    fn log_times_are_whole_nanoseconds_after_the_start() {
        let clock = LogClock::new(StartUtc::parse("2020-01-01T00:00:00Z").unwrap());
        let start = 1_577_836_800_000_000_000;
        // 2420 engine steps of 10 ms, as the engine's clock gives them.
        let t = (2420u64 * 10_000_000) as f64 / 1e9;
        assert_eq!(clock.ns(t), start + 24_200_000_000);
        let stamp = clock.timestamp(t);
        assert_eq!((stamp.sec(), stamp.nsec()), (1_577_836_824, 200_000_000));
        assert_eq!(clock.stamp(t)["nsec"], 200_000_000);
        // 45 days of 10 ms steps stay exact.
        let steps = 45 * 86_400 * 100u64;
        assert_eq!(
            clock.ns((steps * 10_000_000) as f64 / 1e9),
            start + steps * 10_000_000
        );
    }
}
