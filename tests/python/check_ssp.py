"""fmpy as the external master of IsolatorSystem.ssp (RigidSource +
IsolatorMount + PlateFoundation): read_ssd validates the SSD against the
SSP 1.0 schema, fmpy.ssp.simulation.simulate_ssp runs it with the system's
parameter set (the paper's 120 Hz case) and its results are compared with
fmpy's simulate_fmu of MultiDimIsolator from rest under the same
excitation, at two communication steps.

simulate_ssp applies only the parameters it is given, steps every component
from the values of the previous communication point (Jacobi with a one-step
delay on every connection) and records each row with the step's *start*
time but the values at its end. Because every exchanged value is one step
late, the co-simulated trajectory lags by about one step, and the label
offset happens to compensate most of that lag: compared as labelled, the
forces agree to a few 1e-3; compared at the times the values belong to, the
lag of ω h (7.5 % at h = 1e-4 s and 120 Hz) shows. Either way the coupling
is first order: the check asks for the observed order in both alignments and
for the bottom-joint and axial forces, as labelled, within 1 % at h = 5e-5 s.

Then the same system as an fmpy container FMU (fmpy.container_fmu, the
FMI 2.0 container fmpy ships a binary for): the three components inside one
FMU, wired by the SSD's connections, stepped by the container at a fixed
internal step. fmpy 0.3.32 needs two workarounds, both applied here: the
connections' variable type must be written as "Float64" (it writes the
FMI 2 type name "Real", which the container binary rejects), and the
container's variable list must start with an independent `time` at value
reference 0 (the binary maps value reference k to the (k-1)-th mapped
variable). The check asks for first order and for the forces within 1 %.

Last, a second importer's container: fmu-manipulation-toolbox's
`fmucontainer` builds one FMU of IsolatorSystemExcited.ssp at a fixed step
(it passes its embedded FMUs resource URIs of the form file:////tmp/…,
which the FMUs take as the local /tmp/…). Its outputs are the system's
connectors, named as MultiDimIsolator's; every exchanged value is one step
late (Jacobi), so the check asks for first order as labelled and, with the
step's lag taken out, for the forces within 1 % at h = 5e-5 s.

usage: python check_ssp.py path/to/IsolatorSystem.ssp path/to/MultiDimIsolator.fmu
"""

from __future__ import annotations

import copy
import math
import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd
from fmpy.validation import validate_fmu

from checks import Checks

SCRATCH: list[pathlib.Path] = []
# 60 periods of the 120 Hz excitation: both runs start from rest, so the window
# compared need not be the steady state (the errors are those of 2 s to two digits)
T_END = 0.5
WINDOW = 2.0 / 120.0
# how the rows are timed: as fmpy labels them (the step's start), and at
# the step's end, where the values were read
ALIGNMENTS = {"as labelled": 0.0, "at the step's end": 1.0}


def container(ssp: str, ssd, step: float) -> str:
    """An fmpy container FMU of the SSP's three components, internal step `step`."""
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import CoSimulation, ModelDescription, ModelVariable, Unknown

    tmp = pathlib.Path(tempfile.mkdtemp(prefix="isolator-container-"))
    SCRATCH.append(tmp)
    with zipfile.ZipFile(ssp) as z:
        z.extractall(tmp / "ssp")
    comps = {}
    for e in ssd.system.elements:
        f = tmp / "ssp" / e.source
        md = read_model_description(str(f))
        comps[e.name] = (Component(name=e.name, filename=f, modelDescription=md), {v.name: v for v in md.modelVariables})
    md = ModelDescription(fmiVersion="2.0", modelName="IsolatorContainer", instantiationToken="{7d0c6a52-1b7e-4c1e-9a55-4f1a2b3c4d5e}")
    md.coSimulation = CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=step)
    variables = [ModelVariable(name="time", valueReference=0, type="Real", causality="independent", variability="continuous")]
    mappings = {}

    def expose(element: str, name: str, causality: str, variability: str, initial=None) -> None:
        c, vs = comps[element]
        v = ModelVariable(name=f"{element}.{name}", valueReference=len(variables), type="Real", causality=causality, variability=variability, initial=initial)
        v.start = vs[name].start
        variables.append(v)
        mappings[v] = [(c, vs[name])]

    for k in range(1, 7):
        expose("mount", f"bottom[{k}].Fz", "output", "continuous")
        expose("plate", f"bottom[{k}].vz", "output", "continuous")
        expose("mount", f"limb[{k}].f", "output", "continuous")
    for w in ["frequency", "Fx", "Fy", "Fz", "Mx", "My", "Mz"]:
        expose("source", f"excitation.{w}", "parameter", "fixed", "exact")
    md.modelVariables = variables
    md.outputs = [Unknown(index=i + 1, variable=v) for i, v in enumerate(variables) if v.causality == "output"]
    md.initialUnknowns = list(md.outputs)
    connections = []
    for c in ssd.system.connections:
        if c.startElement is None or c.endElement is None:
            continue  # the system inputs stay 0 (the excitation is internal); system outputs are read inside
        (a, av), (b, bv) = comps[c.startElement], comps[c.endElement]
        sv, ev = copy.copy(av[c.startConnector]), copy.copy(bv[c.endConnector])
        sv.type = ev.type = "Float64"
        connections.append(Connection(startElement=a, startConnectors=[sv], endElement=b, endConnectors=[ev]))
    config = Configuration(
        parallelDoStep=False,
        modelDescription=md,
        components=[comps[e.name][0] for e in ssd.system.elements],
        connections=connections,
        variableMappings=mappings,
    )
    out = tmp / "IsolatorContainer.fmu"
    (tmp / "unzip").mkdir()
    create_container_fmu(config, tmp / "unzip", out)
    return str(out)


