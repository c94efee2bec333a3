"""Runs `isolator frf` on the paper preset and on a rod-limb variant and
checks what it writes, as a structural-dynamics user's tools would read it:

* pyuff reads every UFF-58 record, with the documented codes (function type
  4 = FRF, complex double ordinate, frequency abscissa, velocity over
  force), nodes and directions, and its numbers equal the CSV's (1e-12 of
  each FRF's largest modulus: the UFF's E20.12 fields);
* the coupled Γ's source columns equal the independent numpy implementation
  of reference_model.py driven by unit wrenches (1e-6, as check_cli.py);
* Γ, α and γ are reciprocal (symmetric, 1e-9) and passive (the real part of
  every driving-point mobility ≥ 0); α is the rigid body's 1/(jωm);
* the limb records are the spring-damper's jω/(k + jωc), or for rods a
  reciprocal two-port;
* `isolator sweep --npy` loads with numpy as a structured array whose fields
  are the CSV's columns, with the CSV's numbers bit for bit (NaN where the
  CSV is empty).

usage: python check_frf.py path/to/isolator
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyuff

sys.path.insert(0, str(Path(__file__).parent))
import reference_model as ref  # noqa: E402
from check_cli import paper_dict, write_toml  # noqa: E402
from checks import Checks  # noqa: E402

SETS = {"coupled": 144, "source": 36, "foundation": 36}


def read_csv(path: Path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    names = [h.split(" [")[0][3:] for h in header[1::2]]
    assert all(h.startswith("Re ") for h in header[1::2]) and all(h.startswith("Im ") for h in header[2::2])
    return data[:, 0], names, data[:, 1::2] + 1j * data[:, 2::2]


def frf_matrix(values: np.ndarray, n: int) -> np.ndarray:
    """`values[point, r*n + c]` as `[point, r, c]`."""
    return values.reshape(values.shape[0], n, n)


def main() -> int:
    exe = sys.argv[1] if len(sys.argv) > 1 else "target/release/isolator"
    check = Checks()
    base = paper_dict(exe)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rods = {**base, "limbs": {**base["limbs"], "mass": [0.3, 0.1, 0.1, 0.05, 0.2, 0.4]}, "name": "rods"}
        for name, cfg in [("paper", base), ("rod limbs", rods)]:
            path = folder / f"{name.replace(' ', '_')}.toml"
            write_toml(path, cfg)
            out = folder / f"out_{name.replace(' ', '_')}"
            subprocess.run(
                [exe, "--config", str(path), "frf", "--from", "1", "--to", "200", "--points", "120", "--log", "--out", str(out)],
                check=True,
                capture_output=True,
            )
            model = ref.load(path)
            by_set = {}
            for s in ["coupled", "source", "limbs", "foundation"]:
                freqs, names, values = read_csv(out / f"{s}.csv")
                by_set[s] = (freqs, values)
                records = pyuff.UFF(str(out / f"{s}.uff")).read_sets()
                if isinstance(records, dict):
                    records = [records]
                want = SETS.get(s, 6 + sum(1 for m in cfg["limbs"].get("mass", [0.0] * 6) if m > 0))
                check(len(records) == len(names) == want, f"{name}/{s}: {len(records)} UFF records, {len(names)} CSV FRFs, {want} expected")
                codes_ok = all(
                    r["type"] == 58
                    and r["func_type"] == 4
                    and r["ord_data_type"] == 6
                    and r["abscissa_spec_data_type"] == 18
                    and r["ordinate_spec_data_type"] == 11
                    and r["orddenom_spec_data_type"] == 13
                    for r in records
                )
                check(codes_ok, f"{name}/{s}: every record an FRF (4), complex double (6), Hz (18), velocity (11) over force (13)")
                worst_x = max(float(np.max(np.abs(r["x"] - freqs) / freqs)) for r in records)
                worst = max(
                    float(np.max(np.abs(r["data"] - values[:, k])) / max(np.max(np.abs(values[:, k])), 1e-300))
                    for k, r in enumerate(records)
                )
                check(worst_x <= 1e-12 and worst <= 1e-12, f"{name}/{s}: pyuff reads the CSV's numbers back (abscissa {worst_x:.1e}, values {worst:.1e})")
                if s in ("coupled", "source"):
                    nodes = [(r["rsp_node"], r["rsp_dir"], r["ref_node"], r["ref_dir"]) for r in records]
                    dofs = [(1, d) for d in range(1, 7)] + ([(10 + i, 3) for i in range(1, 7)] if s == "coupled" else [])
                    expect = [(a[0], a[1], b[0], b[1]) for a in dofs for b in dofs]
                    check(nodes == expect, f"{name}/{s}: nodes 1 (dir 1-6) and 11-16 (dir 3), row by row")

            freqs, g = by_set["coupled"]
            G = frf_matrix(g, 12)
            worst_ref = 0.0
            for p in range(0, len(freqs), 7):
                for k in range(6):
                    FS = np.zeros(6, complex)
                    FS[k] = 1.0
                    r = model.solve(freqs[p], FS)
                    want = np.concatenate([r["source_velocity"], r["joint_velocity"]])
                    worst_ref = max(worst_ref, float(np.max(np.abs(G[p, :, k] - want)) / np.max(np.abs(want))))
            check(worst_ref <= 1e-6, f"{name}: Γ's source columns = the numpy reference model (max rel. {worst_ref:.1e})")
            for s, n in [("coupled", 12), ("source", 6), ("foundation", 6)]:
                m = frf_matrix(by_set[s][1], n)
                scale = np.max(np.abs(m), axis=(1, 2))[:, None, None]
                asym = float(np.max(np.abs(m - m.transpose(0, 2, 1)) / scale))
                diag = np.real(np.diagonal(m, axis1=1, axis2=2)) / scale[:, :, 0]
                check(asym <= 1e-9 and float(diag.min()) >= -1e-12, f"{name}/{s}: reciprocal (asymmetry {asym:.1e}) and passive (min Re driving point {float(diag.min()):.1e})")
            freqs, a = by_set["source"]
            w = 2 * math.pi * freqs
            A = frf_matrix(a, 6)
            rigid = np.zeros_like(A)
            for k in range(6):
                rigid[:, k, k] = 1.0 / (1j * w * model.MS[k, k])
            err = float(np.max(np.abs(A - rigid) / np.max(np.abs(rigid), axis=(1, 2))[:, None, None]))
            check(err <= 1e-12, f"{name}/source: α = 1/(jω M_S) (max rel. {err:.1e})")
            freqs, b = by_set["limbs"]
            w = 2 * math.pi * freqs
            col = 0
            worst_b = 0.0
            for i in range(6):
                if model.ml[i] > 0:
                    got = b[:, col : col + 2]
                    want = np.array([model.rod_beta(i, x)[0, :] for x in w])
                    col += 2
                else:
                    got = b[:, col : col + 1]
                    want = (1j * w / (model.k[i] + 1j * w * model.c[i]))[:, None]
                    col += 1
                worst_b = max(worst_b, float(np.max(np.abs(got - want) / np.abs(want))))
            check(worst_b <= 1e-9, f"{name}/limbs: β = the numpy reference (max rel. {worst_b:.1e})")
        csv_path, npy_path = folder / "sweep.csv", folder / "sweep.npy"
        subprocess.run(
            [exe, "sweep", "--points", "300", "--log", "--csv", str(csv_path), "--npy", str(npy_path)],
            check=True,
            capture_output=True,
        )
        arr = np.load(npy_path)
        with open(csv_path, newline="") as fh:
            rows = list(csv.reader(fh))
        header = rows[0]
        same = list(arr.dtype.names) == header and arr.shape == (len(rows) - 1,)
        for j, h in enumerate(header):
            col = np.array([float(r[j]) if r[j] else np.nan for r in rows[1:]])
            same = same and bool(np.array_equal(col, arr[h], equal_nan=True))
        check(same, f"sweep --npy: {len(header)} named float64 fields, {arr.shape[0]} rows, equal to the CSV bit for bit")
    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
