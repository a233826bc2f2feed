//! The UBX and NMEA readers (issues 22, 23) on the real walk_0827 log: the
//! receiver's raw u-blox stream (NAV-PVT at 4 Hz, RXM-RAWX, RXM-SFRBX and
//! interleaved NMEA), checked against the RTKLIB `.pos` of the same log.
//! Read from the shared data directory, never copied; missing data fails.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use vdbench_replay::geodesy::{Geodetic, LocalTangentPlane};
use vdbench_replay::nmea::{self, NmeaOptions};
use vdbench_replay::rtklib::read_pos;
use vdbench_replay::ubx::{self, Chunk, FrameScanner, UbxLog, UbxOptions};
use vdbench_replay::{FixQuality, Position, PositionRecord};

fn data_dir() -> PathBuf {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/rtklibexplorer_walk_0827");
    assert!(
        p.join("gnss_1730.ubx").is_file() && p.join("gnss_1730_sf.pos").is_file(),
        "walk_0827 data set missing: expected {} with gnss_1730.ubx and gnss_1730_sf.pos \
         (the shared data set; see its PROVENANCE.md)",
        p.display()
    );
    p
}

fn ubx_path() -> PathBuf {
    data_dir().join("gnss_1730.ubx")
}

fn walk() -> &'static UbxLog {
    static L: OnceLock<UbxLog> = OnceLock::new();
    L.get_or_init(|| ubx::read_ubx(&ubx_path(), &UbxOptions::default()).expect("the .ubx reads"))
}

fn pos() -> &'static [PositionRecord] {
    static P: OnceLock<Vec<PositionRecord>> = OnceLock::new();
    P.get_or_init(|| read_pos(&data_dir().join("gnss_1730_sf.pos")).expect("the .pos reads"))
}