def group_errors(res, t, ref, groups) -> dict[str, float]:
    """Per group, max |x − x_ref| / max |x_ref| over the comparison window,
    the rows of `res` taken at times `t` and `ref` interpolated there."""
    keep = t >= T_END - WINDOW - 1e-12
    errors = {}
    for g, (cs, mo) in groups.items():
        worst = scale = 0.0
        for a, b in zip(cs, mo):
            want = np.interp(t[keep], ref["time"], ref[b])
            worst = max(worst, float(np.max(np.abs(res[a][keep] - want))))
            scale = max(scale, float(np.max(np.abs(want))))
        errors[g] = worst / scale
    return errors


def main() -> int:
    ssp, mono = sys.argv[1], sys.argv[2]
    check = Checks()

    ssd = read_ssd(ssp, validate=True)
    names = [e.name for e in ssd.system.elements]
    check(names == ["source", "mount", "plate"], f"read_ssd(validate=True): elements {names}")
    outs = [c for c in ssd.system.connectors if c.kind == "output"]
    fed = {c.endConnector: c for c in ssd.system.connections if c.endElement is None}
    wired = all(o.name in fed and fed[o.name].startElement in names for o in outs)
    check(
        len(outs) == 24 and wired,
        f"{len(outs)} system output connectors (twist, axial forces, joint velocities and forces), each fed by a component",
    )
    params = ssd.system.parameterBindings[0].parameterValues[0]
    values = {p.name: p.value for p in params.parameters}
    check(float(values["source.excitation.frequency"]) == 120.0, f"parameter set '{params.name}' carries the 120 Hz case ({len(values)} parameters)")

    start = {"excitation.frequency": float(values["source.excitation.frequency"])}
    for w in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]:
        start[f"excitation.{w}"] = float(values[f"source.excitation.{w}"])
    groups = {
        "bottom-joint forces": ([f"mount.bottom[{i}].Fz" for i in range(1, 7)], [f"joint[{i}].F" for i in range(1, 7)]),
        "bottom-joint velocities": ([f"plate.bottom[{i}].vz" for i in range(1, 7)], [f"joint[{i}].v" for i in range(1, 7)]),
        "axial forces": ([f"mount.limb[{i}].f" for i in range(1, 7)], [f"limb[{i}].f" for i in range(1, 7)]),
    }
    steps = [1e-4, 5e-5]
    refs = {
        h: simulate_fmu(
            mono,
            stop_time=T_END,
            step_size=h,
            output_interval=h,
            start_values=start,
            output=[n for g in groups.values() for n in g[1]],
        )
        for h in steps
    }
    errors = {}
    for h in steps:
        res = simulate_ssp(ssp, stop_time=T_END, step_size=h, parameter_set=params)
        row = {}
        for label, shift in ALIGNMENTS.items():
            for g, e in group_errors(res, res["time"] + shift * h, refs[h], groups).items():
                row[(label, g)] = e
        errors[h] = row
        for label in ALIGNMENTS:
            print(f"     h = {h:.0e} s, {label}: " + ", ".join(f"{g} {row[(label, g)]:.2e}" for g in groups))
    for key in errors[1e-4]:
        order = math.log(errors[1e-4][key] / errors[5e-5][key]) / math.log(2.0)
        check(0.8 < order < 1.3, f"simulate_ssp converges at first order ({key[0]}) in {key[1]}: observed order {order:.2f}")
    for g in ["bottom-joint forces", "axial forces"]:
        e = errors[5e-5][("as labelled", g)]
        check(e < 0.01, f"simulate_ssp at h = 5e-5 s, as labelled: {g} within 1 % ({e:.2e})")

    # the excited variant without any parameter set: the same run
    excited = str(pathlib.Path(ssp).with_name("IsolatorSystemExcited.ssp"))
    check(read_ssd(excited, validate=True).system.name == "IsolatorSystemExcited", "read_ssd(validate=True) of IsolatorSystemExcited.ssp")
    h = steps[0]
    short = 0.05
    with_set = simulate_ssp(ssp, stop_time=short, step_size=h, parameter_set=params)
    without = simulate_ssp(excited, stop_time=short, step_size=h)
    worst = max(float(np.max(np.abs(without[n] - with_set[n]))) / max(float(np.max(np.abs(with_set[n]))), 1e-300) for g in groups.values() for n in g[0])
    names_all = [n for g in groups.values() for n in g[0]]
    moving = max(float(np.max(np.abs(without[n]))) for n in names_all)
    plain = simulate_ssp(ssp, stop_time=short, step_size=h)
    still = max(float(np.max(np.abs(plain[n]))) for n in names_all)
    check(
        worst <= 1e-12 and moving > 0 and still == 0,
        f"IsolatorSystemExcited.ssp with no parameter set runs the parameter set's case: {worst:.1e} "
        f"(forces up to {moving:.2e}; IsolatorSystem.ssp without its set stays at rest: {still:.1e})",
    )

    # the same system as an fmpy container FMU
    cerr = {}
    for h in steps:
        fmu = container(ssp, ssd, h)
        problems = validate_fmu(fmu)
        if h == steps[0]:
            check(not problems, f"the container FMU passes validate_fmu ({len(problems)} problems)")
        res = simulate_fmu(fmu, stop_time=T_END, step_size=h, output_interval=h, start_values={"source." + k: v for k, v in start.items()})
        cerr[h] = group_errors(res, res["time"], refs[h], groups)
        print(f"     container, h = {h:.0e} s: " + ", ".join(f"{g} {e:.2e}" for g, e in cerr[h].items()))
    for g in groups:
        order = math.log(cerr[1e-4][g] / cerr[5e-5][g]) / math.log(2.0)
        check(0.8 < order < 1.3, f"the container converges at first order in {g}: observed order {order:.2f}")
    for g in ["bottom-joint forces", "axial forces"]:
        check(cerr[5e-5][g] < 0.01, f"the container at h = 5e-5 s: {g} within 1 % ({cerr[5e-5][g]:.2e})")

    # fmu-manipulation-toolbox's container of the excited SSP
    same = {g: (mo, mo) for g, (_, mo) in groups.items()}
    terr = {}
    for h in steps:
        tmp = pathlib.Path(tempfile.mkdtemp(prefix="isolator-toolbox-"))
        SCRATCH.append(tmp)
        shutil.copy(excited, tmp)
        tool = pathlib.Path(sys.executable).with_name("fmucontainer")
        run = subprocess.run(
            [str(tool), "-container", f"{pathlib.Path(excited).name}:{h}", "-fmu-directory", str(tmp)],
            capture_output=True,
            text=True,
        )
        fmu = tmp / "IsolatorSystemExcited.fmu"
        built = run.returncode == 0 and fmu.is_file()
        check(built, f"fmucontainer builds the container at h = {h:.0e} s")
        if not built:
            print(run.stdout[-2000:], run.stderr[-2000:])
            return check.summary()
        res = simulate_fmu(str(fmu), stop_time=T_END, step_size=h, output_interval=h, validate=False)
        for label, shift in {"as labelled": 0.0, "one step late": -1.0}.items():
            for g, e in group_errors(res, res["time"] + shift * h, refs[h], same).items():
                terr[(h, label, g)] = e
        print(f"     toolbox container, h = {h:.0e} s: " + ", ".join(
            f"{g} {terr[(h, 'as labelled', g)]:.2e} ({terr[(h, 'one step late', g)]:.2e} one step late)" for g in groups))
    for g in groups:
        order = math.log(terr[(1e-4, "as labelled", g)] / terr[(5e-5, "as labelled", g)]) / math.log(2.0)
        check(0.8 < order < 1.3, f"the toolbox container converges at first order in {g}: observed order {order:.2f}")
    for g in ["bottom-joint forces", "axial forces"]:
        e = terr[(5e-5, "one step late", g)]
        check(e < 0.01, f"the toolbox container at h = 5e-5 s, one step late: {g} within 1 % ({e:.2e})")
    return check.summary()


if __name__ == "__main__":
    try:
        code = main()
    finally:
        for d in SCRATCH:
            shutil.rmtree(d, ignore_errors=True)
    sys.exit(code)
