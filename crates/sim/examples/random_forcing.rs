//! Writes `scenarios/random_forcing.toml`: a scenario whose forcing is drawn
//! from a seed (issue 17's scenario family), so the file is reproducible.
//!
//! ```text
//! cargo run -p vdbench-sim --example random_forcing -- 17 > scenarios/random_forcing.toml
//! ```
//!
//! 20 segments of 3 s over 60 s; per segment, from the ChaCha stream
//! `scenario.random_forcing` of the seed (crate docs, "Determinism"):
//! surge Fx ~ U[0, 30] N, then yaw moment Mz ~ U[−1.5, 1.5] N·m, both rounded
//! to 0.01 so the file reads cleanly.

use rand::Rng;

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("the seed is a whole number"))
        .unwrap_or(17);
    let mut rng = vdbench_sim::rng::stream(seed, "scenario.random_forcing");
    let round = |x: f64| (x * 100.0).round() / 100.0;
    println!("# Not a thesis scenario: random forcing, drawn from seed {seed} by");
    println!("#   cargo run -p vdbench-sim --example random_forcing -- {seed} > scenarios/random_forcing.toml");
    println!(
        "# 20 segments of 3 s: Fx ~ U[0, 30] N, Mz ~ U[-1.5, 1.5] N·m (issue 17's tuning family)."
    );
    println!("# Keys left out take their defaults; scenarios/straight.toml lists every key.\n");
    println!("name = \"random_forcing\"");
    println!("description = \"20 random 3 s segments, Fx in [0, 30] N, Mz in [-1.5, 1.5] N·m (seed {seed})\"");
    for i in 0..20 {
        let fx: f64 = round(rng.gen_range(0.0..30.0));
        let mz: f64 = round(rng.gen_range(-1.5..1.5));
        println!(
            "\n[[forcing]]\nt_start_s = {:.1}\nt_end_s = {:.1}\nfx_n = {fx:.2}\nmz_nm = {mz:.2}",
            3.0 * i as f64,
            3.0 * (i + 1) as f64
        );
    }
    println!("\n[sim]\nduration_s = 60.0\n\n[metrics]\nwarmup_s = 2.0\nsteady_state_window_s = [20.0, 60.0]");
}
