"""Bad scenario files: one clear line naming the file, the field and the problem; nothing started.

Each case takes the shipped MMS1 scenario, breaks one thing, and expects ``nodes.errors.ConfigError``
with the given text (``<file>: <field>: <value>: <problem>``). The command-line cases run ``navloop run`` in a subprocess.
"""

from __future__ import annotations

import copy
import datetime
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from nodes.errors import ConfigError
from nodes.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
GOOD = ROOT / "scenarios" / "phase2b_30km_mms1.yaml"


def _set(path: str, value) -> Callable[[dict], None]:
    """A mutation setting a dotted path (list items by index) to ``value``; ``...`` deletes it."""

    def mutate(m: dict) -> None:
        *parents, last = path.split(".")
        node = m
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        if value is ...:
            del node[last]
        elif isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value

    return mutate


def _extra_spacecraft(name: str, count: int = 1) -> Callable[[dict], None]:
    def mutate(m: dict) -> None:
        for _ in range(count):
            m["spacecraft"].append({**copy.deepcopy(m["spacecraft"][0]), "name": name})

    return mutate


CASES = {  # id -> (mutation, expected text after "<file>: ")
    "missing epoch": (_set("epoch", ...), "epoch: missing (required)"),
    "missing initial state": (
        _set("spacecraft.0.initial", ...),
        "spacecraft[mms1].initial: missing (required)",
    ),
    "missing burn thrust": (
        _set("spacecraft.0.burns.1.thrust_n", ...),
        "spacecraft[mms1].burns[1].thrust_n: missing (required)",
    ),
    "duration with a unit": (
        _set("duration_s", "6 days"),
        "duration_s: '6 days': expected a finite number (a plain number, in the unit the name gives: 's')",
    ),
    "burn start with a unit": (
        _set("spacecraft.0.burns.0.start_s", "57 h"),
        "spacecraft[mms1].burns[0].start_s: '57 h': expected a finite number",
    ),
    "mass with a unit": (
        _set("spacecraft.0.properties.mass_kg", "1140 kg"),
        "spacecraft[mms1].properties.mass_kg: '1140 kg': expected a finite number",
    ),
    "semi-major axis in Earth radii": (
        _set("spacecraft.0.initial.keplerian.a_m", 13.1),
        "spacecraft[mms1].initial.keplerian: a_m=13.1, e=0.9083969465648856: need an ellipse with perigee "
        "above the Earth (a_m in metres)",
    ),
    "unknown spacecraft mms7": (
        _set("spacecraft.0.name", "mms7"),
        "spacecraft[0].name: 'mms7': unknown spacecraft, expected one of ('mms1', 'mms2', 'mms3', 'mms4')",
    ),
    "spacecraft twice": (
        _extra_spacecraft("mms1"),
        "spacecraft: ['mms1', 'mms1']: each spacecraft may appear once",
    ),
    "five spacecraft": (_extra_spacecraft("mms2", 4), "spacecraft: 5 entries: need 1 to 4"),
    "negative duration": (_set("duration_s", -518400), "duration_s: -518400.0: must be > 0"),
    "negative burn duration": (
        _set("spacecraft.0.burns.0.duration_s", -129.0),
        "spacecraft[mms1].burns[0].duration_s: -129.0: must be > 0",
    ),
    "burn after the end": (
        _set("spacecraft.0.burns.1.start_s", 600000.0),
        "spacecraft[mms1].burns[1].start_s: 600000.0: outside the run [0, 518400.0]",
    ),
    "overlapping burns": (
        _set("spacecraft.0.burns.1.start_s", 206200.0),
        "spacecraft[mms1].burns: burns starting at 206130.0 s and 206200.0 s overlap",
    ),
    "unknown top-level field": (
        _set("durations_s", 1.0),
        "durations_s: 1.0: unknown field (known: accelerometer, description,",
    ),
    "unknown receiver field": (
        _set("receiver", {"power_limit": 15.0}),
        "receiver.power_limit: 15.0: unknown field (known: acquisition_delay_s,",
    ),
    "unknown clock case": (
        _set("uso_clock", {"case": "h2*100"}),
        "uso_clock.case: 'h2*100': must be one of",
    ),
    "unknown property": (
        _set("spacecraft.0.properties", {"mass": 1140.0}),
        "spacecraft[mms1].properties.mass: 1140.0: unknown field (known: cd, cr,",
    ),
    "unknown burn frame": (
        _set("spacecraft.0.burns.0.frame", "lvlh"),
        "spacecraft[mms1].burns[0].frame: 'lvlh': must be one of ('inertial', 'vnb')",
    ),
    "two initial states": (
        _set("spacecraft.0.initial.cartesian", {"r_m": [7e6, 0, 0], "v_m_per_s": [0, 7e3, 0]}),
        "spacecraft[mms1].initial: give exactly one of 'keplerian' or 'cartesian'",
    ),
    "truth step that misses the GN&C marks": (
        _set("truth.output_step_s", 3),
        "truth.output_step_s: 3.0: must be one of (1.0, 2.0, 5.0, 10.0)",
    ),
    "unquoted epoch": (
        _set("epoch", datetime.datetime(2017, 5, 15)),
        "epoch: datetime.datetime(2017, 5, 15, 0, 0): expected text",
    ),
}


