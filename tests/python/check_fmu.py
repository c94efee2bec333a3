"""fmpy as the external client of the built FMU: validate_fmu must report no
problem, and simulate_fmu of the paper's 120 Hz case (internal excitation
[1, 0, 1, 0, 1, 0], steady start) must equal the mobility model's complex
amplitudes X, every output y(t) = Re(X e^{jwt}), to 1e-6 relative.

usage: python check_fmu.py path/to/MultiDimIsolator.fmu path/to/isolator
"""

from __future__ import annotations

import json
import subprocess
import sys

from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from checks import Checks, steady_error, steady_groups

TOL = 1e-6


def main() -> int:
    fmu, exe = sys.argv[1], sys.argv[2]
    check = Checks()

    problems = validate_fmu(fmu)
    for p in problems:
        print("  problem:", p)
    check(len(problems) == 0, f"fmpy.validation.validate_fmu: {len(problems)} problems")

    md = read_model_description(fmu, validate=True)
    check(md.coSimulation is not None and md.coSimulation.modelIdentifier == "MultiDimIsolator", "read_model_description(validate=True)")

    case = json.loads(subprocess.run([exe, "case", "--json"], check=True, capture_output=True, text=True).stdout)
    groups = steady_groups(case)
    names = [n for g in groups.values() for n in g[0]] + ["energy.in", "energy.out", "energy.diss"]
    f0 = case["frequency_hz"]
    for step in [1e-4, 1e-3]:
        periods = 12
        stop = periods / f0
        res = simulate_fmu(
            fmu,
            stop_time=stop,
            output_interval=step,
            start_values={
                "excitation.frequency": f0,
                "excitation.Fx": 1.0,
                "excitation.Fz": 1.0,
                "excitation.My": 1.0,
                "excitation.startSteady": True,
            },
            output=names,
            validate=True,
        )
        t = res["time"]
        worst = steady_error(res, groups, f0)
        check(worst <= TOL, f"simulate_fmu, output interval {step} s, {len(t)} points: max rel. difference {worst:.2e}")
        T = t[-1]
        e_in, e_out, e_diss = res["energy.in"][-1], res["energy.out"][-1], res["energy.diss"][-1]
        # each energy against its own mean power from the mobility model
        # (the FMU's E_diss closes the balance of source and limbs, so the
        # balance alone would check nothing)
        rel = {
            name: abs(e - case[key] * T) / abs(case[key] * T)
            for name, e, key in [("E_in", e_in, "power_in"), ("E_out", e_out, "power_out"), ("E_diss", e_diss, "power_dissipated")]
        }
        check(
            all(r <= TOL for r in rel.values()),
            f"energies over {periods} periods vs the mobility model's powers times t: "
            + ", ".join(f"{n} {r:.1e}" for n, r in rel.items()),
        )

    return check.summary()


if __name__ == "__main__":
    sys.exit(main())
