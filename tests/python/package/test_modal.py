"""A modal foundation from Python (docs/foundations.md): the example
frame's joints move in three directions, and the package's cases and
sweeps are the command's, bit for bit, with the joints' (6, 3) and
(n, 6, 3) arrays; a study runs on it."""

from __future__ import annotations

import sys

import numpy as np

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples" / "frame-foundation"))
import frame as fe  # noqa: E402

import isolator  # noqa: E402


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


def cplx(a) -> np.ndarray:
    a = np.asarray(a, float)
    return a[..., 0] + 1j * a[..., 1]


def test_the_frame_from_python_is_the_commands(run_json, tmp_path):
    fe.write_all(tmp_path, 30)
    iso = isolator.Isolator.from_file(tmp_path / "frame.toml")
    assert "modal foundation, 30 modes" in repr(iso)
    for f in (12.0, 46.5, 150.0):
        c = iso.case(f)
        want = run_json("case", "--config", str(tmp_path / "frame.toml"), "--freq", repr(f), "--json")
        assert c.joint_velocity.shape == (6, 3) and c.joint_force.shape == (6, 3)
        assert same_bits(c.joint_velocity, cplx(want["joint_velocity"])), f
        assert same_bits(c.joint_force, cplx(want["joint_force"])), f
        assert c.power_out == want["power_out"]
        # the joints move in their plane: the in-plane velocities are not small
        assert np.abs(c.joint_velocity[:, :2]).max() > 0.05 * np.abs(c.joint_velocity[:, 2]).max()
    freqs = np.geomspace(5.0, 200.0, 300)
    s = iso.sweep(freqs)
    assert s.joint_velocity.shape == (300, 6, 3) and s.joint_force.shape == (300, 6, 3)
    one = iso.case(freqs[200])
    assert same_bits(s.joint_velocity[200], one.joint_velocity)
    assert same_bits(iso.sweep(freqs, threads=1).joint_force, s.joint_force)
    # the table's v_C columns are the z components
    assert same_bits(s.table[:, 12], np.sqrt(s.joint_velocity[:, 0, 2].real**2 + s.joint_velocity[:, 0, 2].imag**2))


def test_a_study_on_a_modal_foundation_runs(tmp_path):
    fe.write_all(tmp_path, 20)
    study = isolator.Study.from_toml(
        """
isolator = "frame.toml"
frequencies = { from = 5.0, to = 200.0, points = 40, log = true }
[[vary]]
path = "limbs.stiffness"
relative_sd = 0.05
[[metric]]
name = "tp"
kind = "transmissibility-db"
band = [5.0, 200.0]
[run]
method = "monte-carlo"
samples = 6
seed = 3
minimise = "tp"
""",
        base_dir=tmp_path,
    )
    r = study.run(threads=1)
    assert r.variants["tp"].shape == (6,) and np.isfinite(r.variants["tp"]).all()
    # the best design names the foundation's files by their full paths: it reads from anywhere
    assert r.best is not None
    again = isolator.Isolator.from_toml(r.best.to_toml())
    assert again.case(30.0).power_out == r.best.case(30.0).power_out
    # each variant is its own isolator's sweep on the frame
    base = isolator.Isolator.from_file(tmp_path / "frame.toml")
    f = np.geomspace(5.0, 200.0, 40)
    for i in range(2):
        k = [r.variants[f"limbs.stiffness[{j}]"][i] for j in range(1, 7)]
        tp = base.replace({"limbs.stiffness": k}).sweep(f).transmissibility
        assert abs(10 * np.log10(tp).mean() - r.variants["tp"][i]) < 1e-9


def test_the_coupled_mobility_has_the_joints_three_directions(tmp_path):
    fe.write_all(tmp_path, 30)
    iso = isolator.Isolator.from_file(tmp_path / "frame.toml")
    f = np.array([7.0, 46.5, 130.0])
    g = iso.mobility(f)
    assert g.shape == (3, 24, 24)
    frf = iso.frf(f)
    assert frf["coupled"].shape == (3, 24, 24) and frf["foundation"].shape == (3, 18, 18)
    assert same_bits(frf["coupled"], g)
    force = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0])
    for k, fk in enumerate(f):
        c = iso.case(fk, force.tolist())
        v = g[k][:, :6] @ force
        want = np.concatenate([c.source_velocity, c.joint_velocity.reshape(18)])
        assert np.max(np.abs(v - want)) < 1e-10 * np.max(np.abs(want)), fk
        assert np.max(np.abs(g[k] - g[k].T)) < 1e-11 * np.max(np.abs(g[k]))  # reciprocity


def test_the_time_domain_of_a_modal_foundation_from_python(tmp_path):
    """statespace() on the frame (20 modes and its residual): numpy's own
    C (jω − A)⁻¹ B + D is the mobility model's case — the source's twist,
    the axial forces, the joints' velocities along the limbs S_i · v_A,i and
    the limbs' forces — to 1e-9, and modes()'s coupled frequencies are
    numpy's eigenvalues of A."""
    fe.write_all(tmp_path, 20)
    iso = isolator.Isolator.from_file(tmp_path / "frame.toml")
    ss = iso.statespace()
    a, b, c, d = ss["A"], ss["B"], ss["C"], ss["D"]
    assert a.shape == (2 * (6 + 20 + 6) - 6,) * 2 and ss["inputs"][6] == "foundation.F[1]"
    force = np.array([0.7, -0.4, 1.1, 0.02, -0.05, 0.03])
    for f in (3.0, 46.5, 150.0):
        w = 2 * np.pi * f
        y = (c @ np.linalg.solve(1j * w * np.eye(len(a)) - a, b) + d)[:, :6] @ force
        case = iso.case(f, force=force)
        s = np.real(case.joint_force / case.axial_force[:, None])
        want = np.concatenate([case.source_velocity, case.axial_force, np.sum(s * case.joint_velocity, axis=1),
                               case.axial_force])
        for k in range(4):
            part, ref = y[6 * k:6 * k + 6], want[6 * k:6 * k + 6]
            assert np.abs(part - ref).max() <= 1e-9 * np.abs(ref).max(), (f, k)
    ev = np.linalg.eigvals(a)
    listed = sorted(m["frequency_hz"] for m in iso.modes()["coupled"])
    ours = sorted(abs(z) / (2 * np.pi) for z in ev if z.imag >= -1e-9 * abs(z))
    assert len(listed) == len(ours)
    assert np.allclose(listed, ours, rtol=1e-8)
