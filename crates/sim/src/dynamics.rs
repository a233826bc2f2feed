//! Planar rigid-body dynamics and the forcing schedule (SPEC §2).

use crate::params::{ForcingSegment, InitialState, VehicleParams};
use vdbench_types::portable;

/// Body-frame forcing (Fx (N), Fy (N), Mz (N·m)) held over one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Force {
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
}

impl Force {
    /// The sum of two forcings.
    pub fn plus(self, o: Force) -> Force {
        Force {
            fx: self.fx + o.fx,
            fy: self.fy + o.fy,
            mz: self.mz + o.mz,
        }
    }
}

/// The integrated state. ψ is kept unwrapped here (no jumps inside the
/// integrator) and wrapped only on output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct State {
    pub x: f64,
    pub y: f64,
    pub psi: f64,
    pub u: f64,
    pub v: f64,
    pub r: f64,
}

impl From<&InitialState> for State {
    fn from(i: &InitialState) -> Self {
        Self {
            x: i.x_m,
            y: i.y_m,
            psi: i.psi_rad,
            u: i.u_mps,
            v: i.v_mps,
            r: i.r_radps,
        }
    }
}

/// True body specific force a = (F − D ν)/m (SPEC §2 accelerometer truth):
/// what a perfect, level, gravity-free accelerometer reads. With Coriolis on
/// this equals ν̇ + (−r v, r u); with it off it equals ν̇.
pub(crate) fn specific_force(p: &VehicleParams, f: Force, s: &State) -> [f64; 2] {
    [
        (f.fx - p.damping_surge_nspm * s.u) / p.mass_kg,
        (f.fy - p.damping_sway_nspm * s.v) / p.mass_kg,
    ]
}

/// One explicit-Euler step of length `h` (s) (every derivative from the old state):
///
/// m (u̇ − r v) = Fx − bx u,  m (v̇ + r u) = Fy − by v,  I ṙ = Mz − bψ r,
/// ṗ = R(ψ) (u, v),  ψ̇ = r.
pub(crate) fn euler_step(p: &VehicleParams, f: Force, s: &mut State, h: f64) {
    let (sin, cos) = portable::sin_cos(s.psi);
    euler_step_trig(p, f, s, h, sin, cos);
}

/// [`euler_step`] with sin ψ and cos ψ of the old state given: the floor's
/// walk needs them for the variational equations of the same step too, and
/// computes them once (the same bits).
pub(crate) fn euler_step_trig(
    p: &VehicleParams,
    f: Force,
    s: &mut State,
    h: f64,
    sin: f64,
    cos: f64,
) {
    let [ax, ay] = specific_force(p, f, s);
    let r_dot = (f.mz - p.damping_yaw_nmsprad * s.r) / p.inertia_kgm2;
    let (u_dot, v_dot) = if p.coriolis {
        (ax + s.r * s.v, ay - s.r * s.u)
    } else {
        (ax, ay)
    };
    let x_dot = cos * s.u - sin * s.v;
    let y_dot = sin * s.u + cos * s.v;
    s.x += h * x_dot;
    s.y += h * y_dot;
    s.psi += h * s.r;
    s.u += h * u_dot;
    s.v += h * v_dot;
    s.r += h * r_dot;
}

/// Sum of the segments active at `t` (`t_start <= t < t_end`, segments add).
///
/// Times within `tol` of a boundary count as on it, matching the event
/// loop, which merges event times closer than `tol`. O(n) per query: the
/// simulator and the floor use [`ForcingCursor`]; the floor's reference
/// algorithm and the tests use this.
#[cfg(any(test, feature = "floor-reference"))]
pub(crate) fn forcing_at(segments: &[ForcingSegment], t: f64, tol: f64) -> Force {
    let mut f = Force::default();
    for s in segments {
        if t >= s.t_start_s - tol && t < s.t_end_s - tol {
            f.fx += s.fx_n;
            f.fy += s.fy_n;
            f.mz += s.mz_nm;
        }
    }
    f
}

/// [`forcing_at`] for non-decreasing query times in O(active + log n) per
/// query instead of O(n): segments enter an active set in start order and
/// leave it in end order, and the active ones are summed in segment order,
/// so the sum is bit-identical to [`forcing_at`] at the same time.
#[derive(Debug, Clone)]
pub(crate) struct ForcingCursor {
    /// Segment indices by `t_start_s`.
    by_start: Vec<usize>,
    /// Segment indices by `t_end_s`.
    by_end: Vec<usize>,
    next_start: usize,
    next_end: usize,
    /// Started and not yet ended, sorted by index (the summation order). A
    /// sorted `Vec`: few segments overlap at once, so a binary search and a
    /// short shift beat a tree's node allocation at every boundary.
    active: Vec<usize>,
    tol: f64,
}

impl ForcingCursor {
    pub(crate) fn new(segments: &[ForcingSegment], tol: f64) -> Self {
        let mut by_start: Vec<usize> = (0..segments.len()).collect();
        by_start.sort_by(|&a, &b| segments[a].t_start_s.total_cmp(&segments[b].t_start_s));
        let mut by_end: Vec<usize> = (0..segments.len()).collect();
        by_end.sort_by(|&a, &b| segments[a].t_end_s.total_cmp(&segments[b].t_end_s));
        Self {
            by_start,
            by_end,
            next_start: 0,
            next_end: 0,
            active: Vec::new(),
            tol,
        }
    }

