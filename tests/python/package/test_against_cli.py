"""The package against the `isolator` command, bit for bit: both run the
same Rust model, so every number the package returns must be the one the
command prints (JSON and NPY hold doubles exactly; CSV writes the shortest
form that reads back to the same double)."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

import isolator

VECTORS = ["axial_force", "source_velocity", "joint_velocity", "joint_force"]
SCALARS = ["power_in", "power_out", "power_dissipated", "transmissibility"]


def pairs(v) -> np.ndarray:
    return np.array([complex(re, im) for re, im in v])


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


CASES = [
    (120.0, None),
    (3.7, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
    (61.25, [1.0, -2.0, 0.5, 0.1, -0.3, 0.2]),
    (199.0, [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
]


@pytest.mark.parametrize("preset", ["paper", "paper-n-per-mm"])
@pytest.mark.parametrize("freq,force", CASES)
def test_case_is_the_commands_case(run_json, presets_dir, preset, freq, force):
    iso = isolator.Isolator.preset(preset)
    args = ["--config", str(presets_dir / f"{preset}.toml"), "case", "--json", "--freq", repr(freq)]
    if force is not None:
        args += ["--force", ",".join(repr(x) for x in force)]
    want = run_json(*args)
    got = iso.case(freq, force)
    assert got.frequency == want["frequency_hz"]
    for k in VECTORS:
        v = getattr(got, k)
        assert v.shape == (6,) and v.dtype == np.complex128, k
        assert same_bits(v, pairs(want[k])), k
    for k in SCALARS:
        assert isinstance(getattr(got, k), float), k
        assert getattr(got, k) == want[k], k


def test_a_replaced_isolator_is_the_commands_file(run_json, tmp_path, paper):
    iso = paper.replace({"limbs.stiffness": [6e3, 3e3, 3e3, 2e3, 2e3, 2e3], "foundation.loss_factor": 0.05})
    path = tmp_path / "stiff.toml"
    path.write_text(iso.to_toml())
    want = run_json("--config", str(path), "case", "--json", "--freq", "42.0")
    got = iso.case(42.0)
    for k in VECTORS:
        assert same_bits(getattr(got, k), pairs(want[k])), k
    assert got.power_out == want["power_out"]


@pytest.mark.parametrize("preset", ["paper", "paper-n-per-mm"])
def test_static_and_modes_are_the_commands_documents(run_json, presets_dir, preset):
    iso = isolator.Isolator.preset(preset)
    config = str(presets_dir / f"{preset}.toml")
    assert iso.static() == run_json("--config", config, "static", "--json")
    assert iso.modes() == run_json("--config", config, "modes", "--json")


def test_statespace_is_the_commands_file(run, paper, tmp_path):
    out = tmp_path / "ss.json"
    run("statespace", "--out", str(out))
    want = json.loads(out.read_text())
    got = paper.statespace()
    for k in "ABCD":
        assert got[k].dtype == np.float64 and same_bits(got[k], np.array(want[k], dtype=float)), k
    for k in ("states", "inputs", "outputs"):
        assert got[k] == want[k], k
    n = len(got["states"])
    assert got["A"].shape == (n, n) and got["B"].shape == (n, 12) and got["C"].shape == (24, n)


def test_sweep_is_the_commands_sweep(run, paper, tmp_path):
    npy = tmp_path / "s.npy"
    run("sweep", "--from", "2", "--to", "180", "--points", "157", "--log", "--npy", str(npy), "--force", "1,0,1,0,1,0")
    want = np.load(npy)
    # the command's grid, computed as it computes it: from * (to/from)^(k/n)
    f = np.array([2.0 * (180.0 / 2.0) ** (k / 156) for k in range(156)] + [180.0])
    assert same_bits(f, want["frequency [Hz]"])
    s = paper.sweep(f, [1, 0, 1, 0, 1, 0])
    assert list(s.columns) == list(want.dtype.names)
    df = s.to_pandas()
    for name in want.dtype.names:
        assert same_bits(df[name].to_numpy(), want[name]), name
    assert same_bits(s.transmissibility, want["T_P [1]"])
    moduli = np.stack([want[f"|F_C{i}| [N]"] for i in range(1, 7)], axis=1)
    assert same_bits(np.sqrt(s.joint_force.real**2 + s.joint_force.imag**2), moduli)
    # T_F only in the excited directions, NaN in the others
    assert np.isnan(s.force_transmissibility[:, [1, 3, 5]]).all()
    assert same_bits(s.force_transmissibility[:, 0], want["T_F Fx [1]"])


def test_frf_is_the_commands_csv(run, paper, tmp_path):
    run("frf", "--from", "1", "--to", "150", "--points", "40", "--out", str(tmp_path))
    for name, key in [("coupled", "coupled"), ("source", "source"), ("foundation", "foundation"), ("limbs", "limbs")]:
        rows = list(csv.reader(io.StringIO((tmp_path / f"{name}.csv").read_text())))
        header, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
        freqs = data[:, 0]
        got = paper.frf(freqs)
        values = data[:, 1::2] + 1j * data[:, 2::2]
        mine = got[key].reshape(len(freqs), -1)
        assert mine.shape == values.shape, name
        assert same_bits(mine, values), name
        assert same_bits(got["frequency"], freqs)
    gamma = paper.mobility(freqs)
    assert same_bits(gamma, got["coupled"])
