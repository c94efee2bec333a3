"""The FMU of an isolator on a modal foundation (docs/foundations.md), as
fmpy drives it: `cargo xtask fmu --config frame.toml` of the example frame
(40 modes and its static compliance: the joints along the limbs are
first-order states with poles near 3.6e6 1/s) packs the foundation's data
into the FMUs' resources, so the original files are moved away before any
FMU is loaded. fmpy must validate every FMU built (FMI 2.0 and 3.0); the
MultiDimIsolator, co-simulated from the 120 Hz steady state of its
internal excitation, must equal the mobility model's complex amplitudes
(`isolator case --json` on the original description) at every output
point to 1e-6 of each group's amplitude — the source's twist, the axial
forces, the joints' velocities along the limbs S_i · v_A,i and the limbs'
forces on the foundation — and its energies over whole periods the 3-D
P_in, P_out, P_diss times t, FMI 2.0 and FMI 3.0 alike (and a serialized
state continues bit for bit in another instance); as model
exchange (CVode at 1e-10, stiff: the joints' fast poles) the same. With
the residual and massless joints the foundation has no component FMU (the
build says why, naming the field), so there is no SSP; the same frame with
its joints carrying their static loads (the joints' 18 directions DOFs of
their own on the residual spring) gets the ModalFoundation FMU and the SSP, which fmpy's
simulate_ssp must run to MultiDimIsolator's axial forces and source twist at
first order in the step, its error extrapolated to a zero step near zero;
ModalFoundation as model exchange (CVode) must equal its co-simulation
under held forces, and a serialized state with a byte changed must be
refused with a message (or restore harmlessly), never crash the importer.

usage: python check_fmu_modal.py path/to/isolator
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from check_fmi3 import column, fmi3_element
from checks import Checks, steady_error

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "examples" / "frame-foundation"))
import frame as fe  # noqa: E402

TOL = 1e-6


def cplx(a) -> np.ndarray:
    a = np.asarray(a, float)
    return a[..., 0] + 1j * a[..., 1]


def groups_of(case: dict) -> dict:
    """The 24 outputs in four groups with their amplitudes, the joints'
    rows along the limbs: S_i from the 3-D force f_i S_i."""
    f = cplx(case["axial_force"])
    v3, f3 = cplx(case["joint_velocity"]), cplx(case["joint_force"])  # (6, 3)
    s = np.real(f3 / f[:, None])
    assert np.allclose(np.linalg.norm(s, axis=1), 1.0, atol=1e-12), "unit limb directions"
    along = np.sum(s * v3, axis=1)
    return {
        "source": (["source.vx", "source.vy", "source.vz", "source.wx", "source.wy", "source.wz"],
                   cplx(case["source_velocity"])),
        "limb": ([f"limb[{i}].f" for i in range(1, 7)], f),
        "joint.v": ([f"joint[{i}].v" for i in range(1, 7)], along),
        "joint.F": ([f"joint[{i}].F" for i in range(1, 7)], f),
    }


def main() -> int:
    cli = sys.argv[1]
    check = Checks()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        fe.write_all(out / "frame", 40)
        config = out / "frame" / "frame.toml"
        case = json.loads(subprocess.run([cli, "case", "--config", str(config), "--json"], check=True,
                                         capture_output=True, text=True).stdout)
        fmus = out / "fmu"
        build = subprocess.run(["cargo", "xtask", "fmu", "--config", str(config), "--platforms", "linux64",
                                "--out-dir", str(fmus)], check=True, capture_output=True, text=True, cwd=ROOT)
        note = next((line.strip() for line in build.stderr.splitlines() if "no ModalFoundation" in line), "")
        check("foundation.joint_masses[0]" in note and not list(fmus.glob("*.ssp")),
              f"the frame with its residual and massless joints has no foundation component, and so no SSP: {note}")
        # nothing of the original description is needed any more
        shutil.move(str(out / "frame"), str(out / "gone"))
        built = sorted(fmus.glob("*.fmu")) + sorted((fmus / "fmi3").glob("*.fmu"))
        names = sorted({p.name for p in built})
        check(names == ["IsolatorMount.fmu", "MultiDimIsolator.fmu", "RigidSource.fmu"] and len(built) == 6,
              f"cargo xtask fmu --config frame.toml: {len(built)} FMUs ({', '.join(names)}), FMI 2.0 and 3.0")
        for fmu in built:
            problems = validate_fmu(str(fmu))
            check(not problems, f"fmpy validate {fmu.relative_to(out)}: {len(problems)} problems {problems[:2]}")
        groups = groups_of(case)
        names2 = [n for cols, _ in groups.values() for n in cols] + ["energy.in", "energy.out", "energy.diss"]
        f0 = case["frequency_hz"]
        start2 = {"excitation.frequency": f0, "excitation.Fx": 1.0, "excitation.Fz": 1.0, "excitation.My": 1.0,
                  "excitation.startSteady": True}
        start3 = {"excitation.frequency": f0, "excitation.F": [1.0, 0.0, 1.0], "excitation.M": [0.0, 1.0, 0.0],
                  "excitation.startSteady": True}
        fmu2, fmu3 = fmus / "MultiDimIsolator.fmu", fmus / "fmi3" / "MultiDimIsolator.fmu"
        md3 = read_model_description(str(fmu3))
        runs = [(fmu2, "CoSimulation", 12), (fmu3, "CoSimulation", 12), (fmu2, "ModelExchange", 3),
                (fmu3, "ModelExchange", 3)]
        for fmu, kind, periods in runs:
            three = fmu == fmu3
            outputs = sorted({fmi3_element(md3, n)[0] for n in names2}) if three else names2
            extra = dict(solver="CVode", relative_tolerance=1e-10) if kind == "ModelExchange" else {}
            res = simulate_fmu(str(fmu), fmi_type=kind, stop_time=periods / f0, output_interval=1.0 / (f0 * 25),
                               start_values=start3 if three else start2, output=outputs, **extra)
            got = {n: column(res, md3, n) if three else res[n] for n in names2}
            got["time"] = res["time"]
            worst = steady_error(got, groups, f0)
            t = res["time"][-1]
            rel = {
                name: abs(got[col][-1] - case[key] * t) / abs(case["power_in"] * t)
                for name, col, key in [("E_in", "energy.in", "power_in"), ("E_out", "energy.out", "power_out"),
                                       ("E_diss", "energy.diss", "power_dissipated")]
            }
            tol = TOL
            check(worst <= tol and all(r <= tol for r in rel.values()),
                  f"{fmu.relative_to(out)} as {kind} from its 120 Hz steady state, {len(res['time'])} points: the "
                  f"mobility model to {worst:.1e}; energies " + ", ".join(f"{n} {r:.1e}" for n, r in rel.items())
                  + f" of E_in (< {tol:g})")
        # a serialized state of one instance continues bit for bit in another
        # (the foundation's data is each instance's own, never in the state)
        check(*restored(fmu2, f0))
        system(check, out)
    return check.summary()


# the co-simulation against the whole system: both from rest, the last two
# periods of 120 Hz compared (as check_ssp.py does for the plate)
T_END = 0.1
WINDOW = 2.0 / 120.0


def system(check: Checks, out: Path) -> None:
    """The frame with its static compliance, its joints carrying their
    static loads (a residual with a mass at every joint: the joints' 18
    directions are DOFs of their own, in the foundation alone and in the
    whole system): the ModalFoundation FMU and the SSP of the three
    components, run by fmpy's simulate_ssp against MultiDimIsolator from
    rest — the axial forces and the source's twist, first order in the
    step towards the whole system (Jacobi with a step's delay on every
    connection: about 2 % at 1e-5 s on the frame's stiff upper modes,
    against 1 % at 5e-5 s on the plate)."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd

    fe.write_all(out / "massive", 40)
    config = out / "massive" / "frame.toml"
    text = config.read_text()
    # the joints carry their static loads (massless joints have no
    # component on the residual spring; on a frame's stiff upper modes they
    # would also make the explicit coupling unstable at these steps: the
    # dampers' feedthrough against next to no mass)
    config.write_text("\n".join(line + '\njoint_masses = "static"' if line.startswith("static_compliance") else line
                                for line in text.splitlines()) + "\n")
    fmus = out / "fmu-massive"
    subprocess.run(["cargo", "xtask", "fmu", "--config", str(config), "--platforms", "linux64", "--out-dir",
                    str(fmus)], check=True, capture_output=True, cwd=ROOT)
    shutil.move(str(out / "massive"), str(out / "massive-gone"))
    built = sorted(p.relative_to(fmus).as_posix() for d in [fmus, fmus / "fmi3"] for p in d.iterdir()
                   if p.suffix in (".fmu", ".ssp"))
    want = ["IsolatorMount.fmu", "IsolatorSystem.ssp", "IsolatorSystemExcited.ssp", "ModalFoundation.fmu",
            "MultiDimIsolator.fmu", "RigidSource.fmu"]
    expected = sorted(want + [f"fmi3/{n}" for n in want if n.endswith(".fmu")] + ["fmi3/IsolatorSystem.ssp"])
    check(built == expected, f"a residual and joint masses: ModalFoundation and the SSPs built ({', '.join(built)})")
    for fmu in [fmus / "ModalFoundation.fmu", fmus / "fmi3" / "ModalFoundation.fmu"]:
        problems = validate_fmu(str(fmu))
        check(not problems, f"fmpy validate {fmu.relative_to(out)}: {len(problems)} problems {problems[:2]}")
    md = read_model_description(str(fmus / "ModalFoundation.fmu"))
    ins = [v.name for v in md.modelVariables if v.causality == "input"]
    outs2 = [v.name for v in md.modelVariables if v.causality == "output"]
    check(len(ins) == 18 and len(outs2) == 18, f"ModalFoundation: {len(ins)} force inputs, {len(outs2)} velocity outputs")
    check(*component_restored(fmus / "ModalFoundation.fmu"))
    for fmu in [fmus / "ModalFoundation.fmu", fmus / "fmi3" / "ModalFoundation.fmu"]:
        check(*component_exchange(fmu, out))
    check(*component_forged(fmus / "ModalFoundation.fmu"))
    ssp = str(fmus / "IsolatorSystem.ssp")
    ssd = read_ssd(ssp, validate=True)
    names = [e.name for e in ssd.system.elements]
    outs = [c for c in ssd.system.connectors if c.kind == "output"]
    check(names == ["source", "mount", "foundation"] and len(outs) == 48,
          f"read_ssd(validate=True): elements {names}, {len(outs)} system outputs (twist, axial forces, the joints' "
          "3-D velocities and forces)")
    params = ssd.system.parameterBindings[0].parameterValues[0]
    values = {p.name: float(p.value) for p in params.parameters if p.name.startswith("source.excitation.")}
    start = {n.removeprefix("source."): v for n, v in values.items()}
    twist = ["vx", "vy", "vz", "wx", "wy", "wz"]
    groups = {
        "axial forces": ([f"mount.limb[{i}].f" for i in range(1, 7)], [f"limb[{i}].f" for i in range(1, 7)]),
        "source twist": ([f"source.source.{w}" for w in twist], [f"source.{w}" for w in twist]),
    }
    steps = [2e-5, 1e-5]
    errors = {}
    for h in steps:
        ref = simulate_fmu(str(fmus / "MultiDimIsolator.fmu"), stop_time=T_END, step_size=h, output_interval=h,
                           start_values=start, output=[n for g in groups.values() for n in g[1]])
        res = simulate_ssp(ssp, stop_time=T_END, step_size=h, parameter_set=params)
        keep = res["time"] >= T_END - WINDOW - 1e-12
        row = {}
        for g, (cs, mo) in groups.items():
            worst = scale = 0.0
            for a, b in zip(cs, mo):
                want_ = np.interp(res["time"][keep], ref["time"], ref[b])
                worst = max(worst, float(np.max(np.abs(res[a][keep] - want_))))
                scale = max(scale, float(np.max(np.abs(want_))))
            row[g] = worst / scale
        errors[h] = row
        print(f"     h = {h:.0e} s: " + ", ".join(f"{g} {e:.2e}" for g, e in row.items()))
    # first order, and its limit is the whole system: the error
    # extrapolated to h = 0 (Richardson, e₂ + (e₂ − e₁) for halved steps) is
    # a small part of the error at the finer step
    for g in groups:
        e1, e2 = errors[steps[0]][g], errors[steps[1]][g]
        order = math.log(e1 / e2) / math.log(steps[0] / steps[1])
        limit = abs(2.0 * e2 - e1)
        check(0.8 < order < 1.3 and limit < 0.15 * e2 and e2 < 0.05,
              f"simulate_ssp of the modal SSP against MultiDimIsolator, {g}: first order (observed {order:.2f}), "
              f"{e2:.2e} at h = {steps[1]:g} s (< 5 %), extrapolated to h = 0: {limit:.1e}")