    /// The forcing at `t`, which must not be earlier than the previous query.
    pub(crate) fn at(&mut self, segments: &[ForcingSegment], t: f64) -> Force {
        let tol = self.tol;
        while let Some(&i) = self.by_start.get(self.next_start) {
            if t < segments[i].t_start_s - tol {
                break;
            }
            if let Err(pos) = self.active.binary_search(&i) {
                self.active.insert(pos, i);
            }
            self.next_start += 1;
        }
        while let Some(&i) = self.by_end.get(self.next_end) {
            if t < segments[i].t_end_s - tol {
                break;
            }
            if let Ok(pos) = self.active.binary_search(&i) {
                self.active.remove(pos);
            }
            self.next_end += 1;
        }
        let mut f = Force::default();
        for &i in &self.active {
            let s = &segments[i];
            // An ended segment is removed above; one not yet started is never
            // inserted, so this is forcing_at's predicate.
            f.fx += s.fx_n;
            f.fy += s.fy_n;
            f.mz += s.mz_nm;
        }
        f
    }
}

/// Every segment start and end, sorted, with near-duplicates (closer than
/// `tol`) removed: the times at which the forcing may change.
pub(crate) fn forcing_boundaries(segments: &[ForcingSegment], tol: f64) -> Vec<f64> {
    let mut b: Vec<f64> = segments
        .iter()
        .flat_map(|s| [s.t_start_s, s.t_end_s])
        .collect();
    b.sort_by(f64::total_cmp);
    b.dedup_by(|later, earlier| *later - *earlier <= tol);
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::presets::segment as seg;

    #[test]
    fn one_euler_step_by_hand() {
        // m = 20, I = 5, bx = 10, by = 40, bψ = 5; state ψ = 0, u = 1, v = 0.5, r = 0.2;
        // F = (20, 4, 1), h = 0.1.
        let p = VehicleParams::default();
        let f = Force {
            fx: 20.0,
            fy: 4.0,
            mz: 1.0,
        };
        let mut s = State {
            x: 1.0,
            y: 2.0,
            psi: 0.0,
            u: 1.0,
            v: 0.5,
            r: 0.2,
        };
        // ax = (20 − 10·1)/20 = 0.5, ay = (4 − 40·0.5)/20 = −0.8
        assert_eq!(specific_force(&p, f, &s), [0.5, -0.8]);
        euler_step(&p, f, &mut s, 0.1);
        // u̇ = 0.5 + 0.2·0.5 = 0.6, v̇ = −0.8 − 0.2·1 = −1.0, ṙ = (1 − 1)/5 = 0,
        // ẋ = u = 1, ẏ = v = 0.5, ψ̇ = 0.2.
        let want = State {
            x: 1.1,
            y: 2.05,
            psi: 0.02,
            u: 1.06,
            v: 0.4,
            r: 0.2,
        };
        for (a, b) in [
            (s.x, want.x),
            (s.y, want.y),
            (s.psi, want.psi),
            (s.u, want.u),
            (s.v, want.v),
            (s.r, want.r),
        ] {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
    }

    #[test]
    fn euler_step_without_coriolis_and_rotated_heading() {
        let p = VehicleParams {
            coriolis: false,
            ..VehicleParams::default()
        };
        let f = Force {
            fx: 0.0,
            fy: 0.0,
            mz: 0.0,
        };
        // ψ = 90°: body forward is map north; u = 2, v = 1 → ẋ = −1, ẏ = 2.
        let mut s = State {
            x: 0.0,
            y: 0.0,
            psi: std::f64::consts::FRAC_PI_2,
            u: 2.0,
            v: 1.0,
            r: 0.5,
        };
        euler_step(&p, f, &mut s, 0.01);
        assert!((s.x + 0.01).abs() < 1e-15 && (s.y - 0.02).abs() < 1e-15);
        // u̇ = −10·2/20 = −1, v̇ = −40·1/20 = −2 (no ±r terms), ṙ = −5·0.5/5 = −0.5.
        assert!((s.u - 1.99).abs() < 1e-15);
        assert!((s.v - 0.98).abs() < 1e-15);
        assert!((s.r - 0.495).abs() < 1e-15);
    }

    #[test]
    fn segments_are_half_open_and_add() {
        let segs = [
            seg(0.0, 10.0, 20.0, 0.0, 1.0),
            seg(5.0, 15.0, -5.0, 2.0, 0.0),
        ];
        let tol = 1e-9;
        assert_eq!(
            forcing_at(&segs, 0.0, tol),
            Force {
                fx: 20.0,
                fy: 0.0,
                mz: 1.0
            }
        );
        assert_eq!(
            forcing_at(&segs, 5.0, tol),
            Force {
                fx: 15.0,
                fy: 2.0,
                mz: 1.0
            }
        );
        assert_eq!(
            forcing_at(&segs, 10.0, tol),
            Force {
                fx: -5.0,
                fy: 2.0,
                mz: 0.0
            }
        );
        assert_eq!(forcing_at(&segs, 15.0, tol), Force::default());
        // Within tol of a boundary counts as on it.
        assert_eq!(forcing_at(&segs, 10.0 - 1e-12, tol).fx, -5.0);
        assert_eq!(forcing_boundaries(&segs, tol), vec![0.0, 5.0, 10.0, 15.0]);
    }

    #[test]
    fn cursor_equals_forcing_at_on_overlapping_segments() {
        let segs = [
            seg(0.0, 10.0, 20.0, 0.0, 1.0),
            seg(5.0, 15.0, -5.0, 2.0, 0.0),
            seg(5.0, 6.0, 0.1, 0.2, 0.3),
            seg(12.0, 13.0, 1.0 / 3.0, 0.0, 0.0),
        ];
        let tol = 1e-9;
        let mut c = ForcingCursor::new(&segs, tol);
        for k in 0..400 {
            let t = f64::from(k) * 0.05;
            assert_eq!(c.at(&segs, t), forcing_at(&segs, t, tol), "t = {t}");
        }
    }
}