fn geo(r: &PositionRecord) -> Geodetic {
    match r.position {
        Position::Geodetic(g) => g,
        Position::Local { .. } => panic!("geodetic expected"),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Pairs of (a, b) whose times differ by < 5 ms (both sorted).
fn common<'a>(
    a: &'a [PositionRecord],
    b: &'a [PositionRecord],
) -> Vec<(&'a PositionRecord, &'a PositionRecord)> {
    let mut out = Vec::new();
    let mut j = 0;
    for x in a {
        while j < b.len() && b[j].t_s < x.t_s - 0.005 {
            j += 1;
        }
        if j < b.len() && (b[j].t_s - x.t_s).abs() < 0.005 {
            out.push((x, &b[j]));
        }
    }
    out
}

/// Measured on gnss_1730.ubx (this reader; a Python frame count agrees):
/// 536 NAV-PVT, 536 RXM-RAWX, 2 328 RXM-SFRBX, 136 199 bytes of NMEA text
/// between them, no bad checksum, no cut-off frame; every epoch has a fix.
#[test]
fn ubx_epochs_and_report() {
    let log = walk();
    let r = &log.report;
    let n = log.records.len();
    let span_s = log.records[n - 1].t_s - log.records[0].t_s;
    let count = |q| log.records.iter().filter(|r| r.quality == Some(q)).count();
    println!(
        "{n} epochs over {span_s:.3} s; {} fixed, {} float; {r:?}",
        count(FixQuality::Fix),
        count(FixQuality::Float)
    );
    // 4 Hz without a gap: 133.75 s × 4 + 1.
    assert_eq!(n, 536);
    assert!((span_s - 133.75).abs() < 1e-3, "{span_s}");
    assert!(log
        .records
        .windows(2)
        .all(|w| (w[1].t_s - w[0].t_s - 0.25).abs() < 1e-3));
    // PROVENANCE.md: 349 RTK-fixed, 187 float.
    assert_eq!(
        (count(FixQuality::Fix), count(FixQuality::Float)),
        (349, 187)
    );
    assert_eq!(log.epochs.len(), n);
    assert_eq!(log.epochs[0].offset, 2328);
    assert_eq!(r.nav_pvt, 536);
    assert_eq!(r.frames_by_class_id[&(0x02, 0x15)], 536);
    assert_eq!(r.frames_by_class_id[&(0x02, 0x13)], 2328);
    assert_eq!(r.non_ubx_bytes, 136_199);
    assert_eq!((r.bad_checksums, r.truncated_tail), (0, None));
    assert_eq!(
        r.skipped_no_fix + r.skipped_not_increasing + r.leap_second_corrections,
        0
    );
}

/// The `.pos` of this log turns out to be the receiver's own NAV-PVT
/// solution, not an RTKLIB re-solve: at all 536 common epochs its lat/lon
/// equal NAV-PVT's to print precision (median horizontal difference 0.7 nm,
/// max 2.5 nm), its height is `hMSL` exactly (the ellipsoidal `height` is
/// 21.387 m off), sdn = sde = hAcc/√2 (to 8.5e-9 m), the velocity is
/// NAV-PVT's, and Q matches carrSoln at every epoch. Times: UTC + nano + 18 s
/// lie 0.54–0.58 ms after the `.pos` stamps (printed to the millisecond);
/// the ms-rounded iTOW would be 1.0 ms off.
#[test]
fn ubx_agrees_with_pos() {
    let (u, p) = (&walk().records, pos());
    assert!(u[0].t_s >= p[0].t_s && u[u.len() - 1].t_s <= p[p.len() - 1].t_s + 1e-3);
    let pairs = common(u, p);
    assert_eq!(pairs.len(), 536);
    let plane = LocalTangentPlane::new(geo(&p[0]));
    let enu = |r: &PositionRecord| plane.enu_from_geodetic(&geo(r));
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let dt: Vec<f64> = pairs.iter().map(|(a, b)| a.t_s - b.t_s).collect();
    let dh: Vec<f64> = pairs
        .iter()
        .map(|(a, b)| {
            let (ea, eb) = (enu(a), enu(b));
            (ea[0] - eb[0]).hypot(ea[1] - eb[1])
        })
        .collect();
    let dz: Vec<f64> = pairs
        .iter()
        .map(|(a, b)| (geo(a).height_m - geo(b).height_m).abs())
        .collect();
    let ds: Vec<f64> = pairs
        .iter()
        .map(|(a, b)| (a.sigma_m - b.sigma_m).abs())
        .collect();
    let dv: Vec<f64> = pairs
        .iter()
        .map(|(a, b)| {
            (0..3)
                .map(|k| (a.vel_enu_mps[k] - b.vel_enu_mps[k]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let (dh_med, dh_max) = (median(dh.clone()), max(&dh));
    println!(
        "536 common epochs: t(ubx) − t(pos) {:.4}..{:.4} ms; horizontal median {dh_med:.2e} m, \
         max {dh_max:.2e} m; |dz| max {:.2e} m; |dσ| max {:.2e} m; |dv| max {:.2e} m/s",
        dt.iter().copied().fold(f64::INFINITY, f64::min) * 1e3,
        max(&dt) * 1e3,
        max(&dz),
        max(&ds),
        max(&dv)
    );
    assert!(
        dt.iter().all(|d| (0.0..1e-3).contains(d)),
        "times agree to < 1 ms"
    );
    // Measured 0.7 nm / 2.5 nm; 1 mm leaves room for print rounding only.
    assert!(dh_med < 1e-3 && dh_max < 1e-3, "{dh_med} {dh_max}");
    assert!(max(&dz) < 1e-6 && max(&ds) < 1e-6 && max(&dv) < 1e-9);
    assert!(pairs.iter().all(|(a, b)| a.quality == b.quality));
    let ell = ubx::read_ubx(
        &ubx_path(),
        &UbxOptions {
            height: ubx::HeightDatum::Ellipsoid,
        },
    )
    .unwrap();
    let dze = median(
        common(&ell.records, p)
            .iter()
            .map(|(a, b)| geo(b).height_m - geo(a).height_m)
            .collect(),
    );
    assert!(
        (dze - 21.387).abs() < 1e-6,
        "hMSL − height = −geoid separation: {dze}"
    );
}

/// The NMEA text the receiver interleaves (RMC, GGA, GLL, TXT at 4 Hz),
/// taken from between the UBX frames, read by the NMEA reader: the same
/// 536 epochs as NAV-PVT, times within 1 ms (NMEA prints 10 ms), positions
/// within NAV-PVT's 1e-7° grid, GGA quality 4/5 where carrSoln is fixed/float.
#[test]
fn nmea_of_the_ubx_stream_matches_nav_pvt() {
    let bytes = std::fs::read(ubx_path()).unwrap();
    let mut text = Vec::new();
    for c in FrameScanner::new(&bytes) {
        if let Chunk::Other { bytes, .. } = c {
            text.extend_from_slice(bytes);
        }
    }
    let log = nmea::parse_nmea(
        Path::new("gnss_1730.ubx (NMEA)"),
        &String::from_utf8_lossy(&text),
        &NmeaOptions::default(),
    )
    .unwrap();
    let r = &log.report;
    println!("{} NMEA records; {r:?}", log.records.len());
    assert_eq!(log.records.len(), 536);
    assert_eq!(
        (r.sentences_by_type["GGA"], r.sentences_by_type["RMC"]),
        (536, 536)
    );
    assert_eq!(
        (r.sentences_by_type["GLL"], r.sentences_by_type["TXT"]),
        (536, 402)
    );
    assert_eq!(r.bad_checksums + r.missing_checksums + r.skipped_no_fix, 0);
    let pairs = common(&log.records, &walk().records);
    assert_eq!(pairs.len(), 536);
    let plane = LocalTangentPlane::new(geo(&walk().records[0]));
    let mut dh_max_m = 0.0f64;
    for (a, b) in pairs {
        assert!((a.t_s - b.t_s).abs() < 1e-3, "{} vs {}", a.t_s, b.t_s);
        let (ea, eb) = (
            plane.enu_from_geodetic(&geo(a)),
            plane.enu_from_geodetic(&geo(b)),
        );
        dh_max_m = dh_max_m.max((ea[0] - eb[0]).hypot(ea[1] - eb[1]));
        assert!((ea[2] - eb[2]).abs() < 1e-3);
        assert_eq!(a.quality, b.quality, "GGA 4/5 = carrSoln fixed/float");
    }
    println!("NMEA vs NAV-PVT: horizontal max {dh_max_m:.4} m");
    // NAV-PVT's 1e-7° grid is 11.1 mm north, 8.5 mm east here; NMEA's 1e-7′
    // is finer: half a step each way is √(5.6² + 4.3²) = 7.0 mm (measured 6.7).
    assert!(dh_max_m < 0.0071, "{dh_max_m}");
}

/// NMEA written from known values (the first 40 NAV-PVT epochs), with
/// correct checksums, as a file: read back to the printed precision.
#[test]
fn nmea_written_from_known_values_reads_back() {
    let src = &walk().records[..40];
    let dm = |deg: f64, pos: char, neg: char, w: usize| {
        let a = deg.abs();
        let d = a.trunc();
        let hemi = if deg >= 0.0 { pos } else { neg };
        format!("{:0w$}{:010.7},{hemi}", d as u32, (a - d) * 60.0)
    };
    let mut text = String::new();
    for (k, r) in src.iter().enumerate() {
        let g = geo(r);
        // GPST → UTC: minus 18 s; to the 10 ms NMEA prints.
        let utc_s = ((r.t_s - 18.0) * 100.0).round() / 100.0;
        let tod_s = utc_s.rem_euclid(86_400.0);
        let (h, m, s) = (
            (tod_s / 3600.0) as u32,
            (tod_s % 3600.0 / 60.0) as u32,
            tod_s % 60.0,
        );
        let hms = format!("{h:02}{m:02}{s:05.2}");
        let lat = dm(g.lat_rad.to_degrees(), 'N', 'S', 2);
        let lon = dm(g.lon_rad.to_degrees(), 'E', 'W', 3);
        let q = if r.quality == Some(FixQuality::Fix) {
            4
        } else {
            5
        };
        let sig = r.sigma_m;
        let (ve, vn) = (r.vel_enu_mps[0], r.vel_enu_mps[1]);
        let kn = ve.hypot(vn) / nmea::KNOT_MPS;
        let course = ve.atan2(vn).to_degrees().rem_euclid(360.0);
        for body in [
            format!(
                "GNGGA,{hms},{lat},{lon},{q},12,0.62,{:.3},M,-21.387,M,0.8,0000",
                g.height_m
            ),
            format!("GNRMC,{hms},A,{lat},{lon},{kn:.4},{course:.2},280825,,,R,V"),
            format!("GNGST,{hms},0.01,{sig:.4},{sig:.4},0.0,{sig:.4},{sig:.4},0.0100"),
        ] {
            writeln!(text, "{}\r", nmea::with_checksum(&body)).unwrap();
        }
        if k == 7 {
            text += "$GNGGA,corrupted*11\r\n";
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("robot.nmea");
    std::fs::write(&file, &text).unwrap();
    assert!(nmea::looks_like_nmea(text.as_bytes()) && !ubx::looks_like_ubx(text.as_bytes()));
    let log = nmea::read_nmea(&file, &NmeaOptions::default()).unwrap();
    assert_eq!((log.records.len(), log.report.bad_checksums), (40, 1));
    let plane = LocalTangentPlane::new(geo(&src[0]));
    for (a, b) in log.records.iter().zip(src) {
        assert!((a.t_s - b.t_s).abs() < 6e-3, "{} vs {}", a.t_s, b.t_s);
        let (ea, eb) = (
            plane.enu_from_geodetic(&geo(a)),
            plane.enu_from_geodetic(&geo(b)),
        );
        assert!((ea[0] - eb[0]).hypot(ea[1] - eb[1]) < 1e-3 && (ea[2] - eb[2]).abs() < 1e-3);
        assert!((a.sigma_m - b.sigma_m).abs() < 1e-4);
        for k in 0..2 {
            assert!(
                (a.vel_enu_mps[k] - b.vel_enu_mps[k]).abs() < 1e-4,
                "{:?} {:?}",
                a.vel_enu_mps,
                b.vel_enu_mps
            );
        }
        assert_eq!(a.quality, b.quality);
    }
}

#[test]
fn sniffing_the_real_files() {
    assert!(ubx::file_looks_like_ubx(&ubx_path()).unwrap());
    let pos_file = data_dir().join("gnss_1730_sf.pos");
    assert!(!ubx::file_looks_like_ubx(&pos_file).unwrap());
    let head = std::fs::read(&pos_file).unwrap();
    assert!(!nmea::looks_like_nmea(&head));
    let e = ubx::read_ubx(&pos_file, &UbxOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("gnss_1730_sf.pos: no UBX NAV-PVT"),
        "{e}"
    );
}

/// The first 12 kB of the real stream (RAWX, SFRBX, NAV-PVT and NMEA).
fn real_head() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| std::fs::read(ubx_path()).unwrap()[..12_000].to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2223),
        ..ProptestConfig::default()
    })]

    /// Mutated and cut real frames: never a panic; what reads is ordered.
    #[test]
    fn mutated_real_frames_never_panic(
        edits in proptest::collection::vec((0usize..12_000, any::<u8>()), 0..16),
        cut in 0usize..=12_000,
    ) {
        let mut b = real_head().to_vec();
        for (i, v) in edits {
            b[i] = v;
        }
        b.truncate(cut);
        let _ = ubx::looks_like_ubx(&b);
        if let Ok(log) = ubx::parse_ubx(Path::new("m.ubx"), &b, &UbxOptions::default()) {
            prop_assert!(log.records.len() <= 4);
            prop_assert!(log.records.windows(2).all(|w| w[1].t_s > w[0].t_s));
        }
    }
}
