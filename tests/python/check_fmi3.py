"""fmpy as the external client of the four FMI 3.0 FMUs: each model
description is FMI 3.0 and validates (schema and fmpy's own checks) with
ModelExchange and CoSimulation; simulate_fmu as co-simulation equals the
FMI 2.0 sibling (the same held inputs, the FMI 2.0 rows read out of the
FMI 3.0 arrays) to round-off; as model exchange (CVode, tight tolerance)
equals co-simulation; and MultiDimIsolator as model exchange and as
co-simulation, started on the 120 Hz steady state, equals the mobility
model's complex amplitudes to 1e-6 of each group's amplitude.

usage: python check_fmi3.py path/to/fmu/folder path/to/isolator
  (the folder holds the FMI 2.0 FMUs and fmi3/ the FMI 3.0 ones)
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu

from checks import Checks, steady_groups

TOL = 1e-6
IDS = ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"]


def fmi3_element(md3, name2: str):
    """The FMI 3.0 (array, flat index) of an FMI 2.0 row name, by the
    documented rule: `P[i]S` is element i of `PS`, an axis `Sx|y|z` is
    element 1|2|3 of `S` (the source's displacement is source.u)."""
    names = {v.name: v for v in md3.modelVariables}
    if name2 in names:
        return name2, 0
    candidates = []
    m = re.match(r"^(.*?)\[(\d+)\](.*)$", name2)
    base, idx = (m.group(1) + m.group(3), [int(m.group(2))]) if m else (name2, [])
    for stem in (base,):
        for suffix in ("", ")"):
            body = stem[: len(stem) - len(suffix)] if suffix and stem.endswith(suffix) else stem
            if body and body[-1] in "xyz" and (not suffix or stem.endswith(suffix)):
                axis = "xyz".index(body[-1]) + 1
                arr = body[:-1].rstrip(".") + suffix
                arr = {"source": "source.u"}.get(arr, arr)
                candidates.append((arr, idx + [axis]))
        candidates.append((stem, idx))
    for arr, ix in candidates:
        v = names.get(arr)
        if v is not None and len(v.dimensions) == len(ix) and ix:
            dims = [int(d.start) for d in v.dimensions]
            flat = 0
            for d, i in zip(dims, ix):
                flat = flat * d + (i - 1)
            return arr, flat
    raise KeyError(name2)


def held_inputs(md2) -> dict[str, float]:
    """Distinct constant inputs of realistic size (velocities in mm/s)."""
    out = {}
    k = 0
    for v in md2.modelVariables:
        if v.causality == "input":
            scale = 1e-3 if ".v" in v.name else 1.0
            out[v.name] = scale * (0.3 + 0.17 * ((k * 7) % 11) - 0.8)
            k += 1
    return out


def as_arrays(md3, values2: dict[str, float]) -> dict:
    """FMI 2.0 row values as FMI 3.0 start values (arrays as lists)."""
    out: dict = {}
    for name, x in values2.items():
        arr, flat = fmi3_element(md3, name)
        v = next(v for v in md3.modelVariables if v.name == arr)
        n = int(np.prod([int(d.start) for d in v.dimensions])) if v.dimensions else 1
        if n == 1:
            out[arr] = x
        else:
            out.setdefault(arr, [0.0] * n)[flat] = x
    return out


def column(res, md3, name2: str):
    arr, flat = fmi3_element(md3, name2)
    col = res[arr]
    return col if col.ndim == 1 else col.reshape(len(col), -1)[:, flat]


def main() -> int:
    folder, exe = sys.argv[1], sys.argv[2]
    check = Checks()
    for fid in IDS:
        fmu2 = os.path.join(folder, f"{fid}.fmu")
        fmu3 = os.path.join(folder, "fmi3", f"{fid}.fmu")
        md2 = read_model_description(fmu2, validate=True)
        md3 = read_model_description(fmu3, validate=True)
        n3 = sum(int(np.prod([int(d.start) for d in d3.variable.dimensions])) if d3.variable.dimensions else 1 for d3 in md3.derivatives)
        check(
            md3.fmiVersion == "3.0" and md3.modelExchange is not None and md3.coSimulation is not None,
            f"{fid}: FMI 3.0 with ModelExchange and CoSimulation, {len(md3.modelVariables)} variables",
        )
        check(n3 == len(md2.derivatives), f"{fid}: {n3} continuous states, as the FMI 2.0 sibling's {len(md2.derivatives)}")
        outputs2 = [v.name for v in md2.modelVariables if v.causality == "output"]
        outputs3 = sorted({fmi3_element(md3, n)[0] for n in outputs2})
        u2 = held_inputs(md2)
        u3 = as_arrays(md3, u2)
        common = dict(stop_time=0.05, output_interval=1e-3, validate=True)
        cs2 = simulate_fmu(fmu2, fmi_type="CoSimulation", start_values=u2, output=outputs2, **common)
        cs3 = simulate_fmu(fmu3, fmi_type="CoSimulation", start_values=u3, output=outputs3, **common)
        me3 = simulate_fmu(fmu3, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, start_values=u3, output=outputs3, **common)
        same, worst = 0.0, 0.0
        for name in outputs2:
            ref = cs2[name]
            scale = max(float(np.max(np.abs(ref))), 1e-300)
            same = max(same, float(np.max(np.abs(column(cs3, md3, name) - ref))) / scale)
            worst = max(worst, float(np.max(np.abs(column(me3, md3, name) - ref))) / scale)
        check(same <= 1e-12, f"{fid}: FMI 3.0 co-simulation vs FMI 2.0, {len(cs3)} points, {len(outputs2)} rows: {same:.1e}")
        check(worst <= TOL, f"{fid}: FMI 3.0 model exchange (CVode, rtol 1e-10) vs co-simulation: {worst:.1e}")

    # the paper's 120 Hz case
    fmu3 = os.path.join(folder, "fmi3", "MultiDimIsolator.fmu")
    md3 = read_model_description(fmu3)
    case = json.loads(subprocess.run([exe, "case", "--json"], check=True, capture_output=True, text=True).stdout)
    groups = steady_groups(case)
    f0 = case["frequency_hz"]
    start = {
        "excitation.frequency": f0,
        "excitation.F": [1.0, 0.0, 1.0],
        "excitation.M": [0.0, 1.0, 0.0],
        "excitation.startSteady": True,
    }
    outputs3 = sorted({fmi3_element(md3, n)[0] for g in groups.values() for n in g[0]})
    for ft, extra in [("ModelExchange", dict(solver="CVode", relative_tolerance=1e-10)), ("CoSimulation", {})]:
        res = simulate_fmu(fmu3, fmi_type=ft, stop_time=6 / f0, output_interval=1e-4, start_values=start, output=outputs3, **extra)
        rot = np.exp(1j * 2 * np.pi * f0 * res["time"])
        worst = 0.0
        for cols, x in groups.values():
            scale = np.max(np.abs(x))
            for name, a in zip(cols, x):
                worst = max(worst, float(np.max(np.abs(column(res, md3, name) - np.real(a * rot))) / scale))
        check(worst <= TOL, f"FMI 3.0 MultiDimIsolator as {ft} at {f0} Hz, {len(res)} points: max rel. difference {worst:.2e}")
    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
