//! One independent, portable random stream per noise source (SPEC §2 Determinism).
//!
//! Stream for source `name` under run seed `seed`:
//!
//! * key (32 bytes) = `seed.to_le_bytes()` followed by 24 zero bytes;
//! * generator = `ChaCha20Rng::from_seed(key)` (rand_chacha 0.3);
//! * stream id (the 64-bit ChaCha nonce) = FNV-1a-64 of the UTF-8 bytes of `name`,
//!   set with `set_stream` before any draw.
//!
//! ChaCha20 is a pseudo-random function of (key, nonce, counter), so distinct
//! names give independent streams, and the number of draws taken from one
//! source never shifts another source's draws.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

/// Stream name of the GNSS white noise (x then y per fix, every nominal fix,
/// outages included).
pub const STREAM_GNSS_NOISE: &str = "gnss.noise";
/// Stream name of the GNSS Gauss–Markov driving noise (x then y per fix).
pub const STREAM_GNSS_GAUSS_MARKOV: &str = "gnss.gauss_markov";
/// Stream name of the GNSS outliers (occurrence uniform then direction uniform per fix).
pub const STREAM_GNSS_OUTLIERS: &str = "gnss.outliers";
/// Stream name of the AHRS heading noise (one per IMU sample).
pub const STREAM_IMU_HEADING: &str = "imu.heading";
/// Stream name of the gyro noise (one per IMU sample).
pub const STREAM_IMU_GYRO: &str = "imu.gyro";
/// Stream name of the accelerometer noise (x then y per IMU sample).
pub const STREAM_IMU_ACCEL: &str = "imu.accel";
/// Stream name of the gyro bias random walk (one per IMU sample).
pub const STREAM_IMU_GYRO_BIAS_RW: &str = "imu.gyro_bias_rw";
/// Stream name of the accelerometer bias random walk (x then y per IMU sample).
pub const STREAM_IMU_ACCEL_BIAS_RW: &str = "imu.accel_bias_rw";

/// Stream name of the process-noise disturbance force (Fx, Fy, Mz per grid point).
pub const STREAM_FORCE_NOISE: &str = "vehicle.force_noise";

/// FNV-1a, 64-bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The generator of noise source `name` for run `seed` (derivation in the module docs).
pub fn stream(seed: u64, name: &str) -> ChaCha20Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let mut rng = ChaCha20Rng::from_seed(key);
    rng.set_stream(fnv1a_64(name.as_bytes()));
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn fnv1a_reference_vectors() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a_64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a_64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn stream_names_are_distinct() {
        let names = [
            STREAM_GNSS_NOISE,
            STREAM_GNSS_GAUSS_MARKOV,
            STREAM_GNSS_OUTLIERS,
            STREAM_IMU_HEADING,
            STREAM_IMU_GYRO,
            STREAM_IMU_ACCEL,
            STREAM_IMU_GYRO_BIAS_RW,
            STREAM_IMU_ACCEL_BIAS_RW,
        ];
        for (i, a) in names.iter().enumerate() {
            for b in &names[i + 1..] {
                assert_ne!(fnv1a_64(a.as_bytes()), fnv1a_64(b.as_bytes()), "{a} vs {b}");
                let (mut ra, mut rb) = (stream(7, a), stream(7, b));
                assert_ne!(ra.next_u64(), rb.next_u64());
            }
        }
    }

    #[test]
    fn chacha20_keystream_matches_reference() {
        // Key and nonce all zero: the first ChaCha20 block starts
        // 76 b8 e0 ad a0 f1 3d 90 (RFC 7539 / draft-agl test vector), so the
        // generator is the standard cipher and portable by construction.
        let mut key_zero = ChaCha20Rng::from_seed([0u8; 32]);
        key_zero.set_stream(0);
        let mut bytes = [0u8; 8];
        key_zero.fill_bytes(&mut bytes);
        assert_eq!(bytes, [0x76, 0xb8, 0xe0, 0xad, 0xa0, 0xf1, 0x3d, 0x90]);
    }

    #[test]
    fn same_inputs_same_stream_different_seed_different_stream() {
        let (mut a, mut b, mut c) = (stream(1, "x"), stream(1, "x"), stream(2, "x"));
        let (x, y, z) = (a.next_u64(), b.next_u64(), c.next_u64());
        assert_eq!(x, y);
        assert_ne!(x, z);
    }
}
