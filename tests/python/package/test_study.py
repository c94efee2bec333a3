"""Design studies from Python: the same rows, summary and best design as
``isolator study`` bit for bit, the same bits on one thread, all cores and
a Dask cluster of two worker processes; bad studies are ValueErrors with
the command's message; everything pickles."""

from __future__ import annotations

import json
import pickle
import subprocess

import numpy as np
import pytest

import isolator

STUDY = """
isolator = "paper-n-per-mm"
force = [0, 0, 1, 0, 0.3, 0]
frequencies = { from = 5.0, to = 200.0, points = 50, log = true }

[[vary]]
path = "limbs.stiffness"
low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]
high = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]
[[vary]]
path = "limbs.damping[0]"
relative_sd = 0.1

[[metric]]
name = "tp"
kind = "transmissibility-db"
band = [5.0, 60.0]
[[metric]]
name = "deflection"
kind = "static-deflection"
[[metric]]
name = "tf"
kind = "force-transmissibility"

[[constraint]]
metric = "deflection"
max = 2.4e-4

[run]
method = "monte-carlo"
samples = 60
seed = 3
minimise = "tp"
"""


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    p = d / "study.toml"
    p.write_text(STUDY)
    return p


@pytest.fixture(scope="module")
def result(study_file):
    return isolator.Study.from_file(study_file).run(threads=1)


def test_the_command_and_the_package_agree_bit_for_bit(cli, study_file, result, tmp_path):
    out = tmp_path / "out"
    subprocess.run([cli, "study", str(study_file), "--out", str(out)], check=True, capture_output=True)
    table = np.load(out / "variants.npy")
    assert list(table.dtype.names) == [k for k in result.variants if k != "reason"]
    for name in table.dtype.names:
        assert same_bits(table[name], result.variants[name]), name
    summary = json.loads((out / "summary.json").read_text())
    for s in (summary, result.summary):
        s.pop("seconds")
    assert summary == result.summary
    assert (out / "best.toml").read_text() == result.best.to_toml()
    # the CSV's reasons are the package's
    lines = (out / "variants.csv").read_text().splitlines()
    assert len(lines) == 61 and lines[0].endswith(",feasible,reason")
    for line, reason in zip(lines[1:], result.variants["reason"]):
        assert line.endswith(",") == (reason is None), (line, reason)


def test_rows_are_the_models_and_the_best_is_the_least_feasible(result):
    v = result.variants
    assert len(result) == 60 and v["index"].tolist() == list(range(60))
    feasible = v["feasible"] == 1.0
    assert np.array_equal(feasible, v["deflection"] <= 2.4e-4)
    assert 0 < feasible.sum() < 60
    best = result.best
    k = int(np.argmin(np.where(feasible, v["tp"], np.inf)))
    assert result.summary["best"]["index"] == k
    # the best design is a valid isolator with the row's values, and its T_P is the row's
    stiffness = [v[f"limbs.stiffness[{e}]"][k] for e in range(1, 7)]
    assert best.config["limbs"]["stiffness"] == stiffness
    f = np.geomspace(5.0, 200.0, 50)
    f = f[(f >= 5.0) & (f <= 60.0)]
    tp = np.mean(best.sweep(f, force=[0, 0, 1, 0, 0.3, 0]).transmissibility_db)
    assert abs(tp - v["tp"][k]) < 1e-9
    # statistics as numpy computes them
    s = result.summary["metrics"]["tp"]
    assert s["count"] == 60
    assert abs(s["mean"] - np.mean(v["tp"])) < 1e-12 * abs(s["mean"])
    assert abs(s["p95"] - np.percentile(v["tp"], 95)) < 1e-12 * abs(s["p95"])
    assert abs(s["sd"] - np.std(v["tp"], ddof=1)) < 1e-9 * s["sd"]


def test_threads_and_a_dask_cluster_give_the_same_bits(study_file, result):
    study = isolator.Study.from_file(study_file)
    every = study.run()
    for name, col in result.variants.items():
        if name != "reason":
            assert same_bits(col, every.variants[name]), name
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with distributed.Client(c) as client:
            remote = study.run(client=client)
    for name, col in result.variants.items():
        if name == "reason":
            assert col == remote.variants[name]
        else:
            assert same_bits(col, remote.variants[name]), name


@pytest.mark.parametrize(
    "change, words",
    [
        (("limbs.stiffness", "limbs.stifness"), ["vary[0].path", "nearest", "limbs.stiffness"]),
        (("max = 2.4e-4", "max = 2.4e-4\nmin = 1.0"), ["constraint[0].min", "above max"]),
        (('band = [5.0, 60.0]', 'band = [500.0, 600.0]'), ["metric[0].band", "holds no frequency"]),
        (('method = "monte-carlo"', 'method = "annealing"'), ["run.method", "annealing"]),
    ],
)
def test_bad_studies_are_value_errors_naming_the_key(change, words):
    with pytest.raises(ValueError) as e:
        isolator.Study.from_toml(STUDY.replace(*change, 1))
    for w in words:
        assert w in str(e.value), str(e.value)


def test_studies_and_results_pickle(study_file, result):
    study = isolator.Study.from_file(study_file)
    again = pickle.loads(pickle.dumps(study))
    assert len(again) == 60 and repr(again) == repr(study)
    r = pickle.loads(pickle.dumps(result))
    assert r.summary == result.summary and same_bits(r.variants["tp"], result.variants["tp"])
    assert r.best == result.best


