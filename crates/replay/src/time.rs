//! GPS time as "unix-epoch-style" seconds.
//!
//! RTKLIB keeps GPST in a `gtime_t` whose `time` field counts seconds from
//! 1970-01-01 as if GPST were UTC without leap seconds (`epoch2time`). The
//! replay crate uses the same scale, so `.pos` epochs, `.tag` start times and
//! the upstream CSV (`gpst_s` = 1752003258.499 for 2025/07/08 19:34:18.499)
//! agree without any leap-second shift.

/// Seconds of the GPS epoch 1980-01-06 00:00:00 on this scale.
pub const GPS_EPOCH_S: f64 = 315_964_800.0;

/// Seconds in one GPS week.
pub const SECONDS_PER_WEEK: f64 = 604_800.0;

/// Days from 1970-01-01 to the civil date (proleptic Gregorian), after
/// H. Hinnant's `days_from_civil` (exact for every year).
pub fn days_from_civil(year: i64, month: u32, day: u32) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400; // [0, 399]
    let m = i64::from(month);
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + i64::from(day) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// GPST calendar time → seconds on the unix-epoch-style scale.
pub fn seconds_from_calendar(
    year: i64,
    month: u32,
    day: u32,
    hour: u32,
    minute: u32,
    second: f64,
) -> f64 {
    let days = days_from_civil(year, month, day);
    let whole = days * 86_400 + i64::from(hour) * 3_600 + i64::from(minute) * 60;
    whole as f64 + second
}

/// GPS week and time of week → seconds on the unix-epoch-style scale.
pub fn seconds_from_week_tow(week: u32, tow_s: f64) -> f64 {
    GPS_EPOCH_S + f64::from(week) * SECONDS_PER_WEEK + tow_s
}

/// Parses `YYYY/MM/DD` and `HH:MM:SS.sss` (RTKLIB `.pos` time columns).
/// Returns `None` for anything malformed or out of range.
pub fn parse_calendar(date: &str, clock: &str) -> Option<f64> {
    let mut d = date.split(['/', '-']);
    let year: i64 = d.next()?.parse().ok()?;
    let month: u32 = d.next()?.parse().ok()?;
    let day: u32 = d.next()?.parse().ok()?;
    if d.next().is_some() || !(1..=12).contains(&month) || !(1..=31).contains(&day) {
        return None;
    }
    let mut c = clock.split(':');
    let hour: u32 = c.next()?.parse().ok()?;
    let minute: u32 = c.next()?.parse().ok()?;
    let second: f64 = c.next()?.parse().ok()?;
    if c.next().is_some() || hour > 23 || minute > 59 || !(0.0..61.0).contains(&second) {
        return None;
    }
    Some(seconds_from_calendar(
        year, month, day, hour, minute, second,
    ))
}

/// UTC dates from which GPS − UTC took each value (IERS Bulletin C; the
/// last, 18 s from 2017-01-01, still holds in 2025).
const LEAP_STEPS: [(i64, u32, f64); 18] = [
    (1981, 7, 1.0),
    (1982, 7, 2.0),
    (1983, 7, 3.0),
    (1985, 7, 4.0),
    (1988, 1, 5.0),
    (1990, 1, 6.0),
    (1991, 1, 7.0),
    (1992, 7, 8.0),
    (1993, 7, 9.0),
    (1994, 7, 10.0),
    (1996, 1, 11.0),
    (1997, 7, 12.0),
    (1999, 1, 13.0),
    (2006, 1, 14.0),
    (2009, 1, 15.0),
    (2012, 7, 16.0),
    (2015, 7, 17.0),
    (2017, 1, 18.0),
];

/// GPS − UTC \[s\] at UTC time `utc_s` (unix-epoch seconds): 0 before
/// 1981-07-01, 18 from 2017-01-01 on.
pub fn gps_minus_utc_s(utc_s: f64) -> f64 {
    LEAP_STEPS
        .iter()
        .rev()
        .find(|(y, m, _)| utc_s >= (days_from_civil(*y, *m, 1) * 86_400) as f64)
        .map_or(0.0, |s| s.2)
}

