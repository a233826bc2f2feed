//! Tests of `ubx.rs` (a file of their own, so that neither is over ~1,000 lines).

use super::*;
use crate::time::parse_calendar;
use proptest::prelude::*;

/// A UBX frame around `payload`.
pub(crate) fn frame(class: u8, id: u8, payload: &[u8]) -> Vec<u8> {
    let mut f = vec![0xB5, 0x62, class, id];
    f.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    f.extend_from_slice(payload);
    let ck = fletcher8(&f[2..]);
    f.extend_from_slice(&ck);
    f
}

/// The first epoch of the walk_0827 log (byte 2328 of gnss_1730.ubx).
fn walk_pvt() -> NavPvt {
    NavPvt {
        itow_ms: 408_639_750,
        year: 2025,
        month: 8,
        day: 28,
        hour: 17,
        minute: 30,
        second: 21,
        valid: 0x37,
        t_acc_ns: 21,
        nano_ns: 749_542_955,
        fix_type: 3,
        flags: 0x83,
        num_sv: 25,
        lon_1e7deg: -1_051_471_665,
        lat_1e7deg: 400_966_916,
        height_mm: 1_580_048,
        h_msl_mm: 1_601_435,
        h_acc_mm: 14,
        v_acc_mm: 10,
        vel_n_mmps: 1,
        vel_e_mmps: -2,
        vel_d_mmps: -27,
        s_acc_mmps: 70,
        p_dop_0p01: 123,
        flags3: 0,
        head_veh_1e5deg: 0,
    }
}

fn encode(p: &NavPvt) -> Vec<u8> {
    let mut b = vec![0u8; NAV_PVT_LEN_BYTES];
    let mut put = |o: usize, v: &[u8]| b[o..o + v.len()].copy_from_slice(v);
    put(0, &p.itow_ms.to_le_bytes());
    put(4, &p.year.to_le_bytes());
    put(6, &[p.month, p.day, p.hour, p.minute, p.second, p.valid]);
    put(12, &p.t_acc_ns.to_le_bytes());
    put(16, &p.nano_ns.to_le_bytes());
    put(20, &[p.fix_type, p.flags, 0, p.num_sv]);
    put(24, &p.lon_1e7deg.to_le_bytes());
    put(28, &p.lat_1e7deg.to_le_bytes());
    put(32, &p.height_mm.to_le_bytes());
    put(36, &p.h_msl_mm.to_le_bytes());
    put(40, &p.h_acc_mm.to_le_bytes());
    put(44, &p.v_acc_mm.to_le_bytes());
    put(48, &p.vel_n_mmps.to_le_bytes());
    put(52, &p.vel_e_mmps.to_le_bytes());
    put(56, &p.vel_d_mmps.to_le_bytes());
    put(68, &p.s_acc_mmps.to_le_bytes());
    put(76, &p.p_dop_0p01.to_le_bytes());
    put(78, &[p.flags3]);
    put(84, &p.head_veh_1e5deg.to_le_bytes());
    b
}

fn pvt_frame(p: &NavPvt) -> Vec<u8> {
    frame(0x01, 0x07, &encode(p))
}

/// `p` advanced by `k` quarter seconds (UTC fields, nano and iTOW).
fn later(p: &NavPvt, k: u32) -> NavPvt {
    let mut q = *p;
    let ns = i64::from(p.nano_ns) + i64::from(k) * 250_000_000;
    q.second = p.second + (ns / 1_000_000_000) as u8;
    q.nano_ns = (ns % 1_000_000_000) as i32;
    q.itow_ms = p.itow_ms + 250 * k;
    q
}

#[test]
fn fletcher_by_hand() {
    // MON-VER poll: B5 62 0A 04 00 00 | 0E 34 (u-blox interface manual).
    // a: 0A, 0E, 0E, 0E; b: 0A, 18, 26, 34.
    assert_eq!(fletcher8(&[0x0A, 0x04, 0x00, 0x00]), [0x0E, 0x34]);
    assert_eq!(
        frame(0x0A, 0x04, &[]),
        [0xB5, 0x62, 0x0A, 0x04, 0, 0, 0x0E, 0x34]
    );
}