@pytest.mark.parametrize("mutate, expected", CASES.values(), ids=CASES.keys())
def test_bad_field_gives_one_clear_error(tmp_path: Path, mutate, expected: str) -> None:
    mapping = yaml.safe_load(GOOD.read_text())
    mutate(mapping)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.dump(mapping, sort_keys=False))
    with pytest.raises(ConfigError) as err:
        load_scenario(bad)
    message = str(err.value)
    assert message.startswith(f"{bad}: {expected.split(': ')[0]}")
    assert expected in message
    assert "\n" not in message


@pytest.mark.parametrize(
    "text, expected",
    [
        (
            "name: x\nspacecraft: [\n  - name: mms1\n",
            "malformed YAML: line 3, column 3: expected the node content",
        ),
        ("name: x\n\tepoch: 1\n", "malformed YAML: line 2, column 1: found character '\\t'"),
        ("", "expected a mapping of scenario fields at the top level"),
        ("- mms1\n- mms2\n", "expected a mapping of scenario fields at the top level"),
    ],
    ids=["unclosed list", "tab indent", "empty", "a list"],
)
def test_malformed_yaml_gives_one_clear_error(tmp_path: Path, text: str, expected: str) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError, match="^" + re.escape(f"{bad}: {expected}")):
        load_scenario(bad)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(
        ConfigError, match=re.escape(f"{tmp_path / 'nope.yaml'}: cannot read: No such file or directory")
    ):
        load_scenario(tmp_path / "nope.yaml")


def _navloop_run(argv_prefix: list[str], tmp_path: Path) -> tuple[subprocess.CompletedProcess, Path, Path]:
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.read_text().replace("duration_s: 518400.0", 'duration_s: "6 days"'))
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, *argv_prefix, "run", str(bad), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    return proc, bad, out


def _assert_rejected(proc: subprocess.CompletedProcess, bad: Path, out: Path) -> None:
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [
        f"navloop run: {bad}: duration_s: '6 days': expected a finite number (a plain number, in the unit "
        "the name gives: 's')"
    ]
    assert proc.stdout == ""  # no "N processes -> DIR" line: nothing was started
    assert not out.exists()


@pytest.mark.parametrize(
    "launcher",
    [["-m", "nodes.cli"], ["-c", "import sys; from nodes.cli import main; sys.exit(main())"]],
    ids=["python -m nodes.cli", "nodes.cli.main (the navloop script)"],
)
def test_navloop_run_rejects_a_bad_file_before_starting_anything(tmp_path: Path, launcher: list[str]) -> None:
    _assert_rejected(*_navloop_run(launcher, tmp_path))


def test_a_scenario_wide_section_error_names_the_section_as_written(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.read_text().replace("case: baseline  # seed Table 5", "case: h2*100  # seed Table 5"))
    with pytest.raises(ConfigError, match=re.escape(f"{bad}: uso_clock.case: ")):
        load_scenario(bad)