/// UTC (unix-epoch seconds) → the crate's GPST scale \[s\]: adds [`gps_minus_utc_s`].
pub fn gpst_from_utc_s(utc_s: f64) -> f64 {
    utc_s + gps_minus_utc_s(utc_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unix_epoch_and_gps_epoch() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        // 1980-01-06 is 3657 days after 1970-01-01 (10 years incl. 2 leap days + 5).
        assert_eq!(days_from_civil(1980, 1, 6), 3657);
        assert_eq!(seconds_from_calendar(1980, 1, 6, 0, 0, 0.0), GPS_EPOCH_S);
        assert_eq!(seconds_from_week_tow(0, 0.0), GPS_EPOCH_S);
    }

    #[test]
    fn drive_first_epoch_matches_upstream_csv() {
        // gnss_1934_sf.pos line 2 and gnss_1934_sf.csv row 1.
        let t = parse_calendar("2025/07/08", "19:34:18.499").unwrap();
        assert!((t - 1_752_003_258.499).abs() < 1e-6, "{t}");
    }

    #[test]
    fn week_tow_agrees_with_calendar() {
        // 2025-07-08 is a Tuesday; GPS week 2374 starts Sunday 2025-07-06.
        let cal = seconds_from_calendar(2025, 7, 8, 19, 34, 18.499);
        let wk = seconds_from_week_tow(2374, 2.0 * 86_400.0 + 19.0 * 3600.0 + 34.0 * 60.0 + 18.499);
        assert!((cal - wk).abs() < 1e-6);
    }

    #[test]
    fn malformed_calendar_is_none() {
        assert!(parse_calendar("2025/13/08", "19:34:18").is_none());
        assert!(parse_calendar("2025/07", "19:34:18").is_none());
        assert!(parse_calendar("2025/07/08", "19:34").is_none());
        assert!(parse_calendar("2025/07/08", "xx:34:18").is_none());
    }
}

/// The clock a log's times are on, so that a receiver's own fixes (GPST on
/// this crate's scale: u-blox NAV-PVT, NMEA with the leap seconds stated)
/// can be put on it (`vdbench replay --gnss-file`, issue 23).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogClock {
    /// GPST on this crate's unix-epoch-style scale: an RTKLIB `.pos` and a
    /// raw capture stamped through its `.tag`.
    Gpst,
    /// Seconds since the log's first header stamp, which was
    /// `origin_unix_ns` UNIX time (UTC): a bag recorded on a wall clock.
    SinceUnixStamp {
        /// The first stamp \[ns since 1970-01-01 UTC\].
        origin_unix_ns: i64,
    },
    /// Seconds on a clock with no known relation to GPS time: a bag in
    /// simulation time, the documented CSV's `t_s`.
    Unknown,
}

/// Integer nanoseconds as seconds with all nine digits (`1300000000.000000005`),
/// as stamps are shown in notes and errors.
pub fn ns_as_seconds(ns: i64) -> String {
    format!(
        "{}.{:09}",
        ns.div_euclid(1_000_000_000),
        ns.rem_euclid(1_000_000_000)
    )
}

impl LogClock {
    /// A GPST time \[s, this crate's scale\] on this clock; `None` when the
    /// clock has no known relation to GPS time.
    pub fn from_gpst_s(self, gpst_s: f64) -> Option<f64> {
        match self {
            Self::Gpst => Some(gpst_s),
            Self::SinceUnixStamp { origin_unix_ns } => {
                // GPST − UTC is looked up at the UTC time (one step early
                // only within 18 s after a leap second).
                let leap_s = gps_minus_utc_s(gpst_s - 18.0);
                // Whole seconds apart first: the difference of two 1e9 s
                // numbers keeps its nanoseconds.
                let (sec, nsec) = (
                    origin_unix_ns.div_euclid(1_000_000_000),
                    origin_unix_ns.rem_euclid(1_000_000_000),
                );
                Some((gpst_s - leap_s - sec as f64) - nsec as f64 / 1e9)
            }
            Self::Unknown => None,
        }
    }

    /// The clock in words, for notes and errors.
    pub fn describe(self) -> String {
        match self {
            Self::Gpst => "GPST (the log's own time tags)".into(),
            Self::SinceUnixStamp { origin_unix_ns } => format!(
                "seconds since the first header stamp, {} s UNIX time (UTC)",
                ns_as_seconds(origin_unix_ns)
            ),
            Self::Unknown => {
                "a clock with no known relation to GPS time (simulation time, or a CSV's t_s)"
                    .into()
            }
        }
    }
}

#[cfg(test)]
mod clock_tests {
    use super::*;

    #[test]
    fn gpst_goes_onto_a_bag_clock_through_utc() {
        // 2025-07-08 19:34:18.5 GPST is 19:34:00.5 UTC (18 leap seconds);
        // a bag whose first stamp was 19:34:00.0 UTC puts it at 0.5 s.
        let gpst = seconds_from_calendar(2025, 7, 8, 19, 34, 18.5);
        let utc_ns = (seconds_from_calendar(2025, 7, 8, 19, 34, 0.0) as i64) * 1_000_000_000;
        let clock = LogClock::SinceUnixStamp {
            origin_unix_ns: utc_ns,
        };
        let t = clock.from_gpst_s(gpst).unwrap();
        assert!((t - 0.5).abs() < 1e-6, "{t}");
        assert_eq!(LogClock::Gpst.from_gpst_s(gpst), Some(gpst));
        assert_eq!(LogClock::Unknown.from_gpst_s(gpst), None);
        assert!(clock.describe().contains("s UNIX time"));
    }
}