def resumed(fmu: Path, h: float, start: dict, inputs: dict, late: dict) -> tuple[float, int, list, int]:
    """Instance a of `fmu` (`start` set before initialization, `inputs`
    after it) runs 40 steps of h, takes `late`, and its serialized state is
    restored into a fresh instance b; both run 40 steps more. Returns the
    largest difference of their outputs, the state's bytes, a's outputs at
    the save and how many outputs there are."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    unzipped = extract(str(fmu))

    def started(name: str) -> FMU2Slave:
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        if start:
            s.setReal([vr[n] for n in start], list(start.values()))
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s

    a = started("a")
    if inputs:
        a.setReal([vr[n] for n in inputs], list(inputs.values()))
    t = 0.0
    for _ in range(40):
        a.doStep(t, h)
        t += h
    a.setReal([vr[n] for n in late], list(late.values()))
    at_save = a.getReal(outs)
    saved = a.serializeFMUstate(a.getFMUstate())
    b = started("b")
    b.setFMUstate(b.deSerializeFMUstate(saved))
    worst = 0.0
    for _ in range(40):
        a.doStep(t, h)
        b.doStep(t, h)
        t += h
        worst = max(worst, max(abs(x - y) for x, y in zip(a.getReal(outs), b.getReal(outs))))
    for s in (a, b):
        s.terminate()
        s.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
    return worst, len(saved), at_save, len(outs)


def restored(fmu: Path, f0: float) -> tuple[bool, str]:
    start = {"excitation.frequency": f0, "excitation.Fz": 1.0, "excitation.My": 1.0}
    worst, size, _, n = resumed(fmu, 1.0 / (f0 * 25), start, {}, {"source.Fx": 3.0})
    return worst == 0.0, (f"a serialized state ({size} bytes) restored into a fresh instance continues bit "
                          f"for bit over 40 steps, all {n} outputs (max difference {worst:g})")


def component_restored(fmu: Path) -> tuple[bool, str]:
    """ModalFoundation under held forces in all three directions: it moves
    in all three, and a serialized state (the modes' state and the held
    forces) restored into a fresh instance continues bit for bit."""
    forces = {"bottom[1].Fx": 2.0, "bottom[3].Fy": -1.0, "bottom[5].Fz": 3.0}
    worst, size, moved, _ = resumed(fmu, 1e-4, {}, forces, {"bottom[2].Fy": 0.5})
    live = [max(abs(moved[3 * i + k]) for i in range(6)) for k in range(3)]
    return worst == 0.0 and min(live) > 0.0, (
        f"ModalFoundation under held 3-D forces moves in x, y and z (largest |v| {live[0]:.1e}, {live[1]:.1e}, "
        f"{live[2]:.1e} m/s), and a serialized state ({size} bytes) continues bit for bit in a fresh "
        f"instance over 40 steps (max difference {worst:g})")


def component_exchange(fmu: Path, out: Path) -> tuple[bool, str]:
    """ModalFoundation as model exchange (CVode, tight: the joints on the
    residual spring are fast) against its co-simulation, which is exact for
    held forces: the same 18 velocities under held 3-D forces."""
    md = read_model_description(str(fmu))
    fmi3 = md.fmiVersion.startswith("3")
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    forces = {"bottom[1].Fx": 2.0, "bottom[3].Fy": -1.0, "bottom[5].Fz": 3.0, "bottom[6].Fx": -0.5}
    if fmi3:
        start = {}
        variables = {v.name: v for v in md.modelVariables}
        for n, x in forces.items():
            name, k = fmi3_element(md, n)
            size = math.prod(int(d.start) for d in variables[name].dimensions)
            start.setdefault(name, [0.0] * size)[k] = x
        outs = sorted({fmi3_element(md, n)[0] for n in outs})
    else:
        start = forces
    h, stop = 1e-4, 0.005
    cs = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop, step_size=h, output_interval=h,
                      start_values=start, output=outs)
    me = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-11,
                      stop_time=stop, output_interval=h, start_values=start, output=outs)
    n = min(len(cs), len(me))
    a = np.column_stack([np.asarray(cs[c][:n]).reshape(n, -1) for c in outs])
    b = np.column_stack([np.asarray(me[c][:n]).reshape(n, -1) for c in outs])
    scale = float(np.max(np.abs(a)))
    e = float(np.max(np.abs(a - b))) / scale
    return n > 40 and a.shape[1] == 18 and scale > 0 and e < 1e-8, (
        f"{fmu.relative_to(out)} as model exchange (CVode) under held 3-D forces: its 18 velocities equal the "
        f"co-simulation's (exact for held inputs) to {e:.1e} of their largest over {n} points (< 1e-8)")


def component_forged(fmu: Path) -> tuple[bool, str]:
    """A serialized state of ModalFoundation with one byte changed is
    refused (fmi2Error), or restores to an instance that still steps to
    finite outputs: never a crash of the importer."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    from ctypes import byref
    from fmpy import fmi2

    md = read_model_description(str(fmu))
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    unzipped = extract(str(fmu))
    # the FMU's messages kept, not printed (one refusal per forged state)
    said: list[str] = []
    callbacks = fmi2.fmi2CallbackFunctions()
    callbacks.logger = fmi2.fmi2CallbackLoggerTYPE(lambda env, name, status, category, message:
                                                   said.append(message.decode(errors="replace")))
    callbacks.allocateMemory = fmi2.defaultCallbacks.allocateMemory
    callbacks.freeMemory = fmi2.defaultCallbacks.freeMemory
    from fmpy.logging import addLoggerProxy
    addLoggerProxy(byref(callbacks))

    def started(name: str) -> FMU2Slave:
        i = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        i.instantiate(callbacks=callbacks)
        i.setupExperiment(startTime=0.0)
        i.enterInitializationMode()
        i.exitInitializationMode()
        return i

    s = started("saved")
    s.doStep(0.0, 1e-4)
    good = bytes(s.serializeFMUstate(s.getFMUstate()))
    s.terminate()
    s.freeInstance()
    refused = harmless = 0
    for at in range(0, len(good), max(1, len(good) // 20)):
        bad = bytearray(good)
        bad[at] ^= 0x5A
        # a fresh instance each time: after fmi2Error only fmi2FreeInstance
        # (or fmi2Reset) is allowed
        i = started("forged")
        before = len(said)
        try:
            i.setFMUstate(i.deSerializeFMUstate(bytes(bad)))
        except Exception:  # fmpy raises on fmi2Error: the state was refused
            # ... with a message of its own, saying why
            refused += any("serialized state" in m for m in said[before:])
        else:
            i.doStep(1e-4, 1e-4)
            harmless += all(math.isfinite(x) for x in i.getReal(outs))
        i.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
    tried = len(range(0, len(good), max(1, len(good) // 20)))
    return refused + harmless == tried and refused > 0, (
        f"ModalFoundation: {tried} serialized states with one byte changed: {refused} refused (each saying why, "
        f"e.g. \"{said[0] if said else ''}\"), {harmless} restored and stepping to finite outputs, none crashed")


if __name__ == "__main__":
    sys.exit(main())
