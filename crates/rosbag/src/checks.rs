//! Where a message is ([`At`]: file, topic, index; its value errors) and
//! the checks every reader applies: physical ranges, unit quaternions,
//! header stamps kept as integer nanoseconds ([`StampCheck`], [`Streams`]).

use std::path::Path;

use vdbench_replay::time::{ns_as_seconds, LogClock};

use crate::msgs::DecodeError;
use crate::RosbagError;

/// Physical ranges (those of the documented CSV format, crate `replay`).
pub(crate) mod range {
    pub const ACCEL_MPS2: f64 = 1e3;
    pub const GYRO_RADPS: f64 = 100.0;
    pub const HEIGHT_M: (f64, f64) = (-1e4, 1e5);
    pub const XY_M: f64 = 1e8;
    pub const SIGMA_M: f64 = 1e4;
    pub const VEL_MPS: f64 = 1e3;
}

/// What the converter needs to say about one message.
pub(crate) struct At<'a> {
    pub file: &'a Path,
    pub topic: &'a str,
    pub index: usize,
}

impl At<'_> {
    pub(crate) fn value(
        &self,
        field: &str,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> RosbagError {
        RosbagError::Value {
            file: self.file.to_path_buf(),
            topic: self.topic.to_owned(),
            index: self.index,
            field: field.to_owned(),
            value: value.to_string(),
            allowed: allowed.to_owned(),
        }
    }

    pub(crate) fn decode(&self, e: DecodeError) -> RosbagError {
        RosbagError::Decode {
            file: self.file.to_path_buf(),
            topic: self.topic.to_owned(),
            index: self.index,
            field: e.field.to_owned(),
            detail: e.cdr.to_string(),
        }
    }

    pub(crate) fn finite_within(
        &self,
        field: &str,
        v: f64,
        max_abs: f64,
        allowed: &str,
    ) -> Result<f64, RosbagError> {
        if v.is_finite() && v.abs() <= max_abs {
            Ok(v)
        } else {
            Err(self.value(field, v, allowed))
        }
    }

    pub(crate) fn vec3(
        &self,
        field: &'static [&'static str; 3],
        v: [f64; 3],
        max_abs: f64,
        allowed: &str,
    ) -> Result<[f64; 3], RosbagError> {
        Ok([
            self.finite_within(field[0], v[0], max_abs, allowed)?,
            self.finite_within(field[1], v[1], max_abs, allowed)?,
            self.finite_within(field[2], v[2], max_abs, allowed)?,
        ])
    }

    /// A unit quaternion (|q| within 1e-3 of 1), finite.
    pub(crate) fn unit_quaternion(
        &self,
        field: &str,
        q: [f64; 4],
        why: &str,
    ) -> Result<[f64; 4], RosbagError> {
        let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        if n.is_finite() && (n - 1.0).abs() <= 1e-3 {
            Ok(q.map(|c| c / n))
        } else {
            Err(self.value(
                field,
                format!("({}, {}, {}, {})", q[0], q[1], q[2], q[3]),
                &format!("a finite unit quaternion (x, y, z, w){why}"),
            ))
        }
    }
}

/// Stamps at or above this are wall-clock time (after 1970-01-12); a run of
/// zero stamps before such a stamp is a driver that had not stamped yet,
/// while a bag in simulation time (Gazebo, `use_sim_time`) starts at 0.
const WALL_CLOCK_NS: i64 = 1_000_000 * 1_000_000_000;

/// Stamps of one topic as integer nanoseconds since 1970 (or since the
/// simulation's start): never negative, never going backwards.
#[derive(Debug, Default)]
pub(crate) struct StampCheck {
    prev: Option<i64>,
}

impl StampCheck {
    /// Checks `sec.nanosec` of message `at` and returns it in ns.
    pub(crate) fn check(&mut self, at: &At, sec: i64, nanosec: u32) -> Result<i64, RosbagError> {
        let shown = format!("{sec}.{nanosec:09}");
        if nanosec >= 1_000_000_000 {
            return Err(at.value("header.stamp.nanosec", nanosec, "0..=999999999"));
        }
        if sec < 0 {
            return Err(at.value(
                "header.stamp",
                shown,
                "a stamp at or after 0 (1970, or the start of a simulation)",
            ));
        }
        let ns = sec * 1_000_000_000 + i64::from(nanosec);
        if let Some(p) = self.prev {
            if ns < p {
                return Err(at.value(
                    "header.stamp",
                    shown,
                    &format!(
                        "a stamp at or after the previous message's {} (stamps must not go backwards)",
                        ns_as_seconds(p)
                    ),
                ));
            }
        }
        self.prev = Some(ns);
        Ok(ns)
    }
}

/// One topic's records with their stamps \[ns\], until the log's time
/// origin is known and the stamps become seconds since it.
#[derive(Debug)]
pub(crate) struct Stamped<T> {
    pub ns: Vec<i64>,
    pub items: Vec<T>,
}

impl<T> Default for Stamped<T> {
    fn default() -> Self {
        Self {
            ns: Vec::new(),
            items: Vec::new(),
        }
    }
}

