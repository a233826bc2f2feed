#!/usr/bin/env python3
"""The thesis cascade (SPEC §3) written with FilterPy's ``KalmanFilter``.

The peer of the Rust cascade for BENCHMARKS.md: the same equations with the
same defaults (``CascadeParams::default()`` and ``SensorNoise::default()`` of
crates/estimator, read from the params.txt that the ``peer_export`` bench
writes), run over the same sensor streams (CSV files written by that bench).
It checks that it reproduces the Rust estimates (that proves it is the same
computation) and times itself.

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
DIR holds gnss.csv, imu.csv, rust_estimates.csv and params.txt.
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


# The thesis variants this peer implements: CascadeParams::default() at the
# time of writing. params.txt (written by peer_export from the Rust defaults)
# must name exactly these; its numbers are used as they are.
SUPPORTED_VARIANTS = {
    "psi_ref": "ImuAtPreviousFix",
    "trapezoid_frame": "Body",
    "combination": "Mean",
    "body_model": "Thesis",
    "body_frame": "Thesis",
    "velocity_gain": "SameAsGnss",
    "hybrid_twist_variance": "PseudoMeasurement",
    "hybrid_model": "Thesis",
    "rate": "Imu",
}

# Body state [x_r, y_r, ψ, u, v, r, a_x, a_y, α]; hybrid [x_m, y_m, ψ, u, v, r].
PSI, U, V, R_ = 2, 3, 4, 5


class Params:
    """The cascade's defaults as peer_export wrote them (params.txt)."""

    def __init__(self, path):
        kv = {}
        with open(path) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    kv[k] = v
        bad = {k: kv.get(k) for k, v in SUPPORTED_VARIANTS.items() if kv.get(k) != v}
        if bad:
            raise SystemExit(f"peer implements only {SUPPORTED_VARIANTS}; params.txt has {bad}")
        num = lambda k: float(kv[k])  # noqa: E731
        nums = lambda k: [float(v) for v in kv[k].split(",")]  # noqa: E731
        self.gnss_sigma = num("gnss_sigma_m")
        self.gnss_period = 1.0 / num("gnss_rate_hz")
        self.imu_period = 1.0 / num("imu_rate_hz")
        self.psi_sigma = num("heading_sigma_rad")
        self.gyro_sigma = num("gyro_sigma_radps")
        self.accel_sigma = num("accel_sigma_mps2")
        self.gnss_gain = Gain(kv, "gnss_gain")
        self.imu_gain = Gain(kv, "imu_gain")
        self.n = int(kv["n"])
        self.beta = num("beta")
        if "body_q.white_jerk_psd" in kv:
            self.body_q = ("white_jerk", nums("body_q.white_jerk_psd"))
        elif "body_q.diagonal_density" in kv:
            self.body_q = ("diagonal", nums("body_q.diagonal_density"))
        else:
            raise SystemExit(f"unsupported body_q {kv.get('body_q')}")
        self.hybrid_density = np.array(nums("hybrid_q.density"))
        self.p0 = {k: num("p0." + k) for k in (
            "position_sigma_m", "heading_sigma_rad", "velocity_sigma_mps",
            "yaw_rate_sigma_radps", "accel_sigma_mps2", "yaw_accel_sigma_radps2")}


class Gain:
    """GainProfile::gain (SPEC §3.1, eq 25; gain.rs), every profile kind."""

    def __init__(self, kv, name):
        self.kind = kv[f"{name}.kind"]
        self.g_max = float(kv[f"{name}.g_max"])
        self.c_smooth = float(kv[f"{name}.c_smooth"])
        self.c_scale = float(kv[f"{name}.c_scale"])
        self.c_half = float(kv[f"{name}.c_half"])
        if self.kind not in ("Sliding", "Binary", "None"):
            raise SystemExit(f"unsupported gain kind {self.kind}")

    def binary(self, fresh):
        return 1.0 if fresh else self.g_max

    def ramp(self, d, half_life):
        exponent = 0.0 if d == 0.0 else d / half_life
        return max(self.g_max * 2.0 ** (-exponent), 1.0)

    def gain(self, age_s, period_s, fresh):
        if self.kind == "None":
            return 1.0
        if self.kind == "Binary":
            return self.binary(fresh)
        t1 = self.c_smooth * period_s
        t2 = self.c_scale * period_s
        if not (t1 + t2 > 0.0):
            return self.binary(fresh)
        dt = max(age_s, 0.0)
        infinite = self.g_max == math.inf
        if dt < t1:
            return 1.0 if infinite else self.ramp(dt, self.c_half * t1)
        if dt < t1 + t2:
            return 1.0 if infinite else self.ramp(t1 + t2 - dt, self.c_half * t2)
        return self.g_max


def body_F(dt):
    """Eq 12 as printed: [[I, dt I, 0], [0, I, dt I], [0, 0, I]]."""
    f = np.eye(9)
    for axis in range(3):
        f[axis, 3 + axis] = dt
        f[3 + axis, 6 + axis] = dt
    return f


