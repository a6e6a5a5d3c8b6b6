"""Sweep files: dotted overrides, seeds, the baseline case, and errors that name the field."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from nodes.config import FieldError
from nodes.errors import ConfigError
from nodes.sweep.spec import Case, case_scenario, load_sweep, seed_list, set_path

SHORT = Path(__file__).parents[1] / "emulator" / "short_mms1.yaml"
SHIPPED = Path(__file__).parents[2] / "scenarios" / "sweeps"

BASE = {
    "name": "tiny",
    "epoch": "2017-05-15T00:00:00",
    "duration_s": 3600.0,
    "uso_clock": {"case": "baseline"},
    "spacecraft": [{"name": "mms1", "burns": [{"start_s": 100.0, "thrust_n": 4.0}]}, {"name": "mms2"}],
}


def test_set_path_walks_mappings_and_lists() -> None:
    s = yaml.safe_load(yaml.safe_dump(BASE))
    set_path(s, "uso_clock.case", "h-2*100")
    set_path(s, "accelerometer.drift_mag_1sigma", 2.25e-6)  # a section the base leaves at its defaults
    set_path(s, "spacecraft.mms1.burns.0.thrust_n", 5.0)
    set_path(s, "spacecraft.1.properties", {"mass_kg": 1000.0})
    set_path(s, "spacecraft.1.properties", {"cd": 2.0})  # a mapping merges into a mapping
    assert s["uso_clock"] == {"case": "h-2*100"}
    assert s["accelerometer"] == {"drift_mag_1sigma": 2.25e-6}
    assert s["spacecraft"][0]["burns"][0] == {"start_s": 100.0, "thrust_n": 5.0}
    assert s["spacecraft"][1]["properties"] == {"mass_kg": 1000.0, "cd": 2.0}
    assert BASE["uso_clock"]["case"] == "baseline"  # case_scenario works on copies
    for bad, problem in [("spacecraft.mms9.burns", "no list entry named 'mms9'"), ("spacecraft.5", "beyond")]:
        with pytest.raises(KeyError, match=problem):
            set_path(s, bad, 1)
    out = case_scenario(BASE, Case("h-2*100", {"uso_clock.case": "h-2*100"}))
    assert out["name"] == "tiny-h-2_100" and out["uso_clock"]["case"] == "h-2*100"


def _valid_base(path: Path, **fields) -> None:
    path.write_text(yaml.safe_dump({**yaml.safe_load(SHORT.read_text()), **fields}))


def test_bad_sweep_files_name_the_field(tmp_path) -> None:
    _valid_base(tmp_path / "base.yaml")
    cases = [
        ({"cases": [{"name": "a"}]}, "base: missing"),
        ({"base": "nope.yaml", "cases": [{"name": "a"}]}, "base: 'nope.yaml': cannot read"),
        ({"base": "base.yaml"}, "cases: missing"),
        (
            {"base": "base.yaml", "cases": [{"name": "a", "set": {"spacecraft.mms7.x": 1}}]},
            r"cases\[0\] \(a\).set",
        ),
        ({"base": "base.yaml", "cases": [{"name": "a*1"}, {"name": "a/1"}]}, "clashes"),
        ({"base": "base.yaml", "seed": -1, "cases": [{"name": "a"}]}, "seed"),
        ({"base": "base.yaml", "case": [], "cases": [{"name": "a"}]}, r"case: \[\]: unknown field"),
        ({"base": "base.yaml", "seeds": 0, "cases": [{"name": "a"}]}, r"seeds: 0: a count must be"),
        ({"base": "base.yaml", "seeds": [1, 1], "cases": [{"name": "a"}]}, r"seeds: \[1, 1\]: seeds repeat"),
        ({"base": "base.yaml", "seeds": [1, -2], "cases": [{"name": "a"}]}, "seeds: .*integers >= 0"),
        ({"base": "base.yaml", "seeds": "5", "cases": [{"name": "a"}]}, "seeds: '5'"),
        ({"base": "base.yaml", "seeds": 3, "seed": 1, "cases": [{"name": "a"}]}, "seed: give 'seeds'"),
        ({"base": "base.yaml", "baseline": "b", "cases": [{"name": "a"}]}, "baseline: 'b': no case"),
        (
            {"base": "base.yaml", "cases": [{"name": "a", "set": {"seed": 3}}]},
            r"cases\[0\] \(a\).set.seed: 3: cases share the sweep's seeds",
        ),
    ]
    for spec, message in cases:
        path = tmp_path / "sweep.yaml"
        path.write_text(yaml.safe_dump(spec))
        with pytest.raises(ConfigError, match=message):
            load_sweep(path)


def test_seeds_and_baseline(tmp_path) -> None:
    _valid_base(tmp_path / "base.yaml", seed=9)
    cases = [{"name": "first"}, {"name": "baseline"}]

    def load(**spec):
        (tmp_path / "s.yaml").write_text(yaml.safe_dump({"base": "base.yaml", "cases": cases, **spec}))
        return load_sweep(tmp_path / "s.yaml")

    assert load().seeds == [9]  # the base scenario's own seed
    assert load(seed=4).seeds == [4]
    assert load(seeds=3).seeds == [1, 2, 3]
    assert load(seeds=[7, 0, 2]).seeds == [7, 0, 2]
    assert load().baseline == "baseline"  # the case of that name, wherever it is
    cases = [{"name": "first"}, {"name": "second"}]
    assert load().baseline == "first" and load(baseline="second").baseline == "second"
    assert seed_list(2, "--seeds") == [1, 2]
    with pytest.raises(FieldError, match="--seeds: -1"):
        seed_list(-1, "--seeds")


def test_a_bad_override_is_reported_when_the_sweep_loads(tmp_path) -> None:
    """Every merged case scenario is validated before anything runs."""
    _valid_base(tmp_path / "base.yaml")
    spec = {"base": "base.yaml", "cases": [{"name": "ok"}, {"name": "bad", "set": {"duration_s": -5}}]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(spec))
    with pytest.raises(ConfigError, match=r"s.yaml: cases\[1\] \(bad\).set: duration_s: -5"):
        load_sweep(tmp_path / "s.yaml")


@pytest.mark.parametrize("path", sorted(SHIPPED.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_sweep_loads_and_each_case_changes_only_what_it_names(path) -> None:
    """Each case scenario parses (load_sweep validates it), the cases differ from one another, and a
    case differs from the base scenario only in the sections its ``set`` names (and its name)."""
    sweep = load_sweep(path)
    merged = [sweep.scenario(c) for c in sweep.cases]
    runs = [{k: v for k, v in m.items() if k != "name"} for m in merged]
    assert all(a != b for i, a in enumerate(runs) for b in runs[i + 1 :]), "two cases run the same scenario"
    for case, scenario in zip(sweep.cases, merged, strict=True):
        changed = {k for k in set(scenario) | set(sweep.base) if scenario.get(k) != sweep.base.get(k)}
        named = {str(dotted).split(".")[0] for dotted in case.overrides}
        assert changed - {"name"} <= named, (case.name, changed)
