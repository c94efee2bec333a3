"""An independent implementation of the isolator model of docs/model.md (§2-§4),
written from the spec with numpy and scipy (scipy.special Bessel functions,
brentq roots, adaptive quadrature for the mode normalisation, the dual
assembly with rod limbs as substructures). It shares no code with the Rust
crate; the validation compares the two.

Conventions (docs/model.md §1): SI units, z down, axial force positive in tension,
complex amplitudes with exp(j w t).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import integrate, optimize, special

G0 = 9.80665


@dataclass
class Plate:
    a: float
    D: float
    rho_h: float
    eta: float
    hysteretic: bool
    omegas: np.ndarray  # (N,)
    phi: np.ndarray  # (N, 6) mode shapes at the joints
    R: np.ndarray  # (6, 6) residual flexibility


def clamped_roots(m: int, lam_max: float) -> list[float]:
    """Roots of J_m(x) I_{m+1}(x) + I_m(x) J_{m+1}(x) = 0 below lam_max."""

    def f(x):
        # divide by exp(x) (ive) to avoid overflow
        return special.jv(m, x) * special.ive(m + 1, x) + special.ive(m, x) * special.jv(m + 1, x)

    xs = np.arange(max(0.3, 0.5 * m), lam_max + 0.1, 0.1)
    vals = f(xs)
    roots = []
    for k in range(len(xs) - 1):
        if vals[k] == 0.0:
            roots.append(xs[k])
        elif vals[k] * vals[k + 1] < 0:
            roots.append(optimize.brentq(f, xs[k], xs[k + 1], xtol=1e-15, rtol=1e-15, maxiter=200))
    return [r for r in roots if r < lam_max]


def plate_modes(count: int):
    """(m, lam, is_sin) of the `count` lowest modes, a pair never split."""
    lam_max = 2.0 * math.sqrt(4.0 * count) + 6.0
    while True:
        found = []
        m = 0
        while True:
            rs = clamped_roots(m, lam_max)
            if not rs:
                break
            found += [(r, m) for r in rs]
            m += 1
        if sum(1 if mm == 0 else 2 for _, mm in found) >= count + 2:
            break
        lam_max *= 1.3
    found.sort()
    modes = []
    for lam, m in found:
        if len(modes) >= count:
            break
        modes.append((m, lam, False))
        if m > 0:
            modes.append((m, lam, True))
    return modes


def radial(m, lam, rho):
    return special.jv(m, lam * rho) - special.jv(m, lam) / special.iv(m, lam) * special.iv(m, lam * rho)


def green(a, D, p, q):
    z = complex(p[0], p[1])
    zeta = complex(q[0], q[1])
    d2 = abs(z - zeta) ** 2
    a2 = a * a
    log_term = 0.0 if d2 == 0.0 else d2 * math.log(a2 * d2 / abs(a2 - z * zeta.conjugate()) ** 2)
    return (log_term + (a2 - abs(z) ** 2) * (a2 - abs(zeta) ** 2) / a2) / (16 * math.pi * D)


def build_plate(f: dict, bottom: np.ndarray) -> Plate:
    E, h, nu, rho, a = f["youngs_modulus"], f["thickness"], f["poisson_ratio"], f["density"], f["radius"]
    D = E * h**3 / (12 * (1 - nu * nu))
    rho_h = rho * h
    modes = plate_modes(int(f.get("modes", 30)))
    omegas, phi = [], []
    r = np.hypot(bottom[:, 0], bottom[:, 1])
    th = np.arctan2(bottom[:, 1], bottom[:, 0])
    for m, lam, is_sin in modes:
        nr, _ = integrate.quad(lambda x: radial(m, lam, x) ** 2 * x, 0.0, 1.0, limit=400, epsabs=0, epsrel=1e-13)
        eps = 2.0 if m == 0 else 1.0
        s = 1.0 / math.sqrt(rho_h * a * a * nr * math.pi * eps)
        ang = np.sin(m * th) if is_sin else np.cos(m * th)
        phi.append(s * radial(m, lam, r / a) * ang)
        omegas.append(lam * lam / (a * a) * math.sqrt(D / rho_h))
    omegas = np.array(omegas)
    phi = np.array(phi)
    Gst = np.array([[green(a, D, bottom[i], bottom[j]) for j in range(6)] for i in range(6)])
    R = np.zeros((6, 6))
    if f.get("residual_flexibility", True):
        R = Gst - (phi.T / omegas**2) @ phi
    return Plate(a, D, rho_h, f.get("loss_factor", 0.0), f.get("damping_model", "viscous") == "hysteretic", omegas, phi, R)


def read_table(path: Path):
    rows = []
    for line in path.read_text().splitlines():
        t = line.strip()
        if not t or t.startswith("#"):
            continue
        try:
            rows.append([float(x) for x in t.split(",")])
        except ValueError:
            continue  # header
    rows = np.array(rows)
    freq = rows[:, 0]
    Y = (rows[:, 1::2] + 1j * rows[:, 2::2]).reshape(-1, 6, 6)
    return freq, Y


class Isolator:
    def __init__(self, cfg: dict, base: Path | None = None):
        src, jn, lb, fd = cfg["source"], cfg["joints"], cfg["limbs"], cfg["foundation"]
        self.top = np.array(jn["top"], float)
        self.bottom = np.array(jn["bottom"], float)
        self.tj = [int(t) - 1 for t in lb["top_joint"]]
        self.k = np.array(lb["stiffness"], float)
        self.c = np.array(lb["damping"], float)
        self.ml = np.array(lb.get("mass", [0.0] * 6), float)
        # lines, G
        B = self.top[self.tj]
        d = B - self.bottom
        self.S = d / np.linalg.norm(d, axis=1)[:, None]
        self.G = np.vstack([self.S.T, np.cross(self.bottom, self.S).T])
        # source
        r, h, rho = src["radius"], src["height"], src["density"]
        self.mass = rho * math.pi * r * r * h
        ixx = self.mass * (3 * r * r + h * h) / 12
        izz = self.mass * r * r / 2
        self.MS = np.diag([self.mass] * 3 + [ixx, ixx, izz])
        self.cm = np.array(src["centre"]) if "centre" in src else np.array([0.0, 0.0, self.top[0, 2] - h / 2])
        self.JS = np.hstack([self.S, np.cross(B - self.cm, self.S)])
        self.Dz = self.S[:, 2].copy()
        # static solution and joint masses
        W = np.concatenate([[0, 0, self.mass * G0], np.cross(self.cm, [0, 0, self.mass * G0])])
        self.f0 = np.linalg.solve(self.G, W)
        jm = fd.get("joint_masses", "static")
        if jm == "static":
            self.jm = self.f0 * self.Dz / G0
        elif jm == "none":
            self.jm = np.zeros(6)
        else:
            self.jm = np.array(jm, float)
        self.kind = fd["kind"]
        if self.kind == "clamped-plate":
            self.plate = build_plate(fd, self.bottom)
        elif self.kind == "tabulated":
            p = Path(fd["file"])
            if base is not None and not p.is_absolute():
                p = base / p
            self.table = read_table(p)

    # --- substructures -------------------------------------------------
    def gamma_bare(self, w):
        if self.kind == "rigid":
            return np.zeros((6, 6), complex)
        if self.kind == "tabulated":
            f = w / (2 * math.pi)
            freq, Y = self.table
            out = np.empty((6, 6), complex)
            for i in range(6):
                for j in range(6):
                    out[i, j] = np.interp(f, freq, Y[:, i, j].real) + 1j * np.interp(f, freq, Y[:, i, j].imag)
            return out
        p = self.plate
        if p.hysteretic:
            dn = p.omegas**2 * (1 + 1j * p.eta) - w * w
        else:
            dn = p.omegas**2 - w * w + 1j * p.eta * p.omegas * w
        return 1j * w * ((p.phi.T / dn) @ p.phi + p.R)

    def gamma(self, w):
        gb = self.gamma_bare(w)
        if self.kind == "rigid" or not np.any(self.jm):
            return gb
        return np.linalg.inv(np.linalg.inv(gb) + 1j * w * np.diag(self.jm))

    def rod_beta(self, i, w):
        ks = self.k[i] + 1j * w * self.c[i]
        kl = w * np.sqrt(self.ml[i] / ks)
        zc = np.sqrt(ks * self.ml[i])
        return -1j / (zc * np.sin(kl)) * np.array([[np.cos(kl), 1.0], [1.0, np.cos(kl)]])

    # --- dual assembly (docs/model.md §4.2) ----------------------------------
    def solve(self, f_hz, FS):
        w = 2 * math.pi * f_hz
        rods = [i for i in range(6) if self.ml[i] > 0]
        n = 12 + 2 * len(rods)
        Y = np.zeros((n, n), complex)
        Y[:6, :6] = np.linalg.inv(1j * w * self.MS)
        gam = self.gamma(w)
        Y[6:12, 6:12] = gam
        rows = []
        flex = []
        top_row, bot_row = {}, {}
        for i in range(6):
            row = np.zeros(n, complex)
            row[:6] = self.JS[i]
            if self.ml[i] > 0:
                r = rods.index(i)
                t, b = 12 + 2 * r, 13 + 2 * r
                Y[np.ix_([t, b], [t, b])] = self.rod_beta(i, w)
                row[t] = -1.0
                rows.append(row)
                flex.append(0.0)
                top_row[i] = len(rows) - 1
                row2 = np.zeros(n, complex)
                row2[b] = 1.0
                row2[6 + i] = -self.Dz[i]
                rows.append(row2)
                flex.append(0.0)
                bot_row[i] = len(rows) - 1
            else:
                row[6 + i] = -self.Dz[i]
                rows.append(row)
                flex.append(1j * w / (self.k[i] + 1j * w * self.c[i]))
                top_row[i] = bot_row[i] = len(rows) - 1
        Bm = np.array(rows)
        F = np.zeros(n, complex)
        F[:6] = FS
        lam = np.linalg.solve(Bm @ Y @ Bm.T + np.diag(flex), Bm @ Y @ F)
        u = Y @ (F - Bm.T @ lam)
        vS, vC = u[:6], u[6:12]
        ftop = np.array([lam[top_row[i]] for i in range(6)])
        fbot = np.array([lam[bot_row[i]] for i in range(6)])
        FC = self.Dz * fbot
        p_in = 0.5 * np.real(np.vdot(FS, vS))
        p_out = 0.5 * np.real(np.vdot(FC, vC))
        edot = self.JS @ vS - self.Dz * vC
        p_diss = 0.0
        for i in range(6):
            if self.ml[i] > 0:
                vt, vb = self.JS[i] @ vS, self.Dz[i] * vC[i]
                p_diss += 0.5 * (np.real(np.conj(ftop[i]) * vt) - np.real(np.conj(fbot[i]) * vb))
            else:
                p_diss += 0.5 * self.c[i] * abs(edot[i]) ** 2
        return {
            "frequency_hz": f_hz,
            "axial_force": ftop,
            "source_velocity": vS,
            "joint_velocity": vC,
            "joint_force": FC,
            "power_in": p_in,
            "power_out": p_out,
            "power_dissipated": p_diss,
            "transmissibility": p_out / p_in,
        }


def load(path: Path) -> Isolator:
    with open(path, "rb") as fh:
        cfg = tomllib.load(fh)
    return Isolator(cfg, path.parent)