#[test]
fn scanner_skips_text_resyncs_and_notes_the_cut_tail() {
    let mut s = b"$GNGGA,junk*00\r\n".to_vec();
    let a = frame(0x02, 0x15, &[1, 2, 3]);
    let mut bad = frame(0x02, 0x13, &[9; 5]);
    *bad.last_mut().unwrap() ^= 0xFF;
    let b = frame(0x01, 0x07, &[7; 4]);
    let text_len = s.len();
    s.extend_from_slice(&a);
    s.extend_from_slice(&bad);
    s.extend_from_slice(&b);
    let tail_at = s.len();
    s.extend_from_slice(&frame(0x02, 0x15, &[0; 40])[..20]);
    let mut sc = FrameScanner::new(&s);
    let chunks: Vec<Chunk> = sc.by_ref().collect();
    assert_eq!(chunks.len(), 5, "{chunks:?}");
    assert!(matches!(chunks[0], Chunk::Other { offset: 0, bytes } if bytes.len() == text_len));
    assert!(matches!(chunks[1], Chunk::Frame(f) if f.offset == text_len && f.payload == [1, 2, 3]));
    let bad_at = text_len + a.len();
    assert!(
        matches!(chunks[2], Chunk::Other { offset, bytes } if offset == bad_at && bytes.len() == bad.len())
    );
    assert!(matches!(chunks[3], Chunk::Frame(f) if (f.class, f.id) == (1, 7)));
    assert!(matches!(chunks[4], Chunk::Other { offset, .. } if offset == tail_at));
    assert_eq!(sc.bad_checksums(), 1);
    assert_eq!(sc.first_bad_checksum(), Some(bad_at));
    assert_eq!(sc.truncated_tail(), Some(tail_at));
}

#[test]
fn walk_epoch_converts() {
    let p = walk_pvt();
    assert_eq!(NavPvt::decode(&encode(&p)), Some(p));
    let (r, e, fix) = epoch_from_pvt(&p, 2328, HeightDatum::MeanSeaLevel)
        .ok()
        .unwrap();
    // UTC 17:30:21.749542955 + 18 s = GPST 17:30:39.749542955.
    let want = parse_calendar("2025/08/28", "17:30:39.749542955").unwrap();
    assert!((r.t_s - want).abs() < 1e-6, "{} vs {want}", r.t_s);
    assert_eq!(fix, 0.0);
    let Position::Geodetic(g) = r.position else {
        panic!("geodetic")
    };
    assert!((g.lat_rad.to_degrees() - 40.096_691_6).abs() < 1e-12);
    assert!((g.lon_rad.to_degrees() + 105.147_166_5).abs() < 1e-12);
    assert_eq!(g.height_m, 1601.435);
    assert_eq!(r.quality, Some(FixQuality::Fix));
    assert_eq!(r.vel_enu_mps, [-0.002, 0.001, 0.027]);
    assert!((r.sigma_m - 0.014 / 2f64.sqrt()).abs() < 1e-15);
    assert!(r.psi_rad.is_nan());
    assert_eq!(
        (e.sigma_up_m, e.sigma_speed_mps, e.carr_soln),
        (0.01, 0.07, 2)
    );
    assert!((e.p_dop - 1.23).abs() < 1e-12);
    let (r, ..) = epoch_from_pvt(&p, 0, HeightDatum::Ellipsoid).ok().unwrap();
    assert!(matches!(r.position, Position::Geodetic(g) if g.height_m == 1580.048));
}

#[test]
fn quality_heading_and_skips() {
    let q = |flags: u8, fix_type: u8| {
        let p = NavPvt {
            flags,
            fix_type,
            ..walk_pvt()
        };
        epoch_from_pvt(&p, 0, HeightDatum::default()).map(|(r, ..)| r.quality.unwrap())
    };
    assert!(matches!(q(0x43, 3), Ok(FixQuality::Float)));
    assert!(matches!(q(0x03, 3), Ok(FixQuality::Dgps)));
    assert!(matches!(q(0x01, 2), Ok(FixQuality::Single)));
    assert!(matches!(q(0x01, 4), Ok(FixQuality::Single)));
    assert!(matches!(q(0x82, 3), Err(Skip::NoFix)));
    assert!(matches!(q(0x01, 1), Err(Skip::NoFix)));
    assert!(matches!(q(0x01, 5), Err(Skip::TimeOnly)));
    let bad_time = NavPvt {
        valid: 0x01,
        ..walk_pvt()
    };
    assert!(matches!(
        epoch_from_pvt(&bad_time, 0, HeightDatum::default()),
        Err(Skip::InvalidTime)
    ));
    let llh = NavPvt {
        flags3: 1,
        ..walk_pvt()
    };
    assert!(matches!(
        epoch_from_pvt(&llh, 0, HeightDatum::default()),
        Err(Skip::InvalidLlh)
    ));
    // headVeh 30° clockwise from north = ψ 60° CCW from east.
    let hv = NavPvt {
        flags: 0x83 | 0x20,
        head_veh_1e5deg: 3_000_000,
        ..walk_pvt()
    };
    let (r, ..) = epoch_from_pvt(&hv, 0, HeightDatum::default()).ok().unwrap();
    assert!((r.psi_rad - 60f64.to_radians()).abs() < 1e-12);
}

