//! WGS-84 geodesy: geodetic ↔ ECEF ↔ local ENU, and normal gravity.
//!
//! The map frame of a replayed drive is ENU (SPEC §1: x east, y north) on the
//! tangent plane at the first GNSS fix. All in f64: at 1.75e9-scale ECEF
//! coordinates (6.4e6 m) f64 keeps ~1e-9 m, far below the mm the tests ask.

use vdbench_types::portable;

/// WGS-84 semi-major axis a \[m\].
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening f.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS-84 first eccentricity squared e² = f (2 − f).
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// WGS-84 semi-minor axis b = a (1 − f) \[m\].
pub const WGS84_B_M: f64 = WGS84_A_M * (1.0 - WGS84_F);

/// A geodetic position on the WGS-84 ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude \[rad\].
    pub lat_rad: f64,
    /// Longitude \[rad\].
    pub lon_rad: f64,
    /// Height above the ellipsoid \[m\].
    pub height_m: f64,
}

impl Geodetic {
    /// From degrees and metres.
    pub fn from_degrees(lat_deg: f64, lon_deg: f64, height_m: f64) -> Self {
        Self {
            lat_rad: lat_deg.to_radians(),
            lon_rad: lon_deg.to_radians(),
            height_m,
        }
    }
}

/// Prime-vertical radius of curvature N(φ) = a / sqrt(1 − e² sin²φ) \[m\].
pub fn prime_vertical_radius_m(lat_rad: f64) -> f64 {
    let s = portable::sin(lat_rad);
    WGS84_A_M / (1.0 - WGS84_E2 * s * s).sqrt()
}

/// Geodetic → ECEF: x = (N + h) cos φ cos λ, y = (N + h) cos φ sin λ,
/// z = (N (1 − e²) + h) sin φ \[m\].
pub fn ecef_from_geodetic(g: &Geodetic) -> [f64; 3] {
    let n = prime_vertical_radius_m(g.lat_rad);
    let (sp, cp) = portable::sin_cos(g.lat_rad);
    let (sl, cl) = portable::sin_cos(g.lon_rad);
    [
        (n + g.height_m) * cp * cl,
        (n + g.height_m) * cp * sl,
        (n * (1.0 - WGS84_E2) + g.height_m) * sp,
    ]
}

/// ECEF → geodetic by fixed-point iteration on φ = atan2(z + e² N sin φ, p)
/// (converges to machine precision in a handful of steps for |h| ≪ a).
///
/// Height uses h = p cos φ + z sin φ − a² / N, which stays well conditioned at
/// the poles (unlike p / cos φ − N).
pub fn geodetic_from_ecef(ecef: [f64; 3]) -> Geodetic {
    let [x, y, z] = ecef;
    let p = portable::hypot(x, y);
    let lon_rad = portable::atan2(y, x);
    let mut lat = portable::atan2(z, p * (1.0 - WGS84_E2));
    for _ in 0..20 {
        let n = prime_vertical_radius_m(lat);
        let next = portable::atan2(z + WGS84_E2 * n * portable::sin(lat), p);
        let done = (next - lat).abs() < 1e-15;
        lat = next;
        if done {
            break;
        }
    }
    let n = prime_vertical_radius_m(lat);
    let (s, c) = portable::sin_cos(lat);
    let height_m = p * c + z * s - WGS84_A_M * WGS84_A_M / n;
    Geodetic {
        lat_rad: lat,
        lon_rad,
        height_m,
    }
}

/// WGS-84 normal gravity on the ellipsoid (Somigliana) with the first-order
/// free-air correction −3.086e-6 s⁻² · h [m/s²]. Used to rescale the
/// accelerometer from a static start (the replay front end).
pub fn normal_gravity_mps2(lat_rad: f64, height_m: f64) -> f64 {
    // NIMA TR8350.2 (WGS-84) constants.
    const GAMMA_E: f64 = 9.780_325_335_9;
    const K: f64 = 0.001_931_852_652_41;
    let s2 = portable::sq(portable::sin(lat_rad));
    GAMMA_E * (1.0 + K * s2) / (1.0 - WGS84_E2 * s2).sqrt() - 3.086e-6 * height_m
}

/// The local east-north-up tangent plane at an origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTangentPlane {
    origin: Geodetic,
    origin_ecef: [f64; 3],
    /// Rows: the east, north and up unit vectors in ECEF.
    enu_from_ecef: [[f64; 3]; 3],
}

impl LocalTangentPlane {
    /// The plane tangent to the ellipsoid normal at `origin`.
    pub fn new(origin: Geodetic) -> Self {
        let (sp, cp) = portable::sin_cos(origin.lat_rad);
        let (sl, cl) = portable::sin_cos(origin.lon_rad);
        Self {
            origin,
            origin_ecef: ecef_from_geodetic(&origin),
            enu_from_ecef: [
                [-sl, cl, 0.0],
                [-sp * cl, -sp * sl, cp],
                [cp * cl, cp * sl, sp],
            ],
        }
    }

