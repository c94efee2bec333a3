"""Variant studies: each variant is its own isolator's sweep (to the bit
where it shares the foundation only, to round-off where only the limbs'
springs change and the springs' kernel solves it), and the numbers do not
depend on how the work is split (threads, a Dask cluster of worker
processes); the interpreter is released meanwhile."""

from __future__ import annotations

import pickle
import threading
import time

import numpy as np
import pytest

import isolator

FREQS = np.geomspace(2.0, 200.0, 60)


def same_bits(a, b) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


def study(n: int) -> list[dict]:
    rng = np.random.default_rng(7)
    base = np.array([3000.0, 1500.0, 1500.0, 1000.0, 1000.0, 1000.0])
    out = []
    for i in range(n):
        c = {"limbs.stiffness": (base * rng.uniform(0.8, 1.25, 6)).tolist()}
        if i % 3 == 1:
            c["foundation.joint_masses"] = "none"  # the plate shared, its mobility not
        if i % 5 == 2:
            c["foundation.thickness"] = 0.0032  # nothing shared
        out.append(c)
    return out


def test_each_variant_is_its_own_sweep(paper):
    changes = study(12)
    changes[0] = {"limbs.damping[4]": 0, "limbs.stiffness[0]": 2500}  # springs alone, by element
    v = paper.sweep_variants(changes, FREQS)
    assert v.transmissibility.shape == (12, FREQS.size) and len(v) == 12
    for i, c in enumerate(changes):
        s = paper.replace(c).sweep(FREQS)
        springs = all(k.startswith(("limbs.stiffness", "limbs.damping")) for k in c)
        for k in ("power_in", "power_out", "power_dissipated", "transmissibility"):
            if springs:
                # the springs' kernel: round-off of the pivoted solve
                np.testing.assert_allclose(getattr(v, k)[i], getattr(s, k), rtol=1e-10, atol=0, err_msg=f"{i} {k}")
            else:
                assert same_bits(getattr(v, k)[i], getattr(s, k)), (i, k)
    assert v.changes == changes


def test_threads_do_not_change_a_bit(paper):
    changes = study(16)
    one = paper.sweep_variants(changes, FREQS, threads=1)
    four = paper.sweep_variants(changes, FREQS, threads=4)
    every = paper.sweep_variants(changes, FREQS)
    for k in ("power_in", "power_out", "power_dissipated", "transmissibility"):
        assert same_bits(getattr(one, k), getattr(four, k)), k
        assert same_bits(getattr(one, k), getattr(every, k)), k


def test_a_sweep_is_the_same_on_any_number_of_threads(paper):
    """The sweep's points are written in place in chunks of frequencies on
    the pool's threads: every array is the single thread's, to the bit, and
    a failure names the first frequency in the order given."""
    f = np.geomspace(0.5, 200.0, 1001)  # several chunks and a short last one
    one = paper.sweep(f, threads=1)
    for threads in (2, 3, None):
        other = paper.sweep(f, threads=threads)
        for k in ("frequency", "power_in", "power_out", "power_dissipated", "transmissibility", "axial_force",
                  "source_velocity", "joint_velocity", "joint_force", "transmitted", "force_transmissibility",
                  "table"):
            assert same_bits(getattr(one, k), getattr(other, k)), (threads, k)
    # each row of the table is that frequency's own case
    for k in (0, 127, 128, 1000):
        c = paper.case(f[k])
        assert same_bits(one.table[k, 1:3], np.array([c.power_in, c.power_out])), k
        assert same_bits(one.joint_velocity[k], c.joint_velocity), k
    # a force that overflows everywhere: the first frequency is named, whatever the threads
    for threads in (1, None):
        with pytest.raises(ValueError) as e:
            paper.sweep(f[::-1], force=[1e200, 0, 0, 0, 0, 0], threads=threads)
        assert "at 200 Hz the results overflow" in str(e.value), str(e.value)


def test_four_python_threads_give_the_serial_results(paper):
    """Sweeps and studies called from four Python threads at once (each
    call releases the interpreter and runs on the shared pool) equal the
    same calls one after the other."""
    from concurrent.futures import ThreadPoolExecutor

    designs = [paper.replace(c) for c in study(4)]
    serial = [d.sweep(FREQS) for d in designs]
    serial_v = [paper.sweep_variants(study(3 + i), FREQS) for i in range(4)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(lambda d: d.sweep(FREQS), designs))
        together_v = list(pool.map(lambda i: paper.sweep_variants(study(3 + i), FREQS), range(4)))
    for a, b in zip(serial, together):
        for k in ("transmissibility", "joint_force", "axial_force", "table"):
            assert same_bits(getattr(a, k), getattr(b, k)), k
    for a, b in zip(serial_v, together_v):
        assert same_bits(a.power_out, b.power_out) and same_bits(a.transmissibility, b.transmissibility)


def test_a_dask_cluster_of_two_processes_gives_the_same_bits(paper):
    distributed = pytest.importorskip("distributed")
    changes = study(10)
    serial = paper.sweep_variants(changes, FREQS, threads=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(client.nthreads()) == 2
            remote = paper.sweep_variants(changes, FREQS, client=client)
            # and the isolator itself travels to a worker and back
            back = client.submit(lambda iso: iso.case(120.0), paper).result()
    for k in ("power_in", "power_out", "power_dissipated", "transmissibility"):
        assert same_bits(getattr(serial, k), getattr(remote, k)), k
    assert back == paper.case(120.0)


def test_the_interpreter_is_released_during_a_long_study(paper):
    """While a study runs in one thread, another keeps running Python: its
    clock readings fall inside the study's call. Were the interpreter held
    by the extension, none could (the middle 80 % of the call is counted,
    away from the Python around it)."""
    changes = study(200)
    span = {}
    done = threading.Event()

    def work():
        span["start"] = time.perf_counter()
        span["v"] = paper.sweep_variants(changes, np.geomspace(1.0, 200.0, 400), threads=1)
        span["end"] = time.perf_counter()
        done.set()

    t = threading.Thread(target=work)
    readings = []
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        if ticks % 256 == 0:
            readings.append(time.perf_counter())
    t.join()
    assert span["v"].power_in.shape == (200, 400)
    length = span["end"] - span["start"]
    lo, hi = span["start"] + 0.1 * length, span["end"] - 0.1 * length
    inside = sum(lo < r < hi for r in readings)
    assert inside >= 10, (inside, length)


def test_results_pickle(paper):
    iso = paper.replace({"limbs.damping": [100.0] * 6})
    back = pickle.loads(pickle.dumps(iso))
    assert back == iso and back.to_toml() == iso.to_toml() and repr(back) == repr(iso)
    case = iso.case(33.0)
    assert pickle.loads(pickle.dumps(case)) == case
    s = iso.sweep(FREQS)
    s2 = pickle.loads(pickle.dumps(s))
    assert all(same_bits(getattr(s, k), getattr(s2, k)) for k in ("transmissibility", "joint_force", "table"))
    v = iso.sweep_variants(study(3), FREQS)
    v2 = pickle.loads(pickle.dumps(v))
    assert same_bits(v.transmissibility, v2.transmissibility) and v2.changes == v.changes


def test_reprs_say_what_they_hold(paper):
    assert repr(paper).startswith("<Isolator 'paper': clamped plate, 30 modes")
    assert "120 Hz" in repr(paper.case(120.0)) and "dB" in repr(paper.case(120.0))
    assert repr(paper.sweep(FREQS)).startswith("<Sweep of 60 frequencies")
    assert repr(paper.sweep_variants(study(2), FREQS)).startswith("<Variants: 2 variants on 60 frequencies")
