#!/usr/bin/env python3
"""The thesis cascade (SPEC §3) written with FilterPy's ``KalmanFilter``.

The peer of the Rust cascade for BENCHMARKS.md: the same equations with the
same defaults (``CascadeParams::default()`` and ``SensorNoise::default()`` of
crates/estimator), run over the same sensor streams (CSV files written by the
``peer_export`` bench of crates/estimator). It checks that it reproduces the
Rust estimates (that proves it is the same computation) and times itself.

What a user would write with FilterPy: one ``KalmanFilter(dim_x=9, dim_z=8)``
for the body frame and one ``KalmanFilter(dim_x=6, dim_z=6)`` for the hybrid
frame, ``predict(F=, Q=)`` and ``update(z, R=, H=)`` per iteration (FilterPy's
update is the Joseph form, as SPEC §3.6 asks). FilterPy has no row skipping
and no angle residual, so, exactly as ``kalman::update_dense`` does, a skipped
row gets a zero H row, unit variance and zero innovation, and the heading
measurement is moved to ``x_psi + wrap(z_psi - x_psi)`` so that the residual
FilterPy forms is the wrapped innovation. P is symmetrised after each predict
and update, as the Rust Kalman core does.

Usage: cascade_filterpy.py DIR [--reps N] [--check-iterations K]
DIR holds gnss.csv, imu.csv and rust_estimates.csv.
"""

import argparse
import csv
import math
import statistics
import sys
import time

import numpy as np
from filterpy.kalman import KalmanFilter

TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """(−π, π], as vdbench_types::wrap_angle (rem_euclid then shift)."""
    if not math.isfinite(a):
        return a
    w = math.fmod(a, TWO_PI)
    if w < 0.0:
        w += TWO_PI
    if w > math.pi:
        w -= TWO_PI
    return w


# --- SensorNoise::default() (SPEC §2 Table 3) ---------------------------------
GNSS_SIGMA_M = 2.5
GNSS_RATE_HZ = 1.0
HEADING_SIGMA_RAD = math.radians(5.0)
GYRO_SIGMA_RADPS = math.radians(5.0)
ACCEL_SIGMA_MPS2 = 0.6

# --- CascadeParams::default() --------------------------------------------------
G_MAX = 10.0  # both profiles (SPEC §3.1)
C_SMOOTH, C_SCALE, C_HALF = 0.15, 0.1, 0.1  # sliding profile of the GNSS rows
N_WINDOW = 2  # moving-mean length n (SPEC §3.3)
BETA = 1.0  # open-loop velocity bias factor
JERK_PSD = (1.0, 1.0, 1.0)  # BodyProcessNoise::TUNED (white jerk per axis x, y, ψ)
HYBRID_DENSITY = (0.01, 0.01, 1e6, 1e6, 1e6, 1e6)  # HybridProcessNoise::TUNED
VEL0_SIGMA, ALPHA0_SIGMA = 1.0, 1.0  # InitialCovariance defaults

# Body state [x_r, y_r, ψ, u, v, r, a_x, a_y, α]; hybrid [x_m, y_m, ψ, u, v, r].
PSI, U, V, R_ = 2, 3, 4, 5


def sliding_gain(age_s, period_s, fresh):
    """GainProfile::gain for the sliding kind (SPEC §3.1, eq 25)."""
    t1 = C_SMOOTH * period_s
    t2 = C_SCALE * period_s
    if not (t1 + t2 > 0.0):
        return 1.0 if fresh else G_MAX
    dt = max(age_s, 0.0)

    def ramp(d, half_life):
        exponent = 0.0 if d == 0.0 else d / half_life
        return max(G_MAX * 2.0 ** (-exponent), 1.0)

    if dt < t1:
        return ramp(dt, C_HALF * t1)
    if dt < t1 + t2:
        return ramp(t1 + t2 - dt, C_HALF * t2)
    return G_MAX


def binary_gain(fresh):
    """GainProfile::gain for the binary kind."""
    return 1.0 if fresh else G_MAX


