"""A modal foundation against an independent model (docs/foundations.md).

The frame of examples/frame-foundation (its own beam elements) with all of
its modes kept is, with modal damping, the same structure as its stiffness
and mass matrices: the command's harmonic cases on `kind = "modal"` must
equal an independent computation that never forms a mode — the frame's
direct dynamic compliance (K − ω²M + jωC)⁻¹ at the joints' 18
translations, coupled to the source and the limbs by a 3-D dual assembly
written here (the joints move in x, y and z; limb i pushes its joint with
f_i S_i) — to 1e-9, and so must `isolator frf`'s coupled mobility with the
joints' three directions (its UFF 58, as pyuff reads it). Then a universal file written by pyuff (the standard
E13.5 fields, six significant digits) is read by the command to the
precision it carries, against the full-precision file (and not better:
the check would not see the rounding if the file were not the one read);
and examples/frame-foundation/op2_to_unv.py turns a pyNastran-written OP2
of the frame's modes into a file that does the same to single precision
(a round trip through pyNastran's own writer: no generalised-mass table,
rigid-body modes or local frames in it).

usage: python check_modal.py path/to/isolator
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent.parent / "examples" / "frame-foundation"))  # frame, op2_to_unv
import frame as fe  # noqa: E402

FREQS = [3.0, 17.0, 46.5, 80.0, 127.7, 200.0, 333.0]
FORCE = np.array([0.7, -0.4, 1.1, 0.02, -0.05, 0.03], complex)


def case(cli: str, config: Path, f: float) -> dict:
    force = ",".join(repr(float(z.real)) for z in FORCE)
    out = subprocess.run([cli, "case", "--config", str(config), "--freq", repr(f), "--force", force, "--json"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def cplx(a) -> np.ndarray:
    a = np.asarray(a, float)
    return a[..., 0] + 1j * a[..., 1]


class Direct:
    """The isolator on the frame, no modes: the source (rigid, Eq. 22), the
    limbs (spring ∥ damper) and the frame's dynamic compliance at the joints."""

    def __init__(self, cfg: dict, frame: fe.Frame, zeta: float, preload: bool = False) -> None:
        src, jn, lb = cfg["source"], cfg["joints"], cfg["limbs"]
        top = np.array(jn["top"], float)
        self.bottom = fe.JOINTS
        tj = [int(t) - 1 for t in lb["top_joint"]]
        B = top[tj]
        d = B - self.bottom
        self.S = d / np.linalg.norm(d, axis=1)[:, None]
        r, h, rho = src["radius"], src["height"], src["density"]
        m = rho * math.pi * r * r * h
        ixx, izz = m * (3 * r * r + h * h) / 12, m * r * r / 2
        self.MS = np.diag([m, m, m, ixx, ixx, izz])
        cm = np.array([0.0, 0.0, top[0, 2] - h / 2])
        self.JS = np.hstack([self.S, np.cross(B - cm, self.S)])
        self.k = np.array(lb["stiffness"], float)
        self.c = np.array(lb["damping"], float)
        self.K, self.M = frame.K, frame.M
        # modal damping, written as a matrix: C = M Φ diag(2 ζ ω_r) Φᵀ M
        w, phi = frame.modes()
        self.C = self.M @ phi @ np.diag(2 * zeta * w) @ phi.T @ self.M
        self.joints = frame.joint_dofs()
        self.Kg = self.geometric(B, cm, m) if preload else None

    def geometric(self, B: np.ndarray, cm: np.ndarray, m: float) -> np.ndarray:
        """The preload's geometric stiffness over [u; θ; u_A] (24 x 24): the
        limbs' static forces under the weight (JSᵀ f = W, tension
        positive, z down), each limb a lateral spring f/L across its axis
        between its top (moving with the source) and its joint, and the
        second-order rotation of the lever arms."""
        f = np.linalg.solve(self.JS.T, np.array([0.0, 0.0, m * 9.80665, 0.0, 0.0, 0.0]))
        L = np.linalg.norm(B - self.bottom, axis=1)
        K = np.zeros((24, 24))
        for i in range(6):
            s, r = self.S[i], B[i] - cm
            T = np.zeros((3, 24))
            T[:, :3] = np.eye(3)
            T[:, 3:6] = -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
            T[:, 6 + 3 * i:9 + 3 * i] = -np.eye(3)
            K += T.T @ ((f[i] / L[i]) * (np.eye(3) - np.outer(s, s))) @ T
            K[3:6, 3:6] += f[i] * (0.5 * (np.outer(r, s) + np.outer(s, r)) - np.dot(s, r) * np.eye(3))
        return K

    def dual(self, f_hz: float):
        """Y = blkdiag(Y_S, γ₃) from the direct compliance, the signed
        interface Bm and the limbs' flexibilities."""
        w = 2 * math.pi * f_hz
        H = np.linalg.inv(self.K - w * w * self.M + 1j * w * self.C)
        gamma = 1j * w * H[np.ix_(self.joints, self.joints)]  # v_A = γ F_A, 18 x 18
        Y = np.zeros((24, 24), complex)
        Y[:6, :6] = np.linalg.inv(1j * w * self.MS)
        Y[6:, 6:] = gamma
        Bm = np.zeros((6, 24))
        for i in range(6):
            Bm[i, :6] = self.JS[i]
            Bm[i, 6 + 3 * i:9 + 3 * i] = -self.S[i]
        flex = 1j * w / (self.k + 1j * w * self.c)
        if self.Kg is not None:
            # the geometric stiffness joins source and joints: its impedance Kg/(jω) in parallel
            Y = np.linalg.inv(np.linalg.inv(Y) + self.Kg / (1j * w))
        return Y, Bm, flex

    def coupled(self, f_hz: float) -> np.ndarray:
        """Γ over [source; x, y, z of each joint] (24 x 24)."""
        Y, Bm, flex = self.dual(f_hz)
        return Y - Y @ Bm.T @ np.linalg.solve(Bm @ Y @ Bm.T + np.diag(flex), Bm @ Y)

    def solve(self, f_hz: float, FS: np.ndarray) -> dict:
        Y, Bm, flex = self.dual(f_hz)
        F = np.zeros(24, complex)
        F[:6] = FS
        lam = np.linalg.solve(Bm @ Y @ Bm.T + np.diag(flex), Bm @ Y @ F)
        u = Y @ (F - Bm.T @ lam)
        vS, vA = u[:6], u[6:].reshape(6, 3)
        FA = self.S * lam[:, None]
        if self.Kg is not None:
            FA = FA - (self.Kg[6:, :] @ (u / (1j * 2 * math.pi * f_hz))).reshape(6, 3)
        return {
            "axial_force": lam,
            "source_velocity": vS,
            "joint_velocity": vA,
            "joint_force": FA,
            "power_in": 0.5 * np.real(np.vdot(FS, vS)),
            "power_out": 0.5 * np.real(np.sum(np.conj(FA) * vA)),
        }