def body_Q(dt, body_q):
    """White jerk per axis (the standard constant-acceleration block), or
    diag(density)·dt."""
    kind, values = body_q
    if kind == "diagonal":
        return np.diag(np.array(values) * dt)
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
        q[np.ix_(ix, ix)] = block * values[axis]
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

    def __init__(self, params):
        self.p = params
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
        p0 = self.p.p0
        if math.isfinite(psi_imu):
            psi0, sp = wrap_angle(psi_imu), p0["heading_sigma_rad"]
        else:  # no AHRS heading: 0, at least as uncertain as a uniform heading
            psi0, sp = 0.0, max(p0["heading_sigma_rad"], math.pi / math.sqrt(3.0))
        sg, sv, sr = p0["position_sigma_m"], p0["velocity_sigma_mps"], p0["yaw_rate_sigma_radps"]
        sa, sal = p0["accel_sigma_mps2"], p0["yaw_accel_sigma_radps2"]
        self.body = KalmanFilter(dim_x=9, dim_z=8)
        self.body.x = np.zeros((9, 1))
        self.body.x[PSI, 0] = psi0
        self.body.P = np.diag(np.array([sg, sg, sp, sv, sv, sr, sa, sa, sal]) ** 2)
        self.hybrid = KalmanFilter(dim_x=6, dim_z=6)
        self.hybrid.x = np.array([[fix[1]], [fix[2]], [psi0], [0.0], [0.0], [0.0]])
        self.hybrid.P = np.diag(np.array([sg, sg, sp, sv, sv, sr]) ** 2)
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
        body, hybrid, prm = self.body, self.hybrid, self.p
        v_prev = (body.x[U, 0], body.x[V, 0])
        p_vel_prev = (body.P[U, U], body.P[V, V])

        # 1. Predict (F·x, F P Fᵀ + Q), symmetrise, wrap ψ.
        body.predict(F=body_F(dt), Q=body_Q(dt, prm.body_q))
        symmetrise(body)
        body.x[PSI, 0] = wrap_angle(body.x[PSI, 0])
        hybrid.predict(F=hybrid_F(hybrid.x[PSI, 0], dt), Q=np.diag(prm.hybrid_density * dt))
        symmetrise(hybrid)
        hybrid.x[PSI, 0] = wrap_angle(hybrid.x[PSI, 0])

        # 2. A fresh fix into the discrete-time body frame (§3.2) and v_fd (§3.3).
        if fresh is not None:
            psi_ref = self.psi_at_fix_imu if math.isfinite(self.psi_at_fix_imu) else self.psi_at_fix_est
            s, c = math.sin(psi_ref), math.cos(psi_ref)
            dx, dy = fresh[1] - self.fix_map[0], fresh[2] - self.fix_map[1]
            self.b = (self.b[0] + (c * dx + s * dy), self.b[1] + (-s * dx + c * dy))
            self.ring.append((fresh[0], self.b))
            del self.ring[: -(prm.n + 1)]
            if len(self.ring) == prm.n + 1:
                (t_old, b_old), (t_new, b_new) = self.ring[0], self.ring[-1]
                span = t_new - t_old
                if span > 0.0:
                    v = ((b_new[0] - b_old[0]) / span, (b_new[1] - b_old[1]) / span)
                    self.v_fd = (prm.beta * v[0], prm.beta * v[1])
                    self.fd_span = span
            self.fix_map = (fresh[1], fresh[2])
            self.fix_t = fresh[0]
            self.psi_at_fix_imu = psi_imu

        # 3. Gains (§3.1).
        age = 0.0 if fresh is not None else t - self.fix_t
        g_g = prm.gnss_gain.gain(age, prm.gnss_period, fresh is not None)
        g_i = prm.imu_gain.gain(0.0, prm.imu_period, True)

        # 4. Pseudo-measurements (§3.4–3.5), the thesis mean.
        v_tr = (
            v_prev[0] + 0.5 * (self.a_prev[0] + ax) * dt,
            v_prev[1] + 0.5 * (self.a_prev[1] + ay) * dt,
        )
        sg, sa = prm.gnss_sigma, prm.accel_sigma
        var_fd = 2.0 * sg * sg * g_g / (self.fd_span * self.fd_span)
        z_v, var_v = [math.nan, math.nan], [math.nan, math.nan]
        for a in range(2):
            var_tr = p_vel_prev[a] + 0.5 * dt * dt * sa * sa
            if not math.isfinite(self.v_fd[a]):
                continue
            if not (math.isfinite(v_tr[a]) and math.isfinite(var_tr)):
                z_v[a], var_v[a] = self.v_fd[a], var_fd
            else:
                z_v[a], var_v[a] = 0.5 * (self.v_fd[a] + v_tr[a]), 0.5 * var_fd

        # 5. Body filter update (§3.6).
        var_g = sg * sg * g_g
        var_psi = prm.psi_sigma * prm.psi_sigma * g_i
        var_r = prm.gyro_sigma * prm.gyro_sigma * g_i
        var_a = sa * sa * g_i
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


def run(params, gnss, imu, record):
    """The driver's merge rule: every fix with t ≤ an IMU sample's time first."""
    peer = CascadePeer(params)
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
    params = Params(f"{args.dir}/params.txt")
    ncols = 1 + 9 + 9 + 4
    rust = [r[:ncols] for r in rust]

    peer = run(params, gnss, imu, record=True)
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
        run(params, gnss, imu, record=False)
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
