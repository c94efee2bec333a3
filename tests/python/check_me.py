"""fmpy as the external client of the four FMUs in both interfaces: each
model description validates with both ModelExchange and CoSimulation;
simulate_fmu as model exchange (fmpy's CVode, tight tolerance) equals the
same FMU in co-simulation under held inputs; and MultiDimIsolator as model
exchange, started on the 120 Hz steady state, equals the mobility model's
complex amplitudes to 1e-6 of each group's amplitude.

usage: python check_me.py path/to/fmu/folder path/to/isolator
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu

from checks import Checks, steady_error, steady_groups

TOL = 1e-6
IDS = ["MultiDimIsolator", "IsolatorMount", "RigidSource", "PlateFoundation"]


def held_inputs(md) -> dict[str, float]:
    """Distinct constant inputs of realistic size (velocities in mm/s)."""
    out = {}
    k = 0
    for v in md.modelVariables:
        if v.causality == "input":
            scale = 1e-3 if ".v" in v.name else 1.0
            out[v.name] = scale * (0.3 + 0.17 * ((k * 7) % 11) - 0.8)
            k += 1
    return out


def main() -> int:
    folder, exe = sys.argv[1], sys.argv[2]
    check = Checks()
    for fid in IDS:
        fmu = os.path.join(folder, f"{fid}.fmu")
        md = read_model_description(fmu, validate=True)
        n = len(md.derivatives)
        check(
            md.modelExchange is not None and md.coSimulation is not None and n > 0,
            f"{fid}: ModelExchange and CoSimulation in one model description, {n} continuous states",
        )
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        u = held_inputs(md)
        common = dict(stop_time=0.05, output_interval=1e-3, start_values=u, output=outputs, validate=True)
        me = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, **common)
        cs = simulate_fmu(fmu, fmi_type="CoSimulation", **common)
        worst = 0.0
        for name in outputs:
            scale = max(float(np.max(np.abs(cs[name]))), 1e-300)
            worst = max(worst, float(np.max(np.abs(me[name] - cs[name]))) / scale)
        check(worst <= TOL, f"{fid}: model exchange (CVode, rtol 1e-10) vs co-simulation, {len(me)} points: {worst:.1e}")

    # the paper's 120 Hz case as model exchange
    fmu = os.path.join(folder, "MultiDimIsolator.fmu")
    case = json.loads(subprocess.run([exe, "case", "--json"], check=True, capture_output=True, text=True).stdout)
    groups = steady_groups(case)
    f0 = case["frequency_hz"]
    res = simulate_fmu(
        fmu,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-10,
        stop_time=6 / f0,
        output_interval=1e-4,
        start_values={
            "excitation.frequency": f0,
            "excitation.Fx": 1.0,
            "excitation.Fz": 1.0,
            "excitation.My": 1.0,
            "excitation.startSteady": True,
        },
        output=[n for g in groups.values() for n in g[0]] + ["energy.in"],
        validate=True,
    )
    t = res["time"]
    worst = steady_error(res, groups, f0)
    check(worst <= TOL, f"MultiDimIsolator as model exchange at {f0} Hz, {len(t)} points: max rel. difference {worst:.2e}")
    T = t[-1]
    rel_in = abs(res["energy.in"][-1] - case["power_in"] * T) / (case["power_in"] * T)
    check(rel_in <= 1e-5, f"energy.in over 6 periods vs P_in*t: {rel_in:.1e}")
    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