def worst(got: dict, want: dict) -> float:
    e = 0.0
    for k in ("axial_force", "source_velocity", "joint_velocity", "joint_force"):
        a, b = cplx(got[k]), want[k]
        e = max(e, float(np.max(np.abs(a - b)) / np.max(np.abs(b))))
    for k in ("power_in", "power_out"):
        e = max(e, abs(got[k] - want[k]) / abs(want[k]))
    return e


def main() -> int:
    cli = sys.argv[1]
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        frame = fe.write_all(out, None)  # every mode kept
        cfg = tomllib.loads((out / "frame.toml").read_text())
        direct = Direct(cfg, frame, fe.DAMPING_RATIO)
        e = max(worst(case(cli, out / "frame.toml", f), direct.solve(f, FORCE)) for f in FREQS)
        ok = e < 1e-9
        failures += not ok
        print(f"{'ok ' if ok else 'FAIL'} the frame with all {frame.K.shape[0]} modes equals its direct dynamic "
              f"compliance coupled in 3-D: {e:.1e} (< 1e-9) over {len(FREQS)} frequencies")
        # and with the preload's geometric stiffness, in the joints' three directions
        text = (out / "frame.toml").read_text()
        (out / "preload.toml").write_text(text.replace("[limbs]\n", "[limbs]\npreload_stiffness = true\n", 1))
        preloaded = Direct(cfg, frame, fe.DAMPING_RATIO, preload=True)
        e = max(worst(case(cli, out / "preload.toml", f), preloaded.solve(f, FORCE)) for f in FREQS)
        moved = max(worst(case(cli, out / "preload.toml", f), direct.solve(f, FORCE)) for f in FREQS[:3])
        ok = e < 1e-9 and moved > 1e-3
        failures += not ok
        print(f"{'ok ' if ok else 'FAIL'} with the preload stiffness (limbs.preload_stiffness): the direct model with "
              f"the geometric stiffness over the source and the joints' x, y, z to {e:.1e} (< 1e-9); without it "
              f"{moved:.1e} off below 50 Hz")
        # isolator frf: Γ with the joints' three directions, as pyuff reads its UFF 58
        import pyuff

        subprocess.run([cli, "frf", "--config", str(out / "frame.toml"), "--from", "3", "--to", "333", "--points", "9",
                        "--log", "--out", str(out / "frf")], check=True, capture_output=True)
        records = pyuff.UFF(str(out / "frf" / "coupled.uff")).read_sets()
        dof = lambda node, d: d - 1 if node == 1 else 6 + 3 * (node - 11) + (d - 1)
        freqs = records[0]["x"]
        want = [direct.coupled(float(f)) for f in freqs]
        scale = max(float(np.abs(g).max()) for g in want)
        e_frf = max(float(np.max(np.abs(r["data"] - np.array([g[dof(r["rsp_node"], r["rsp_dir"]), dof(r["ref_node"], r["ref_dir"])]
                                                           for g in want])))) for r in records) / scale
        ok = len(records) == 576 and e_frf < 1e-9
        failures += not ok
        print(f"{'ok ' if ok else 'FAIL'} isolator frf: the coupled UFF 58 has {len(records)} records (24 x 24: the "
              f"joints' x, y, z at nodes 11-16, directions 1-3) equal to the direct Γ to {e_frf:.1e} of its largest")
        # a pyuff-written file (E13.5) of the lowest 40 modes reads as the full-precision one, to its digits
        w, phi = frame.modes()
        fe.write_all(out / "wide", 40)
        path = out / "wide" / "pyuff.unv"
        uff = pyuff.UFF(str(path))
        uff.write_sets({"type": 164, "units_code": 1, "units_description": "SI", "temp_mode": 2,
                        "length": 1.0, "force": 1.0, "temp": 1.0, "temp_offset": 273.15}, mode="add")
        labels = frame.labels
        uff.write_sets({"type": 2411, "node_nums": np.array(labels), "def_cs": np.ones(len(labels)),
                        "disp_cs": np.ones(len(labels)), "color": 11 * np.ones(len(labels)),
                        "x": np.array([frame.coords[n][0] for n in labels]),
                        "y": np.array([frame.coords[n][1] for n in labels]),
                        "z": np.array([frame.coords[n][2] for n in labels])}, mode="add")
        free = [n for n in labels if n not in (11, 12, 13, 14)]
        for r in range(40):
            vals = np.array([[phi[frame.dof(n, k), r] for k in range(3)] for n in free])
            uff.write_sets(pyuff.prepare_55(
                model_type=1, id1="frame mode", analysis_type=2, data_ch=2, spec_data_type=8, data_type=2,
                n_data_per_node=3, load_case=1, mode_n=r + 1, freq=w[r] / (2 * math.pi), modal_m=1.0,
                modal_damp_vis=fe.DAMPING_RATIO, modal_damp_his=0.0, node_nums=np.array(free),
                r1=vals[:, 0], r2=vals[:, 1], r3=vals[:, 2]), mode="add")
        text = (out / "wide" / "frame.toml").read_text().replace('"frame.unv"', '"pyuff.unv"')
        (out / "wide" / "pyuff.toml").write_text(text)
        e5 = max(worst(case(cli, out / "wide" / "pyuff.toml", f),
                       {k: cplx(v) if isinstance(v, list) else v
                        for k, v in case(cli, out / "wide" / "frame.toml", f).items()}) for f in FREQS)
        # E13.5 keeps six significant digits (5e-6); near a resonance of ζ = 0.02
        # a frequency's rounding counts about 1/ζ = 50 times
        ok = 1e-7 < e5 < 50 * 5e-6
        failures += not ok
        print(f"{'ok ' if ok else 'FAIL'} pyuff's universal file (E13.5, 40 modes) gives the full-precision "
              f"file's cases to {e5:.1e} (the six digits it keeps: < 2.5e-4, and not read exactly: > 1e-7)")
        failures += not nastran(cli, out, frame)
    return 1 if failures else 0