OPTIMISE = STUDY.replace('method = "monte-carlo"\nsamples = 60\nseed = 3', 'method = "optimise"\nbudget = 400\nseed = 3').replace(
    '[[vary]]\npath = "limbs.damping[0]"\nrelative_sd = 0.1\n', ""
)


def test_the_optimiser_from_python_is_the_commands(cli, tmp_path):
    p = tmp_path / "optimise.toml"
    p.write_text(OPTIMISE)
    out = tmp_path / "out"
    subprocess.run([cli, "study", str(p), "--out", str(out)], check=True, capture_output=True)
    table = np.load(out / "variants.npy")
    study = isolator.Study.from_file(p)
    here = study.run(threads=1)
    for name in table.dtype.names:
        assert same_bits(table[name], here.variants[name]), name
    summary = json.loads((out / "summary.json").read_text())
    for s in (summary, here.summary):
        s.pop("seconds")
    assert summary == here.summary
    assert summary["method"] == "optimise" and summary["evaluations"] == len(table) <= 400
    assert (out / "best.toml").read_text() == here.best.to_toml()
    assert (out / "convergence.svg").is_file() and (out / "best.svg").is_file()
    # the best feasible objective never gets worse along the search
    best = [f for _, f in summary["history"] if f is not None]
    assert all(b <= a for a, b in zip(best, best[1:]))
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with distributed.Client(c) as client:
            remote = study.run(client=client)
    for name in table.dtype.names:
        assert same_bits(table[name], remote.variants[name]), name


ISSUE_OPTIMISE = """
isolator = "paper-n-per-mm"
force = [0, 0, 1, 0, 0.3, 0]
frequencies = { from = 5.0, to = 200.0, points = 120, log = true }
[[vary]]
path = "limbs.stiffness"
low = [9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5]
high = [9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6]
[[metric]]
name = "tp"
kind = "transmissibility-db"
band = [5.0, 60.0]
[[metric]]
name = "deflection"
kind = "static-deflection"
[[constraint]]
metric = "deflection"
max = 2.4e-4
[run]
method = "optimise"
minimise = "tp"
budget = 3000
seed = 1
"""


def test_the_optimum_holds_in_the_independent_model():
    """The issue's optimisation, checked by the independent numpy model
    (tests/python/reference_model.py): it gives the best design's T_P and
    deflection, puts it several dB below the base design, and scipy's SLSQP
    started there (the deflection limit as its constraint) gains less than
    0.1 dB: a local optimum of the other implementation too."""
    import tomllib

    import reference_model as ref
    from scipy.optimize import minimize

    result = isolator.Study.from_toml(ISSUE_OPTIMISE).run()
    v = result.variants
    k = int(np.argmin(np.where(v["feasible"] == 1.0, v["tp"], np.inf)))
    best = np.array([v[f"limbs.stiffness[{e}]"][k] for e in range(1, 7)])
    model = ref.Isolator(tomllib.loads(isolator.Isolator.preset("paper-n-per-mm").to_toml()))
    base = model.k.copy()
    f = np.geomspace(5.0, 200.0, 120)
    band = f[(f >= 5.0) & (f <= 60.0)]
    force = np.array([0, 0, 1, 0, 0.3, 0], complex)
    weight = np.array([0, 0, model.mass * 9.80665, 0, 0, 0])

    def tp(stiffness):
        model.k = np.asarray(stiffness, float)
        return float(np.mean([10 * np.log10(model.solve(x, force)["transmissibility"]) for x in band]))

    def deflection(stiffness):
        K = model.JS.T @ np.diag(stiffness) @ model.JS
        return float(np.linalg.norm(np.linalg.solve(K, weight)[:3]))

    assert abs(tp(best) - v["tp"][k]) < 1e-9
    assert abs(deflection(best) - v["deflection"][k]) < 1e-9 * v["deflection"][k]
    assert tp(base) - tp(best) > 4.0, (tp(base), tp(best))
    low = np.array([9e5, 4.5e5, 4.5e5, 3e5, 3e5, 3e5])
    high = np.array([9e6, 4.5e6, 4.5e6, 3e6, 3e6, 3e6])
    at = lambda x: low + np.clip(x, 0, 1) * (high - low)  # noqa: E731
    r = minimize(
        lambda x: tp(at(x)),
        (best - low) / (high - low),
        method="SLSQP",
        bounds=[(0.0, 1.0)] * 6,
        constraints=[{"type": "ineq", "fun": lambda x: 2.4 - 1e4 * deflection(at(x))}],
        options={"maxiter": 30},
    )
    assert deflection(at(r.x)) <= 2.4e-4 * (1 + 1e-6)
    assert v["tp"][k] - r.fun < 0.1, (v["tp"][k], r.fun, r.message)


def test_ctrl_c_stops_a_long_study():
    """KeyboardInterrupt reaches a study running in the main thread within
    a chunk's time (the rows run detached, Python's signals checked between
    chunks)."""
    import _thread
    import threading
    import time

    study = isolator.Study.from_toml(STUDY.replace("samples = 60", "samples = 2000000"))
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    started = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            study.run()
    finally:
        timer.cancel()
    assert time.perf_counter() - started < 30
