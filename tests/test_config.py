"""One configuration machinery (nodes.config): YAML numbers as engineers write them, typed fields, and
the same one-line error ``<file>: <field>: <value>: <problem>`` for every file kind and node parameter."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from nodes.config import FieldError, Fields, check_value, load_mapping, parameters, parse_yaml, require
from nodes.errors import ConfigError, UserError
from nodes.scenario import load_scenario
from nodes.sweep.spec import load_sweep

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests" / "emulator" / "short_mms1.yaml"


def test_yaml_numbers_as_engineers_write_them() -> None:
    text = "a: 1e-14\nb: 1.0e6\nc: 5.184e5\nd: -3E+2\ne: 1.5\nf: '1e3'\ng: 12\nh: 1_000.5\n"
    values = parse_yaml(text, "x.yaml")
    assert values == {
        "a": 1e-14,
        "b": 1.0e6,
        "c": 518400.0,
        "d": -300.0,
        "e": 1.5,
        "f": "1e3",
        "g": 12,
        "h": 1000.5,
    }
    assert all(isinstance(values[k], float) for k in "abcdeh")
    assert yaml.safe_load(text)["b"] == "1.0e6"  # what plain PyYAML makes of it


def test_malformed_yaml_and_repeated_keys_are_one_line() -> None:
    with pytest.raises(ConfigError, match=r"^x.yaml: malformed YAML: line 2, column 1: duplicate key 'a'$"):
        parse_yaml("a: 1\na: 2\n", "x.yaml")
    with pytest.raises(ConfigError, match=r"^x.yaml: malformed YAML: line 2, column 1: expected ',' or ']'"):
        parse_yaml("a: [1, 2\n", "x.yaml")


@pytest.mark.parametrize(
    ("value", "kind", "problem"),
    [
        ("1e3", float, "expected a finite number"),  # text is never a number
        (True, float, "expected a finite number"),
        (float("nan"), float, "expected a finite number"),
        (1.5, int, "expected a whole number"),
        (False, int, "expected a whole number"),
        ("yes", bool, "expected true or false"),
        (3, str, "expected text"),
        ([1.0, 2.0], tuple[float, float, float], "expected a list of 3 numbers"),
        ("x", tuple[float, ...], "expected a list of number"),
        (["a"], list[float], "expected a finite number"),
    ],
)
def test_values_are_checked_against_their_annotation(value, kind, problem: str) -> None:
    with pytest.raises(FieldError, match=problem):
        check_value(value, kind, "f")


def test_values_take_their_annotated_form() -> None:
    assert check_value(3, float, "f") == 3.0 and isinstance(check_value(3, float, "f"), float)
    assert check_value([1, 2, 3], tuple[float, float, float], "f") == (1.0, 2.0, 3.0)
    assert check_value(None, float | None, "f") is None


@dataclasses.dataclass(frozen=True)
class _Params:
    step_s: float = 30.0
    count: int = 3
    mode: str = "a"
    limit_m: float | None = None

    def __post_init__(self) -> None:
        require(self.step_s > 0, "thing.step_s", self.step_s, "> 0")


def test_parameters_name_the_field_relative_to_the_section() -> None:
    assert parameters(_Params, {"step_s": 10, "limit_m": None}) == _Params(10.0, 3, "a", None)
    with pytest.raises(FieldError) as err:
        parameters(_Params, {"step_s": -1.0}, "thing")
    assert (err.value.field, err.value.value, err.value.problem) == ("step_s", -1.0, "must be > 0")
    with pytest.raises(
        FieldError, match=r"^stp_s: 1: unknown field \(known: count, limit_m, mode, step_s\)$"
    ):
        parameters(_Params, {"stp_s": 1})


def test_fields_report_file_field_value_problem(tmp_path: Path) -> None:
    path = tmp_path / "f.yaml"
    path.write_text("outer:\n  inner: [{step_s: -2}, {step_s: '3 s'}]\n")
    top = load_mapping(path, "things")
    first, second = top.sub("outer").each("inner")
    with pytest.raises(ConfigError, match=r": outer.inner\[0\].step_s: -2.0: must be > 0$"):
        first.params(_Params, "thing")
    with pytest.raises(ConfigError) as err:
        second.params(_Params)
    assert (
        str(err.value)
        == f"{path}: outer.inner[1].step_s: '3 s': expected a finite number (a plain number, in the unit the name gives: 's')"
    )
    with pytest.raises(ConfigError, match=r": outer.missing: missing \(required\)$"):
        top.sub("outer").get("missing", float)
    assert isinstance(err.value, UserError)  # exit status 2, one line, from every command


def test_every_file_kind_rejects_text_numbers_the_same_way(tmp_path: Path) -> None:
    scenario = yaml.safe_load(SHORT.read_text()) | {"duration_s": "3600"}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scenario))
    with pytest.raises(ConfigError, match=r"s.yaml: duration_s: '3600': expected a finite number"):
        load_scenario(tmp_path / "s.yaml")
    (tmp_path / "base.yaml").write_text(SHORT.read_text())
    (tmp_path / "w.yaml").write_text("base: base.yaml\nsettle_h: '1'\ncases: [{name: a}]\n")
    with pytest.raises(ConfigError, match=r"w.yaml: settle_h: '1': expected a finite number"):
        load_sweep(tmp_path / "w.yaml")
    (tmp_path / "w.yaml").write_text("base: base.yaml\nsettle_h: 1.0e0\ncases: [{name: a}]\n")
    assert load_sweep(tmp_path / "w.yaml").settle_h == 1.0
    field = Fields(tmp_path / "p.yaml", {"x_m": "5"})
    with pytest.raises(ConfigError, match=r"p.yaml: x_m: '5': expected a finite number"):
        field.number("x_m")


@pytest.mark.ros
@pytest.mark.parametrize(
    ("params", "line"),
    [
        (["-p", "rate:=fast"], "parameter rate: 'fast': expected float"),
        ([], "parameter scenario: missing (required): the path of the scenario YAML"),
    ],
    ids=["wrong type", "missing"],
)
def test_a_bad_node_parameter_is_one_line(params: list[str], line: str) -> None:
    scenario = [] if not params else ["-p", f"scenario:={SHORT}"]
    cmd = [sys.executable, "-m", "nodes.roles.sim_clock", "--ros-args", *scenario, *params]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"sim_clock: /sim_clock: {line}"]