def body_F(dt):
    """Eq 12 as printed: [[I, dt I, 0], [0, I, dt I], [0, 0, I]]."""
    f = np.eye(9)
    for axis in range(3):
        f[axis, 3 + axis] = dt
        f[3 + axis, 6 + axis] = dt
    return f


def body_Q(dt):
    """White jerk per axis, the standard constant-acceleration block."""
    q = np.zeros((9, 9))
    t, t2 = dt, dt * dt
    t3, t4, t5 = t2 * t, t2 * t2, t2 * t2 * t
    block = np.array(
        [
            [t5 / 20.0, t4 / 8.0, t3 / 6.0],
            [t4 / 8.0, t3 / 3.0, t2 / 2.0],
            [t3 / 6.0, t2 / 2.0, t],
        ]
    )
    for axis in range(3):
        ix = [axis, 3 + axis, 6 + axis]
        q[np.ix_(ix, ix)] = block * JERK_PSD[axis]
    return q


def hybrid_F(psi, dt):
    """Eq 49: the rotation written into F, evaluated at ψ̂."""
    s, c = math.sin(psi), math.cos(psi)
    f = np.eye(6)
    f[0, 3] = c * dt
    f[0, 4] = -s * dt
    f[1, 3] = s * dt
    f[1, 4] = c * dt
    return f


H_BODY = np.eye(8, 9)
H_HYBRID = np.eye(6)


def symmetrise(kf):
    kf.P = 0.5 * (kf.P + kf.P.T)


def masked_update(kf, z, r_var, h_full, angle_row):
    """kf.update with unusable rows masked out (as kalman::update_dense)."""
    m = len(z)
    h = h_full.copy()
    zz = np.zeros((m, 1))
    rr = np.zeros((m, m))
    used = 0
    for i in range(m):
        zi, ri = z[i], r_var[i]
        if math.isfinite(zi) and math.isfinite(ri) and ri > 0.0:
            if i == angle_row:
                prior = float(h[i] @ kf.x[:, 0])
                zi = prior + wrap_angle(zi - prior)
            zz[i, 0] = zi
            rr[i, i] = ri
            used += 1
        else:
            h[i, :] = 0.0
            rr[i, i] = 1.0
    if used == 0:
        return
    kf.update(zz, R=rr, H=h)
    symmetrise(kf)


