#!/usr/bin/env python3
"""A constant-velocity Kalman filter for vdbench's external-estimator protocol.

Plain Python 3 standard library only. Speaks docs/PROTOCOL.md (version 1):
reads the header and the time-ordered sensor lines from stdin, writes one
estimate row per IMU line to stdout.

State (map frame, SPEC §1: x east, y north): [x, y, vx, vy], white-noise
acceleration of power spectral density Q_ACCEL (m²/s³) on each axis. GNSS
fixes update the position with the header's gnss_sigma_m; the heading and
yaw rate are the IMU's own (AHRS heading, gyro rate), and the velocity is
reported in the body frame: (u, v) = R(psi)^T (vx, vy).

The arithmetic is written loop for loop like the Rust twin
(examples/custom-estimator/src/lib.rs, `CvKf`), so both give the same bits.

Usage: python3 cv_kf.py [--q Q_ACCEL]     (default 0.5)
"""
import math
import sys

Q_ACCEL = 0.5  # m²/s³, per axis
INIT_VEL_SIGMA_MPS = 2.0

COLUMNS = ("t_s,x_m,y_m,psi_rad,u_mps,v_mps,r_radps,"
           "var_x_m2,var_y_m2,cov_xy_m2,var_psi_rad2,var_u_m2ps2,var_v_m2ps2,"
           "cov_uv_m2ps2,var_r_rad2ps2")


def matmul(a, b):
    n, m, p = len(a), len(b), len(b[0])
    out = [[0.0] * p for _ in range(n)]
    for i in range(n):
        for j in range(p):
            acc = 0.0
            for k in range(m):
                acc += a[i][k] * b[k][j]
            out[i][j] = acc
    return out


def transpose(a):
    return [list(r) for r in zip(*a)]


class CvKf:
    def __init__(self, q_accel, gnss_sigma_m):
        self.q = q_accel
        self.r = gnss_sigma_m * gnss_sigma_m
        self.s = None  # state, None until the first fix
        self.p = None
        self.t = 0.0

    def predict(self, t):
        dt = t - self.t
        self.t = t
        if dt <= 0.0:
            return
        f = [[1.0, 0.0, dt, 0.0], [0.0, 1.0, 0.0, dt],
             [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        s = self.s
        self.s = [s[0] + dt * s[2], s[1] + dt * s[3], s[2], s[3]]
        p = matmul(matmul(f, self.p), transpose(f))
        q = self.q
        a, b, c = q * dt * dt * dt / 3.0, q * dt * dt / 2.0, q * dt
        for (i, j, v) in ((0, 0, a), (1, 1, a), (0, 2, b), (2, 0, b),
                          (1, 3, b), (3, 1, b), (2, 2, c), (3, 3, c)):
            p[i][j] += v
        self.p = p

    def gnss(self, t, x, y):
        if self.s is None:
            v0 = INIT_VEL_SIGMA_MPS * INIT_VEL_SIGMA_MPS
            self.s = [x, y, 0.0, 0.0]
            self.p = [[self.r, 0.0, 0.0, 0.0], [0.0, self.r, 0.0, 0.0],
                      [0.0, 0.0, v0, 0.0], [0.0, 0.0, 0.0, v0]]
            self.t = t
            return
        self.predict(t)
        p = self.p
        s00, s01 = p[0][0] + self.r, p[0][1]
        s10, s11 = p[1][0], p[1][1] + self.r
        det = s00 * s11 - s01 * s10
        si = [[s11 / det, -s01 / det], [-s10 / det, s00 / det]]
        k = matmul([[p[i][0], p[i][1]] for i in range(4)], si)  # P Hᵀ S⁻¹
        innov = [x - self.s[0], y - self.s[1]]
        self.s = [self.s[i] + (k[i][0] * innov[0] + k[i][1] * innov[1])
                  for i in range(4)]
        hp = [p[0], p[1]]
        khp = matmul(k, hp)
        self.p = [[p[i][j] - khp[i][j] for j in range(4)] for i in range(4)]

    def row(self, t, psi, r, heading_var, gyro_var):
        self.predict(t)
        s, p = self.s, self.p
        if math.isnan(psi):
            psi = math.atan2(s[3], s[2])
        sn, cs = math.sin(psi), math.cos(psi)
        u = cs * s[2] + sn * s[3]
        v = -sn * s[2] + cs * s[3]
        rot = [[cs, sn], [-sn, cs]]  # R(psi)ᵀ
        pv = [[p[2][2], p[2][3]], [p[3][2], p[3][3]]]
        pb = matmul(matmul(rot, pv), transpose(rot))
        vals = (t, s[0], s[1], psi, u, v, r, p[0][0], p[1][1], p[0][1],
                heading_var, pb[0][0], pb[1][1], pb[0][1], gyro_var)
        return ",".join(repr(x) for x in vals)


def main():
    q = Q_ACCEL
    args = sys.argv[1:]
    if len(args) == 2 and args[0] == "--q":
        q = float(args[1])
    elif args:
        sys.exit("usage: cv_kf.py [--q Q_ACCEL_M2PS3]")
    stdin, out = sys.stdin, sys.stdout
    first = stdin.readline().strip()
    if first != "vdbench-protocol 1":
        sys.exit("cv_kf.py speaks protocol 1, got: %r" % first)
    header = {}
    for line in stdin:
        line = line.strip()
        if line == "end_header":
            break
        key, _, value = line.partition("=")
        header[key] = value
    kf = CvKf(q, float(header["gnss_sigma_m"]))
    heading_var = float(header["heading_sigma_rad"]) ** 2
    gyro_var = float(header["gyro_sigma_radps"]) ** 2
    out.write(COLUMNS + "\n")
    for line in stdin:
        f = line.rstrip("\n").split(",")
        if f[0] == "g":
            kf.gnss(float(f[1]), float(f[2]), float(f[3]))
        elif f[0] == "i":
            if kf.s is None:
                out.write(f[1] + "\n")  # no estimate before the first fix
            else:
                out.write(kf.row(float(f[1]), float(f[2]), float(f[3]),
                                 heading_var, gyro_var) + "\n")
    out.flush()


if __name__ == "__main__":
    main()