    /// The origin.
    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// ECEF → ENU \[m\]: R · (ecef − origin).
    pub fn enu_from_ecef(&self, ecef: [f64; 3]) -> [f64; 3] {
        let d = [
            ecef[0] - self.origin_ecef[0],
            ecef[1] - self.origin_ecef[1],
            ecef[2] - self.origin_ecef[2],
        ];
        let r = &self.enu_from_ecef;
        [0, 1, 2].map(|i| r[i][0] * d[0] + r[i][1] * d[1] + r[i][2] * d[2])
    }

    /// ENU → ECEF \[m\]: origin + Rᵀ · enu.
    pub fn ecef_from_enu(&self, enu: [f64; 3]) -> [f64; 3] {
        let r = &self.enu_from_ecef;
        [0, 1, 2]
            .map(|j| self.origin_ecef[j] + r[0][j] * enu[0] + r[1][j] * enu[1] + r[2][j] * enu[2])
    }

    /// Geodetic → ENU \[m\].
    pub fn enu_from_geodetic(&self, g: &Geodetic) -> [f64; 3] {
        self.enu_from_ecef(ecef_from_geodetic(g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn ecef_of_exact_points() {
        // Equator at the prime meridian: (a, 0, 0). North pole: (0, 0, b).
        let e = ecef_from_geodetic(&Geodetic::from_degrees(0.0, 0.0, 0.0));
        assert_abs_diff_eq!(e[0], WGS84_A_M, epsilon = 1e-9);
        assert_abs_diff_eq!(e[1], 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(e[2], 0.0, epsilon = 1e-9);
        let p = ecef_from_geodetic(&Geodetic::from_degrees(90.0, 0.0, 100.0));
        assert_abs_diff_eq!(p[2], 6_356_752.314_245_179 + 100.0, epsilon = 1e-6);
        assert_abs_diff_eq!(p[0], 0.0, epsilon = 1e-6);
        // Equator at 90° E, 1 km up: (0, a + 1000, 0).
        let q = ecef_from_geodetic(&Geodetic::from_degrees(0.0, 90.0, 1000.0));
        assert_abs_diff_eq!(q[1], WGS84_A_M + 1000.0, epsilon = 1e-9);
    }

    #[test]
    fn ecef_of_a_mid_latitude_point_by_hand() {
        // φ = 45°, λ = 45°, h = 0: N = a / sqrt(1 − e²/2);
        // x = y = N/2, z = N (1 − e²) / sqrt 2.
        let n = WGS84_A_M / (1.0 - WGS84_E2 / 2.0).sqrt();
        let e = ecef_from_geodetic(&Geodetic::from_degrees(45.0, 45.0, 0.0));
        assert_abs_diff_eq!(e[0], n / 2.0, epsilon = 1e-8);
        assert_abs_diff_eq!(e[1], n / 2.0, epsilon = 1e-8);
        assert_abs_diff_eq!(e[2], n * (1.0 - WGS84_E2) / 2f64.sqrt(), epsilon = 1e-8);
        // N(45°) = 6 388 838.29 m (published WGS-84 value).
        assert_abs_diff_eq!(n, 6_388_838.29, epsilon = 0.01);
    }

    #[test]
    fn origin_maps_to_zero() {
        let o = Geodetic::from_degrees(40.096_626_8, -105.147_448_3, 1601.474);
        let plane = LocalTangentPlane::new(o);
        let enu = plane.enu_from_geodetic(&o);
        for c in enu {
            assert_abs_diff_eq!(c, 0.0, epsilon = 1e-9);
        }
    }

    /// Meridian arc length from the equator, Helmert's series in n = f/(2 − f)
    /// — independent of the ECEF code path under test.
    fn meridian_arc_m(lat: f64) -> f64 {
        let n = WGS84_F / (2.0 - WGS84_F);
        let (n2, n3, n4) = (n * n, n * n * n, n * n * n * n);
        WGS84_A_M / (1.0 + n)
            * ((1.0 + n2 / 4.0 + n4 / 64.0) * lat - 1.5 * (n - n3 / 8.0) * portable::sin(2.0 * lat)
                + 15.0 / 16.0 * (n2 - n4 / 4.0) * portable::sin(4.0 * lat)
                - 35.0 / 48.0 * n3 * portable::sin(6.0 * lat)
                + 315.0 / 512.0 * n4 * portable::sin(8.0 * lat))
    }

    #[test]
    fn one_km_north_along_the_meridian() {
        let lat0 = 40.0_f64.to_radians();
        let lon0 = -105.0_f64.to_radians();
        // Find φ1 with M(φ1) − M(φ0) = 1000 m (Newton on the series, dM/dφ = M_radius).
        let m0 = meridian_arc_m(lat0);
        let mut lat1 = lat0 + 1000.0 / 6_370_000.0;
        for _ in 0..10 {
            let s = portable::sin(lat1);
            let rho = WGS84_A_M * (1.0 - WGS84_E2) / portable::powf(1.0 - WGS84_E2 * s * s, 1.5);
            lat1 -= (meridian_arc_m(lat1) - m0 - 1000.0) / rho;
        }
        let s0 = portable::sin(lat0);
        let rho = WGS84_A_M * (1.0 - WGS84_E2) / portable::powf(1.0 - WGS84_E2 * s0 * s0, 1.5);
        let plane = LocalTangentPlane::new(Geodetic {
            lat_rad: lat0,
            lon_rad: lon0,
            height_m: 0.0,
        });
        let enu = plane.enu_from_geodetic(&Geodetic {
            lat_rad: lat1,
            lon_rad: lon0,
            height_m: 0.0,
        });
        // An arc s = 1000 m on a curve of radius ρ seen from its tangent:
        // north = ρ sin(s/ρ) (1000 − 4e-6 m), up = −ρ (1 − cos(s/ρ)) (≈ −7.9 cm).
        assert_abs_diff_eq!(enu[0], 0.0, epsilon = 1e-6);
        assert_abs_diff_eq!(enu[1], rho * portable::sin(1000.0 / rho), epsilon = 1e-3);
        assert_abs_diff_eq!(
            enu[2],
            -rho * (1.0 - portable::cos(1000.0 / rho)),
            epsilon = 1e-3
        );
        assert_abs_diff_eq!(enu[1], 1000.0, epsilon = 1e-3);
    }

    #[test]
    fn one_km_east_along_the_parallel() {
        // The parallel is a circle of radius p = N cos φ: a point Δλ = 1000/p
        // east sits at east = p sin Δλ, and the chord's drop p (1 − cos Δλ)
        // points at the axis: up = −drop cos φ, north = +drop sin φ.
        let lat0 = 40.096_626_8_f64.to_radians();
        let p = prime_vertical_radius_m(lat0) * portable::cos(lat0);
        let dl = 1000.0 / p;
        let plane = LocalTangentPlane::new(Geodetic {
            lat_rad: lat0,
            lon_rad: 0.3,
            height_m: 0.0,
        });
        let enu = plane.enu_from_geodetic(&Geodetic {
            lat_rad: lat0,
            lon_rad: 0.3 + dl,
            height_m: 0.0,
        });
        let drop = p * (1.0 - portable::cos(dl));
        assert_abs_diff_eq!(enu[0], p * portable::sin(dl), epsilon = 1e-6);
        assert_abs_diff_eq!(enu[1], drop * portable::sin(lat0), epsilon = 1e-6);
        assert_abs_diff_eq!(enu[2], -drop * portable::cos(lat0), epsilon = 1e-6);
    }

    #[test]
    fn height_is_up() {
        let o = Geodetic::from_degrees(-33.9, 151.2, 50.0);
        let plane = LocalTangentPlane::new(o);
        let enu = plane.enu_from_geodetic(&Geodetic {
            height_m: 60.0,
            ..o
        });
        assert_abs_diff_eq!(enu[2], 10.0, epsilon = 1e-9);
        assert_abs_diff_eq!(enu[0], 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(enu[1], 0.0, epsilon = 1e-9);
    }

    #[test]
    fn enu_round_trip() {
        let plane = LocalTangentPlane::new(Geodetic::from_degrees(40.1, -105.1, 1600.0));
        let enu = [1234.5, -678.25, 12.0];
        let back = plane.enu_from_ecef(plane.ecef_from_enu(enu));
        for i in 0..3 {
            assert_abs_diff_eq!(back[i], enu[i], epsilon = 1e-8);
        }
    }

    #[test]
    fn normal_gravity_published_values() {
        // WGS-84: γ_e = 9.7803253359, γ_p = 9.8321849378 m/s².
        assert_abs_diff_eq!(
            normal_gravity_mps2(0.0, 0.0),
            9.780_325_335_9,
            epsilon = 1e-9
        );
        assert_abs_diff_eq!(
            normal_gravity_mps2(std::f64::consts::FRAC_PI_2, 0.0),
            9.832_184_937_8,
            epsilon = 1e-8
        );
        // Free-air: 1000 m up lowers g by 3.086 mm/s².
        let d = normal_gravity_mps2(0.7, 0.0) - normal_gravity_mps2(0.7, 1000.0);
        assert_abs_diff_eq!(d, 3.086e-3, epsilon = 1e-12);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            rng_seed: proptest::test_runner::RngSeed::Fixed(309),
            ..proptest::prelude::ProptestConfig::default()
        })]
        #[test]
        fn ecef_geodetic_round_trip(lat in -89.9f64..89.9, lon in -180.0f64..180.0, h in -500.0f64..20_000.0) {
            let g = Geodetic::from_degrees(lat, lon, h);
            let e = ecef_from_geodetic(&g);
            let back = ecef_from_geodetic(&geodetic_from_ecef(e));
            for i in 0..3 {
                proptest::prop_assert!((back[i] - e[i]).abs() < 1e-6, "axis {i}: {} vs {}", back[i], e[i]);
            }
            let gb = geodetic_from_ecef(e);
            proptest::prop_assert!((gb.height_m - h).abs() < 1e-6);
            proptest::prop_assert!((gb.lat_rad - g.lat_rad).abs() < 1e-12);
        }
    }
}