def nastran(cli: str, out: Path, frame: fe.Frame) -> bool:
    """op2_to_unv.py on an OP2 file of the frame's lowest 40 modes (written by
    pyNastran, single precision as Nastran writes it) and a bulk data file of
    its grids: the cases equal the full-precision file's to that precision."""
    try:
        from pyNastran.op2.op2 import OP2
        from pyNastran.op2.tables.oug.oug_eigenvectors import RealEigenvectorArray
    except ImportError:
        print("FAIL pyNastran is not installed (tests/python/requirements-nodeps.txt)")
        return False
    import op2_to_unv

    w, phi = frame.modes()
    labels = frame.labels
    bulk = ["SOL 103", "CEND", "BEGIN BULK"]
    bulk += [f"GRID,{n},," + ",".join(repr(float(x)) for x in frame.coords[n]) for n in labels]
    (out / "wide" / "frame.bdf").write_text("\n".join(bulk + ["ENDDATA"]) + "\n")
    grid = np.zeros((len(labels), 2), dtype="int32")
    grid[:, 0], grid[:, 1] = labels, 1
    data = np.array([[[0.0] * 6 if n in (11, 12, 13, 14) else [phi[frame.dof(n, k), r] for k in range(6)]
                      for n in labels] for r in range(40)], dtype="float32")
    table = RealEigenvectorArray.add_modal_case("OUGV1", grid, data, 1, np.arange(1, 41), w[:40] ** 2,
                                                w[:40] / (2 * math.pi))
    op2 = OP2(debug=None)
    op2.set_mode("msc")  # the writer asks which Nastran wrote it
    op2.eigenvectors[1] = table
    op2.write_op2(str(out / "wide" / "frame.op2"), nastran_format="msc")
    n = op2_to_unv.convert(out / "wide" / "frame.op2", out / "wide" / "frame.bdf", out / "wide" / "nastran.unv",
                           list(range(1, 7)), 1.0, 1.0, fe.DAMPING_RATIO)
    text = (out / "wide" / "frame.toml").read_text().replace('"frame.unv"', '"nastran.unv"')
    (out / "wide" / "nastran.toml").write_text(text)
    e = max(worst(case(cli, out / "wide" / "nastran.toml", f),
                  {k: cplx(v) if isinstance(v, list) else v
                   for k, v in case(cli, out / "wide" / "frame.toml", f).items()}) for f in FREQS)
    # single precision (6e-8) in both the shapes and the eigenvalues, a
    # frequency's rounding counted ~1/ζ = 50 times near a resonance: 3e-6,
    # with a factor of 4 for the shapes' and the eigenvalues' roundings adding up
    ok = n == 40 and 1e-9 < e < 50 * 6e-8 * 4
    print(f"{'ok ' if ok else 'FAIL'} op2_to_unv.py: a pyNastran-written OP2 of {n} modes (single precision) "
          f"gives the full-precision file's cases to {e:.1e} (< 1.2e-5, and not exactly: > 1e-9)")
    return ok


if __name__ == "__main__":
    sys.exit(main())
