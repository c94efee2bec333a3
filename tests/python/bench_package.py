"""Benchmark of the Python package (figures in docs/verification.md).

1. `Isolator.case` from Python against the Rust solve alone (the per-point
   time of a long single-threaded sweep): what the call from Python costs.
2. `sweep_variants` per variant at 400 frequencies (one thread, and all
   cores) against a vectorised numpy implementation of the same equations
   (the dual assembly of docs/model.md §4.2 over all frequencies at once,
   batched 6x6 solves), with the plate's modes built once by the
   independent model: once assembling each variant's foundation mobility
   as a variant study in numpy would, once with it cached as the package
   does.
3. A design study: the Monte-Carlo of docs/studies.md (10,000 limb
   stiffness variants of the paper preset at 400 frequencies, T_P's band
   mean and the static deflection) in-process on every core, and on a Dask
   LocalCluster of two worker processes (needs dask.distributed).

usage: python bench_package.py [--variants N] [--study-samples N]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import timeit
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import reference_model as ref  # noqa: E402

import isolator  # noqa: E402


def best(f, number: int, repeat: int = 5) -> float:
    """The best time of one call of f over `repeat` runs of `number` calls."""
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


class Vectorised:
    """The paper preset's model (massless limbs, a clamped plate) over all
    frequencies at once."""

    def __init__(self, model: ref.Isolator) -> None:
        self.m = model
        self.B = np.zeros((6, 12))
        self.B[:, :6] = model.JS
        self.B[:, 6:] = -np.diag(model.Dz)

    def gamma(self, w: np.ndarray) -> np.ndarray:
        p = self.m.plate
        dn = p.omegas[None, :] ** 2 - w[:, None] ** 2 + 1j * p.eta * p.omegas[None, :] * w[:, None]
        gb = 1j * w[:, None, None] * (np.einsum("km,fk,kn->fmn", p.phi, 1.0 / dn, p.phi) + p.R[None])
        if not np.any(self.m.jm):
            return gb
        return np.linalg.inv(np.linalg.inv(gb) + 1j * w[:, None, None] * np.diag(self.m.jm)[None])

    def solve(self, w: np.ndarray, force: np.ndarray, k: np.ndarray, c: np.ndarray, gam=None):
        """The dual assembly at every frequency: the source wrench F, the
        source and joint velocities, the axial forces and the joint forces."""
        n = w.size
        Y = np.zeros((n, 12, 12), complex)
        Y[:, :6, :6] = np.linalg.inv(self.m.MS)[None] / (1j * w[:, None, None])
        Y[:, 6:, 6:] = self.gamma(w) if gam is None else gam
        flex = 1j * w[:, None] / (k[None, :] + 1j * w[:, None] * c[None, :])
        A = self.B[None] @ Y @ self.B.T[None]
        A[:, range(6), range(6)] += flex
        F = np.zeros((n, 12), complex)
        F[:, :6] = force
        YF = np.einsum("fij,fj->fi", Y, F)
        lam = np.linalg.solve(A, self.B[None] @ YF[..., None])[..., 0]
        u = np.einsum("fij,fj->fi", Y, F - lam @ self.B)
        return F[:, :6], u[:, :6], u[:, 6:], lam, self.m.Dz[None] * lam

    @staticmethod
    def powers_of(FS, vS, vC, FC):
        """P_in (Eq. 38), P_out (Eq. 39) and T_P of a solution."""
        p_in = 0.5 * np.real(np.sum(np.conj(FS) * vS, axis=1))
        p_out = 0.5 * np.real(np.sum(np.conj(FC) * vC, axis=1))
        return p_in, p_out, p_out / p_in

    def powers(self, w: np.ndarray, force: np.ndarray, k: np.ndarray, c: np.ndarray, gam=None):
        FS, vS, vC, _, FC = self.solve(w, force, k, c, gam)
        return self.powers_of(FS, vS, vC, FC)

    def sweep(self, w: np.ndarray, force: np.ndarray, k: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Every column of `isolator sweep` (massless limbs), as one table."""
        FS, vS, vC, lam, FC = self.solve(w, force, k, c)
        p_in, p_out, tp = self.powers_of(FS, vS, vC, FC)
        edot = vS @ self.m.JS.T - self.m.Dz[None] * vC
        p_diss = 0.5 * np.sum(c[None] * np.abs(edot) ** 2, axis=1)
        wc = np.abs(lam @ self.m.JS)
        live = np.abs(force) > 0
        tf = wc[:, live] / np.abs(force[live])[None]
        cols = [w / (2 * math.pi), p_in, p_out, p_diss, tp, 10 * np.log10(tp)]
        table = np.column_stack(cols + [np.abs(lam), np.abs(vC), np.abs(FC),
                                        np.angle(lam, deg=True), np.angle(vC, deg=True),
                                        np.angle(FC, deg=True), wc, tf])
        return table


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--variants", type=int, default=400)
    ap.add_argument("--study-samples", type=int, default=10000)
    a = ap.parse_args()
    iso = isolator.Isolator.preset("paper")
    cores = os.cpu_count() or 1
    print(f"isolator {isolator.__version__}, numpy {np.__version__}, {cores} cores")

    # 1. the call from Python
    t_case = best(lambda: iso.case(120.0), number=2000)
    f_long = np.linspace(1.0, 200.0, 20000)
    t_point = best(lambda: iso.sweep(f_long, threads=1), number=1, repeat=3) / f_long.size
    print(f"case(120 Hz) from Python: {t_case * 1e6:.2f} us; the solve alone (a sweep's point, one thread): "
          f"{t_point * 1e6:.2f} us; the call's overhead {(t_case - t_point) * 1e6:.2f} us")

    # 2. the full sweep, every column, against numpy computing the same table
    model = ref.Isolator(tomllib.loads(iso.to_toml()))
    vec = Vectorised(model)
    force = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0], complex)
    f_sw = np.geomspace(0.5, 200.0, 10000)
    t_sweep = best(lambda: iso.sweep(f_sw, force=force.tolist(), threads=1), number=1, repeat=5) / f_sw.size
    t_np_sweep = best(lambda: vec.sweep(2 * math.pi * f_sw, force, model.k, model.c), number=1, repeat=5) / f_sw.size
    ours = iso.sweep(f_sw, force=force.tolist(), threads=1).table
    theirs = vec.sweep(2 * math.pi * f_sw, force, model.k, model.c)
    assert ours.shape == theirs.shape, (ours.shape, theirs.shape)
    mags = [c for c in range(ours.shape[1]) if not 24 <= c < 42]
    agree = float(np.max(np.abs(ours[:, mags] - theirs[:, mags]) / np.maximum(np.abs(theirs[:, mags]), 1e-300)))
    assert agree < 1e-9, f"the sweep's table and numpy's differ by {agree:.1e}: not the same quantities"
    print(f"sweep, {f_sw.size} frequencies, every column, per point: {t_sweep * 1e6:.2f} us (one thread, "
          f"Isolator.sweep), vectorised numpy {t_np_sweep * 1e6:.2f} us: {t_np_sweep / t_sweep:.0f}x "
          f"(the table agrees to {agree:.1e})")

    # 3. variants
    f = np.geomspace(1.0, 200.0, 400)
    rng = np.random.default_rng(1)
    k0 = np.array([3000.0, 1500.0, 1500.0, 1000.0, 1000.0, 1000.0])
    ks = [k0 * rng.normal(1.0, 0.05, 6) for _ in range(a.variants)]
    changes = [{"limbs.stiffness": k.tolist()} for k in ks]
    t0 = time.perf_counter()
    v1 = iso.sweep_variants(changes, f, threads=1)
    t_one = (time.perf_counter() - t0) / a.variants
    t0 = time.perf_counter()
    vall = iso.sweep_variants(changes, f)
    t_all = (time.perf_counter() - t0) / a.variants
    assert np.array_equal(v1.transmissibility, vall.transmissibility)

    w = 2 * math.pi * f
    c = model.c
    m = min(a.variants, 100)
    t0 = time.perf_counter()
    for k in ks[:m]:
        _, _, tp = vec.powers(w, force, k, c)
    t_np = (time.perf_counter() - t0) / m
    gam = vec.gamma(w)
    t0 = time.perf_counter()
    for i, k in enumerate(ks[:m]):
        _, _, tp = vec.powers(w, force, k, c, gam)
        if i == 0:
            worst = float(np.max(np.abs(tp - v1.transmissibility[0]) / np.abs(v1.transmissibility[0])))
    t_np_cached = (time.perf_counter() - t0) / m
    print(f"sweep_variants, {a.variants} stiffness variants x {f.size} frequencies, per variant: "
          f"{t_one * 1e3:.3f} ms on one thread, {t_all * 1e3:.3f} ms on {cores} cores")
    print(f"vectorised numpy, per variant: {t_np * 1e3:.3f} ms assembling its foundation mobility, "
          f"{t_np_cached * 1e3:.3f} ms with it cached (T_P agrees to {worst:.1e})")
    print(f"speed-up, one thread: {t_np / t_one:.0f}x (numpy assembling), {t_np_cached / t_one:.0f}x (numpy cached); "
          f"all cores: {t_np / t_all:.0f}x, {t_np_cached / t_all:.0f}x")

    # 4. a design study
    study = isolator.Study.from_toml(STUDY.replace("SAMPLES", str(a.study_samples)))
    t0 = time.perf_counter()
    here = study.run()
    t_here = time.perf_counter() - t0
    line = f"study, {a.study_samples} Monte-Carlo variants x 400 frequencies: {t_here:.2f} s on {cores} cores"
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print(line + " (no dask.distributed: no cluster figure)")
        return 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        with Client(cl) as client:
            study.run(client=client)  # the workers' first import
            t0 = time.perf_counter()
            remote = study.run(client=client)
            t_remote = time.perf_counter() - t0
    assert np.array_equal(here.variants["tp"], remote.variants["tp"], equal_nan=True)
    print(line + f"; on a LocalCluster of 2 worker processes {t_remote:.2f} s ({t_remote / t_here:.2f}x), the same bits")
    return 0


STUDY = """
isolator = "paper"
frequencies = { from = 1.0, to = 200.0, points = 400, log = true }
[[vary]]
path = "limbs.stiffness"
relative_sd = 0.05
[[metric]]
name = "tp"
kind = "transmissibility-db"
band = [5.0, 60.0]
[[metric]]
name = "deflection"
kind = "static-deflection"
[run]
method = "monte-carlo"
samples = SAMPLES
seed = 1
"""


if __name__ == "__main__":
    sys.exit(main())
