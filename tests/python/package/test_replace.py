"""Making isolators: presets, files, TOML text, replace(); every bad input
a ValueError naming the field and the reason, nothing changed in place."""

from __future__ import annotations

import math

import numpy as np
import pytest

import isolator


def test_presets_are_the_shipped_files(presets_dir):
    names = isolator.presets()
    assert "paper" in names and "paper-n-per-mm" in names
    for name in names:
        iso = isolator.Isolator.preset(name)
        assert iso.to_toml() == (presets_dir / f"{name}.toml").read_text()
        assert iso == isolator.Isolator.from_file(presets_dir / f"{name}.toml")


def test_config_is_the_toml_as_a_dict(paper):
    c = paper.config
    assert c["limbs"]["stiffness"] == [3000.0, 1500.0, 1500.0, 1000.0, 1000.0, 1000.0]
    assert c["foundation"]["kind"] == "clamped-plate" and c["foundation"]["modes"] == 30
    c["limbs"]["stiffness"][0] = -1.0  # a copy: the isolator does not change
    assert paper.config["limbs"]["stiffness"][0] == 3000.0


def test_replace_changes_what_it_names_and_nothing_else(paper):
    before = paper.to_toml()
    k = np.array([6e3, 3e3, 3e3, 2e3, 2e3, 2e3])
    iso = paper.replace({"limbs.stiffness": k, "limbs.damping[2]": 300.0, "foundation.loss_factor": 0.05})
    assert paper.to_toml() == before
    c, p = iso.config, paper.config
    assert c["limbs"]["stiffness"] == k.tolist()
    assert c["limbs"]["damping"] == [450.0, 225.0, 300.0, 150.0, 150.0, 150.0]
    assert c["foundation"]["loss_factor"] == 0.05
    for table in ("source", "joints"):
        assert c[table] == p[table]
    # comments survive
    assert iso.to_toml().count("#") == before.count("#")
    # and the physics moved: stiffer limbs change the case
    assert iso.case(10.0).power_out != paper.case(10.0).power_out
    assert iso != paper and iso.replace({}) == iso
    # None removes a key (its default comes back); a dict replaces a table
    assert paper.replace({"excitation.amplitude": None}).config["excitation"] == {"frequency": 120.0}
    rigid = paper.replace({"foundation": {"kind": "rigid"}})
    assert rigid.config["foundation"] == {"kind": "rigid"} and rigid.modes()["plate_modes"] == []


@pytest.mark.parametrize(
    "changes,names,says",
    [
        ({"limbs.stiffness[2]": -1.0}, "limbs.stiffness[2]", "must be > 0"),
        ({"limbs.stiffness": [1.0, 2.0]}, "limbs.stiffness", "expected 6"),
        ({"limbs.stiffness[9]": 1.0}, "limbs.stiffness[9]", "beyond"),
        ({"foundation.loss_factor": math.nan}, "foundation.loss_factor", "finite"),
        ({"foundation.thickness": "thin"}, "foundation.thickness", ""),
        ({"limbs.stifness": [1.0] * 6}, "stifness", "unknown"),
        ({"foundation.kind": "jelly"}, "foundation.kind", "jelly"),
        ({"limbs..stiffness": 1.0}, "limbs..stiffness", "not a dotted path"),
        ({"limbs.stiffness": object()}, "limbs.stiffness", "cannot be written in TOML"),
    ],
)
def test_a_bad_change_names_its_key(paper, changes, names, says):
    with pytest.raises(ValueError) as e:
        paper.replace(changes)
    msg = str(e.value)
    assert names in msg and says in msg, msg


def test_bad_text_and_files_say_where(tmp_path):
    with pytest.raises(ValueError, match=r"TOML text:\d+: source.radius: must be > 0"):
        isolator.Isolator.from_toml(isolator.Isolator.preset().to_toml().replace("radius = 0.135", "radius = -0.135", 1))
    with pytest.raises(ValueError, match="cannot read"):
        isolator.Isolator.from_file(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match='no preset "nope"'):
        isolator.Isolator.preset("nope")


@pytest.mark.parametrize(
    "call,says",
    [
        (lambda i: i.case(0.0), "frequency_hz: must be finite and > 0"),
        (lambda i: i.case(math.inf), "frequency_hz"),
        (lambda i: i.case("120"), "frequency_hz: expected a number"),
        (lambda i: i.case(10.0, [1.0, 2.0]), "force: expected six"),
        (lambda i: i.case(10.0, [1.0, 0, 0, 0, 0, math.nan]), "force[5]: must be finite"),
        (lambda i: i.case(10.0, [1e308, 0, 1e308, 0, 1e308, 0]), "force"),
        (lambda i: i.case(10.0, [0, 0, 0, 0, 0, 0]), "force: all six components are 0"),
        (lambda i: i.sweep([10.0], force=[0j] * 6), "force: all six components are 0"),
        (lambda i: i.sweep([10.0, -1.0]), "frequencies_hz[1]"),
        (lambda i: i.sweep([[1.0, 2.0]]), "1-D"),
        (lambda i: i.sweep(["a"]), "frequencies_hz"),
        (lambda i: i.sweep([10.0], threads=0), "threads"),
        (lambda i: i.sweep([10.0], threads=10**6), "threads: must be ≤"),  # the command's bound, four per core
        (lambda i: i.sweep_variants({"limbs.damping": 1.0}, [10.0]), "list of dicts"),
        (lambda i: i.sweep_variants([{}, {"limbs.damping[0]": -5.0}], [10.0]), "changes[1]: limbs.damping[0]"),
    ],
)
def test_bad_arguments_are_value_errors(paper, call, says):
    with pytest.raises(ValueError) as e:
        call(paper)
    assert says in str(e.value), str(e.value)