#[test]
fn leap_seconds() {
    let at = |y, m, d| (crate::time::days_from_civil(y, m, d) * 86_400) as f64;
    assert_eq!(gps_minus_utc_s(at(1980, 1, 6)), 0.0);
    assert_eq!(gps_minus_utc_s(at(2016, 12, 31)), 17.0);
    assert_eq!(gps_minus_utc_s(at(2017, 1, 1)), 18.0);
    assert_eq!(gps_minus_utc_s(at(2025, 8, 28)), 18.0);
    assert_eq!(gpst_from_utc_s(at(2009, 1, 1)), at(2009, 1, 1) + 15.0);
    // iTOW one second later than UTC + 18 s: a leap second the table lacks.
    let p = NavPvt {
        itow_ms: walk_pvt().itow_ms + 1000,
        ..walk_pvt()
    };
    let (t, fix) = p.gpst_s().unwrap();
    assert_eq!(fix, 1.0);
    assert!((t - walk_pvt().gpst_s().unwrap().0 - 1.0).abs() < 1e-9);
}

#[test]
fn parse_stream_counts_and_errors() {
    let path = Path::new("robot.ubx");
    let p0 = walk_pvt();
    let mut s = frame(0x02, 0x15, &[0; 16]);
    s.extend(pvt_frame(&p0));
    s.extend(pvt_frame(&NavPvt {
        flags: 0,
        ..later(&p0, 1)
    }));
    s.extend(pvt_frame(&p0)); // a repeat: not increasing
    s.extend(pvt_frame(&later(&p0, 2)));
    s.extend_from_slice(&pvt_frame(&later(&p0, 3))[..50]);
    let log = parse_ubx(path, &s, &UbxOptions::default()).unwrap();
    assert_eq!(log.records.len(), 2);
    assert!((log.records[1].t_s - log.records[0].t_s - 0.5).abs() < 1e-6);
    assert_eq!(log.epochs[0].offset, 24);
    let r = &log.report;
    assert_eq!(
        (r.nav_pvt, r.skipped_no_fix, r.skipped_not_increasing),
        (4, 1, 1)
    );
    assert_eq!(r.frames_by_class_id[&(2, 0x15)], 1);
    assert_eq!(r.truncated_tail, Some(s.len() - 50));
    assert_eq!(log.report.notes(path).len(), 2);

    let none = frame(0x02, 0x15, &[0; 16]);
    let e = parse_ubx(path, &none, &UbxOptions::default()).unwrap_err();
    assert!(matches!(e, UbxError::NoNavPvt { frames: 1, .. }));
    assert!(
        e.to_string().starts_with("robot.ubx: no UBX NAV-PVT"),
        "{e}"
    );
    let mut short = none.clone();
    short.extend(frame(0x01, 0x07, &[0; 40]));
    let e = parse_ubx(path, &short, &UbxOptions::default()).unwrap_err();
    assert!(matches!(
        e,
        UbxError::NavPvtLength {
            offset: 24,
            len_bytes: 40,
            ..
        }
    ));
    assert!(e.to_string().contains("byte 24"), "{e}");
    let nofix = pvt_frame(&NavPvt { fix_type: 0, ..p0 });
    let e = parse_ubx(path, &nofix, &UbxOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            UbxError::NoUsableEpoch {
                nav_pvt: 1,
                no_fix: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn sniffing() {
    let mut s = b"$GNTXT,01,01,02,u-blox*00\r\n".to_vec();
    assert!(!looks_like_ubx(&s));
    s.extend(pvt_frame(&walk_pvt()));
    assert!(looks_like_ubx(&s));
    assert!(!looks_like_ubx(&[0xB5, 0x62, 0x01]));
    assert!(!looks_like_ubx(&[0u8; 10_000]));
    // A RAWX frame cut by the window still counts.
    let mut big = vec![0u8; 100];
    big.extend(frame(0x02, 0x15, &[0; 8000]));
    assert!(looks_like_ubx(&big[..SNIFF_LEN_BYTES]));
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(22),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let _ = parse_ubx(Path::new("r.ubx"), &bytes, &UbxOptions::default());
        let _ = looks_like_ubx(&bytes);
        let n: usize = FrameScanner::new(&bytes).map(|c| match c {
            Chunk::Frame(f) => f.payload.len() + OVERHEAD_BYTES,
            Chunk::Other { bytes, .. } => bytes.len(),
        }).sum();
        // The chunks tile the input.
        prop_assert_eq!(n, bytes.len());
    }

    #[test]
    fn mutated_frames_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..12),
        cut in any::<usize>(),
    ) {
        let p0 = walk_pvt();
        let mut s = Vec::new();
        for k in 0..4 {
            s.extend(pvt_frame(&later(&p0, k)));
            s.extend_from_slice(b"$GNGGA,1*00\r\n");
        }
        for (at, v) in edits {
            let i = at % s.len();
            s[i] = v;
        }
        s.truncate(cut % (s.len() + 1));
        if let Ok(log) = parse_ubx(Path::new("m.ubx"), &s, &UbxOptions::default()) {
            prop_assert_eq!(log.records.len(), log.epochs.len());
            prop_assert!(log.records.windows(2).all(|w| w[1].t_s > w[0].t_s));
        }
    }
}
