"""Runs `isolator case --json` on the paper preset and on other configs of
the same schema and compares every number with the independent numpy/scipy
implementation in reference_model.py (tolerance 1e-6 relative, docs/model.md).

usage: python check_cli.py path/to/isolator
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import reference_model as ref  # noqa: E402

TOL = 1e-6
VECTORS = ["axial_force", "source_velocity", "joint_velocity", "joint_force"]
SCALARS = ["power_in", "power_out", "power_dissipated", "transmissibility"]


def run_case(exe: str, cfg: Path, freq: float, force: list[float]) -> dict:
    out = subprocess.run(
        [exe, "--config", str(cfg), "case", "--json", "--freq", repr(freq), "--force", ",".join(repr(x) for x in force)],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)


def as_complex(v) -> np.ndarray:
    return np.array([complex(re, im) for re, im in v])


def distance(g, w) -> float:
    """max |g - w| / max |w|; where the reference is exactly zero (a rigid
    foundation's joint velocities and P_out) the result must be exactly
    zero too; anything not finite is infinitely far."""
    diff = float(np.max(np.abs(np.asarray(g) - np.asarray(w))))
    scale = float(np.max(np.abs(np.asarray(w))))
    if not np.isfinite(diff):
        return float("inf")
    if scale == 0.0:
        return 0.0 if diff == 0.0 else float("inf")
    return diff / scale


def compare(got: dict, want: dict) -> float:
    worst = 0.0
    for k in VECTORS:
        assert len(got[k]) == 6, k
        worst = max(worst, distance(as_complex(got[k]), want[k]))
    for k in SCALARS:
        worst = max(worst, distance(got[k], want[k]))
    return worst


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def write_toml(path: Path, cfg: dict) -> None:
    lines = [f"name = {toml_value(cfg.get('name', 'variant'))}"]
    for table in ["source", "joints", "limbs", "foundation", "excitation"]:
        if table in cfg:
            lines.append(f"[{table}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in cfg[table].items()]
    path.write_text("\n".join(lines) + "\n")


def paper_dict(exe: str) -> dict:
    import tomllib

    text = subprocess.run([exe, "preset"], check=True, capture_output=True, text=True).stdout
    return tomllib.loads(text)


def variants(base: dict, folder: Path):
    import copy

    def v(name, edit):
        c = copy.deepcopy(base)
        edit(c)
        c["name"] = name
        return name, c

    yield v("paper", lambda c: None)
    yield v("rigid", lambda c: c.__setitem__("foundation", {"kind": "rigid"}))
    yield v("hysteretic, no residual, 60 modes", lambda c: c["foundation"].update(damping_model="hysteretic", residual_flexibility=False, modes=60))
    yield v("no joint masses", lambda c: c["foundation"].update(joint_masses="none"))
    yield v("given joint masses", lambda c: c["foundation"].update(joint_masses=[3.0, 0.0, 1.5, 7.0, 0.2, 12.0]))
    yield v("rod limbs", lambda c: c["limbs"].update(mass=[0.3, 0.1, 0.1, 0.05, 0.2, 0.4]))

    def other_geometry(c):
        c["joints"]["top"] = [[0.02, 0.15, -0.30], [-0.13, -0.06, -0.31], [0.12, -0.08, -0.29]]
        c["joints"]["bottom"] = [[-0.10, 0.22, 0.0], [0.12, 0.20, 0.0], [-0.24, 0.02, 0.0], [-0.15, -0.19, 0.0], [0.25, -0.02, 0.0], [0.10, -0.23, 0.0]]
        c["limbs"]["top_joint"] = [1, 1, 2, 2, 3, 3]
        c["limbs"]["stiffness"] = [2000.0, 2200.0, 1800.0, 2500.0, 1900.0, 2100.0]
        c["limbs"]["damping"] = [30.0, 45.0, 20.0, 60.0, 35.0, 25.0]
        c["source"].update(radius=0.1, height=0.25, density=2700.0, centre=[0.01, -0.005, -0.43])
        c["foundation"].update(radius=0.35, thickness=0.004, youngs_modulus=2.1e11, poisson_ratio=0.29, loss_factor=0.01, modes=40)

    yield v("other geometry (6-3 mount, offset centre, steel plate)", other_geometry)

    # tabulated: the paper plate's bare mobility written as a table
    iso = ref.Isolator(copy.deepcopy(base))
    freqs = np.arange(1.0, 201.0, 1.0)
    rows = []
    for f in freqs:
        g = iso.gamma_bare(2 * math.pi * f)
        rows.append(",".join([repr(float(f))] + [repr(float(x)) for z in g.reshape(-1) for x in (z.real, z.imag)]))
    (folder / "plate.csv").write_text("# paper plate, bare\n" + "\n".join(rows) + "\n")
    yield v("tabulated", lambda c: c.__setitem__("foundation", {"kind": "tabulated", "file": "plate.csv", "joint_masses": "static"}))


def main() -> int:
    exe = sys.argv[1] if len(sys.argv) > 1 else "target/release/isolator"
    base = paper_dict(exe)
    cases = [
        (120.0, [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
        (3.3, [0.5, -0.2, 1.0, 0.03, -0.01, 0.02]),
        (44.7, [0.0, 1.0, 0.0, 0.05, 0.0, 0.0]),
        (87.25, [0.2, 0.3, -1.0, 0.0, 0.1, -0.04]),
        (149.5, [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]),
    ]
    passed = failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name, cfg in variants(base, folder):
            path = folder / "iso.toml"
            write_toml(path, cfg)
            model = ref.load(path)
            for f, force in cases:
                got = run_case(exe, path, f, force)
                want = model.solve(f, np.array(force, complex))
                err = compare(got, want)
                ok = err <= TOL
                passed += ok
                failed += not ok
                print(f"{'ok  ' if ok else 'FAIL'} {name:<55} {f:>7} Hz  max rel. difference {err:.2e}")
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