class CascadePeer:
    """Cascade (SPEC §3) with the defaults of CascadeParams::default()."""

    def __init__(self):
        self.pending = None
        self.last_fix_t = math.nan
        self.running = False

    def on_gnss(self, t, x, y):
        if not (math.isfinite(t) and math.isfinite(x) and math.isfinite(y)):
            return
        if t <= self.last_fix_t:
            return
        self.last_fix_t = t
        self.pending = (t, x, y)

    def _initialise(self, imu, fix):
        t, psi_imu, r_imu, ax, ay = imu
        psi0 = wrap_angle(psi_imu)
        self.body = KalmanFilter(dim_x=9, dim_z=8)
        self.body.x = np.zeros((9, 1))
        self.body.x[PSI, 0] = psi0
        sg, sp, sr, sa = GNSS_SIGMA_M, HEADING_SIGMA_RAD, GYRO_SIGMA_RADPS, ACCEL_SIGMA_MPS2
        self.body.P = np.diag(np.array([sg, sg, sp, VEL0_SIGMA, VEL0_SIGMA, sr, sa, sa, ALPHA0_SIGMA]) ** 2)
        self.hybrid = KalmanFilter(dim_x=6, dim_z=6)
        self.hybrid.x = np.array([[fix[1]], [fix[2]], [psi0], [0.0], [0.0], [0.0]])
        self.hybrid.P = np.diag(np.array([sg, sg, sp, VEL0_SIGMA, VEL0_SIGMA, sr]) ** 2)
        self.t_prev = t
        self.a_prev = (ax, ay)
        self.r_prev = r_imu
        self.ring = [(fix[0], (0.0, 0.0))]  # the last n + 1 (t, b)
        self.b = (0.0, 0.0)
        self.fix_map = (fix[1], fix[2])
        self.fix_t = fix[0]
        self.psi_at_fix_imu = psi_imu
        self.psi_at_fix_est = psi0
        self.v_fd = (math.nan, math.nan)
        self.fd_span = math.nan
        self.running = True

    def on_imu(self, imu):
        """One iteration; returns True when an estimate was produced."""
        t, psi_imu, r_imu, ax, ay = imu
        if not math.isfinite(t):
            return False
        if not self.running:
            fix = self.pending
            if fix is None or fix[0] > t:
                return False
            self.pending = None
            self._initialise(imu, fix)
            return True
        if not (t > self.t_prev):
            return False
        fresh = self.pending
        self.pending = None
        self._iterate(imu, fresh)
        return True

    def _iterate(self, imu, fresh):
        t, psi_imu, r_imu, ax, ay = imu
        dt = t - self.t_prev
        body, hybrid = self.body, self.hybrid
        v_prev = (body.x[U, 0], body.x[V, 0])
        p_vel_prev = (body.P[U, U], body.P[V, V])

        # 1. Predict (F·x, F P Fᵀ + Q), symmetrise, wrap ψ.
        body.predict(F=body_F(dt), Q=body_Q(dt))
        symmetrise(body)
        body.x[PSI, 0] = wrap_angle(body.x[PSI, 0])
        hybrid.predict(F=hybrid_F(hybrid.x[PSI, 0], dt), Q=np.diag(HYBRID_DENSITY) * dt)
        symmetrise(hybrid)
        hybrid.x[PSI, 0] = wrap_angle(hybrid.x[PSI, 0])

        # 2. A fresh fix into the discrete-time body frame (§3.2) and v_fd (§3.3).
        if fresh is not None:
            psi_ref = self.psi_at_fix_imu if math.isfinite(self.psi_at_fix_imu) else self.psi_at_fix_est
            s, c = math.sin(psi_ref), math.cos(psi_ref)
            dx, dy = fresh[1] - self.fix_map[0], fresh[2] - self.fix_map[1]
            self.b = (self.b[0] + (c * dx + s * dy), self.b[1] + (-s * dx + c * dy))
            self.ring.append((fresh[0], self.b))
            del self.ring[: -(N_WINDOW + 1)]
            if len(self.ring) == N_WINDOW + 1:
                (t_old, b_old), (t_new, b_new) = self.ring[0], self.ring[-1]
                span = t_new - t_old
                if span > 0.0:
                    v = ((b_new[0] - b_old[0]) / span, (b_new[1] - b_old[1]) / span)
                    self.v_fd = (BETA * v[0], BETA * v[1])
                    self.fd_span = span
            self.fix_map = (fresh[1], fresh[2])
            self.fix_t = fresh[0]
            self.psi_at_fix_imu = psi_imu

        # 3. Gains (§3.1).
        age = 0.0 if fresh is not None else t - self.fix_t
        g_g = sliding_gain(age, 1.0 / GNSS_RATE_HZ, fresh is not None)
        g_i = binary_gain(True)

        # 4. Pseudo-measurements (§3.4–3.5), the thesis mean.
        v_tr = (
            v_prev[0] + 0.5 * (self.a_prev[0] + ax) * dt,
            v_prev[1] + 0.5 * (self.a_prev[1] + ay) * dt,
        )
        var_fd = 2.0 * GNSS_SIGMA_M * GNSS_SIGMA_M * g_g / (self.fd_span * self.fd_span)
        z_v, var_v = [math.nan, math.nan], [math.nan, math.nan]
        for a in range(2):
            var_tr = p_vel_prev[a] + 0.5 * dt * dt * ACCEL_SIGMA_MPS2 * ACCEL_SIGMA_MPS2
            if not math.isfinite(self.v_fd[a]):
                continue
            if not (math.isfinite(v_tr[a]) and math.isfinite(var_tr)):
                z_v[a], var_v[a] = self.v_fd[a], var_fd
            else:
                z_v[a], var_v[a] = 0.5 * (self.v_fd[a] + v_tr[a]), 0.5 * var_fd

        # 5. Body filter update (§3.6).
        var_g = GNSS_SIGMA_M * GNSS_SIGMA_M * g_g
        var_psi = HEADING_SIGMA_RAD * HEADING_SIGMA_RAD * g_i
        var_r = GYRO_SIGMA_RADPS * GYRO_SIGMA_RADPS * g_i
        var_a = ACCEL_SIGMA_MPS2 * ACCEL_SIGMA_MPS2 * g_i
        zb = [self.b[0], self.b[1], psi_imu, z_v[0], z_v[1], r_imu, ax, ay]
        rb = [var_g, var_g, var_psi, var_v[0], var_v[1], var_r, var_a, var_a]
        masked_update(body, zb, rb, H_BODY, PSI)
        body.x[PSI, 0] = wrap_angle(body.x[PSI, 0])

        # 6. Hybrid filter update (§3.7, eq 51).
        bx = body.x[:, 0]
        zh = [self.fix_map[0], self.fix_map[1], bx[PSI], bx[U], bx[V], bx[R_]]
        rh = [var_g, var_g, var_psi, var_v[0], var_v[1], var_r]
        masked_update(hybrid, zh, rh, H_HYBRID, PSI)
        hybrid.x[PSI, 0] = wrap_angle(hybrid.x[PSI, 0])

        if fresh is not None:
            self.psi_at_fix_est = body.x[PSI, 0]
        self.t_prev = t
        self.a_prev = (ax, ay)
        self.r_prev = r_imu

    def row(self):
        """[t, body x (9), body var (9), hybrid x_m, y_m, var_x, var_y] as rust_estimates.csv."""
        return (
            [self.t_prev]
            + list(self.body.x[:, 0])
            + list(np.diag(self.body.P))
            + [self.hybrid.x[0, 0], self.hybrid.x[1, 0], self.hybrid.P[0, 0], self.hybrid.P[1, 1]]
        )


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def run(gnss, imu, record):
    """The driver's merge rule: every fix with t ≤ an IMU sample's time first."""
    peer = CascadePeer()
    out = []
    g = 0
    for sample in imu:
        while g < len(gnss) and gnss[g][0] <= sample[0]:
            peer.on_gnss(*gnss[g])
            g += 1
        if peer.on_imu(sample) and record:
            out.append(peer.row())
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--reps", type=int, default=5, help="timed replays of the whole stream")
    ap.add_argument("--check-iterations", type=int, default=200, help="iterations compared to 1e-6")
    args = ap.parse_args()

    _, gnss = read_csv(f"{args.dir}/gnss.csv")
    _, imu = read_csv(f"{args.dir}/imu.csv")
    header, rust = read_csv(f"{args.dir}/rust_estimates.csv")
    ncols = 1 + 9 + 9 + 4
    rust = [r[:ncols] for r in rust]

    peer = run(gnss, imu, record=True)
    if len(peer) != len(rust):
        print(f"FAIL: {len(peer)} peer estimates, {len(rust)} Rust estimates")
        return 1
    # Compare: absolute difference scaled by max(1, |value|) (relative for big values).
    def worst(rows_a, rows_b):
        w, where = 0.0, None
        for i, (a, b) in enumerate(zip(rows_a, rows_b)):
            for j in range(ncols):
                d = abs(a[j] - b[j]) / max(1.0, abs(b[j]))
                if d > w:
                    w, where = d, (i, header[j])
        return w, where

    k = min(args.check_iterations, len(rust))
    w_first, where_first = worst(peer[:k], rust[:k])
    w_all, where_all = worst(peer, rust)
    print(
        f"equality: first {k} iterations max scaled diff {w_first:.2e} (at {where_first}); "
        f"all {len(rust)}: {w_all:.2e} (at {where_all})"
    )
    ok = w_first <= 1e-6

    times = []
    for _ in range(args.reps):
        start = time.perf_counter()
        run(gnss, imu, record=False)
        times.append((time.perf_counter() - start) / len(imu))
    med = statistics.median(times)
    print(
        f"filterpy cascade: iterations={len(imu)} reps={args.reps} "
        f"median_ns_per_iteration={med * 1e9:.1f} min={min(times) * 1e9:.1f}"
    )
    if not ok:
        print("FAIL: the peer does not reproduce the Rust cascade to 1e-6")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