impl<T> Stamped<T> {
    pub(crate) fn push(&mut self, ns: i64, item: T) {
        self.ns.push(ns);
        self.items.push(item);
    }

    pub(crate) fn len(&self) -> usize {
        self.items.len()
    }

    /// Drops the zero stamps before a wall-clock stamp (messages published
    /// before the driver stamped them) and returns how many.
    pub(crate) fn drop_unstamped_lead(&mut self) -> usize {
        let zeros = self.ns.iter().take_while(|&&n| n == 0).count();
        match self.ns.get(zeros) {
            Some(&first) if zeros > 0 && first >= WALL_CLOCK_NS => {
                self.ns.drain(..zeros);
                self.items.drain(..zeros);
                zeros
            }
            _ => 0,
        }
    }

    /// The records with `t_s` = (stamp − origin) / 1e9: the subtraction
    /// in integers, so a bag stamped from 1.3e9 s gives the seconds a CSV
    /// of the same data starting at 0 holds.
    pub(crate) fn into_seconds(self, origin_ns: i64, mut set: impl FnMut(&mut T, f64)) -> Vec<T> {
        let mut items = self.items;
        for (item, ns) in items.iter_mut().zip(self.ns) {
            set(item, (ns - origin_ns) as f64 / 1e9);
        }
        items
    }
}

/// The time origin of a log: its earliest first stamp \[ns\].
pub(crate) fn origin_ns(first_stamps: impl IntoIterator<Item = Option<i64>>) -> i64 {
    first_stamps.into_iter().flatten().min().unwrap_or(0)
}

/// The clock of a log whose t = 0 is the stamp `origin_ns`: UNIX time
/// from a wall-clock stamp on, else simulation time (no relation to GPS
/// time).
pub(crate) fn log_clock(origin_ns: i64) -> LogClock {
    if origin_ns >= WALL_CLOCK_NS {
        LogClock::SinceUnixStamp {
            origin_unix_ns: origin_ns,
        }
    } else {
        LogClock::Unknown
    }
}

/// How a note names the origin: wall-clock UNIX time or simulation time
/// (as [`log_clock`] tells them apart).
pub(crate) fn describe_origin(origin_ns: i64) -> String {
    let s = ns_as_seconds(origin_ns);
    match log_clock(origin_ns) {
        LogClock::SinceUnixStamp { .. } => {
            format!("times: header stamps (integer ns), t = 0 at the first stamp, {s} s UNIX time")
        }
        _ => format!(
            "times: header stamps (integer ns) in simulation time, t = 0 at the first stamp, {s} s"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at() -> At<'static> {
        At {
            file: Path::new("b.db3"),
            topic: "/imu",
            index: 3,
        }
    }

    #[test]
    fn stamps_in_integer_nanoseconds() {
        let mut c = StampCheck::default();
        assert_eq!(
            c.check(&at(), 1_300_000_000, 5).unwrap(),
            1_300_000_000_000_000_005
        );
        let e = c.check(&at(), 1_300_000_000, 4).unwrap_err().to_string();
        assert!(
            e.contains("1300000000.000000004") && e.contains("go backwards"),
            "{e}"
        );
        assert!(c.check(&at(), 1, 1_000_000_000).is_err());
        // Simulation time: a first stamp of 0 is a stamp.
        let mut sim = StampCheck::default();
        assert_eq!(sim.check(&at(), 0, 0).unwrap(), 0);
        assert!(StampCheck::default().check(&at(), -1, 0).is_err());
    }

    #[test]
    fn seconds_from_the_origin_keep_the_digits() {
        let mut s: Stamped<f64> = Stamped::default();
        let origin = 1_300_000_000_000_000_000;
        s.push(origin + 100_005_000, 0.0);
        s.push(origin + 1_000_000_001, 0.0);
        let t = s.into_seconds(origin, |x, t| *x = t);
        assert_eq!(t, [0.100005, 1.000000001]);
        // Through absolute f64 seconds the first would be 0.10000491…
        assert_ne!((1.3e9 + 0.100005) - 1.3e9, 0.100005);
    }

    #[test]
    fn unstamped_lead_dropped_only_before_wall_clock() {
        let mut s: Stamped<u8> = Stamped::default();
        for ns in [0, 0, WALL_CLOCK_NS + 5, WALL_CLOCK_NS + 6] {
            s.push(ns, 0);
        }
        assert_eq!(s.drop_unstamped_lead(), 2);
        assert_eq!(s.ns, [WALL_CLOCK_NS + 5, WALL_CLOCK_NS + 6]);
        let mut sim: Stamped<u8> = Stamped::default();
        for ns in [0, 0, 10_000_000, 20_000_000] {
            sim.push(ns, 0);
        }
        assert_eq!(sim.drop_unstamped_lead(), 0, "simulation time starts at 0");
        assert_eq!(origin_ns([Some(7), None, Some(3)]), 3);
        assert!(describe_origin(0).contains("simulation time"));
        assert!(describe_origin(1_300_000_000_000_000_000).contains("1300000000.000000000 s UNIX"));
    }
}
