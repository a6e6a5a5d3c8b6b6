"""Bad scenario files: one clear line naming the file, the field and the problem; nothing started.

Each case takes the shipped MMS1 scenario, breaks one thing, and expects ``nodes.errors.ConfigError``
with the given text (``<file>: <field>: <value>: <problem>``). The command-line cases run ``navloop run`` in a subprocess.
"""

from __future__ import annotations

import copy
import datetime
import os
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


def _all(*mutations: Callable[[dict], None]) -> Callable[[dict], None]:
    def mutate(m: dict) -> None:
        for one in mutations:
            one(m)

    return mutate


def _cartesian(r: list[float], v: list[float]) -> Callable[[dict], None]:
    return _set("spacecraft.0.initial", {"cartesian": {"r_m": r, "v_m_per_s": v}})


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
        "spacecraft[mms1].burns[1].start_s: 600000.0: outside the run [0, 550800.0]",
    ),
    "overlapping burns": (
        _set("spacecraft.0.burns.1.start_s", 240760.0),
        "spacecraft[mms1].burns: burns starting at 240690.0 s and 240760.0 s overlap",
    ),
    "unknown top-level field": (
        _set("durations_s", 1.0),
        "durations_s: 1.0: unknown field (known: accelerometer, analysis, description,",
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
    # limits from the physics and the bag format (scenarios/README.md, "Limits")
    "negative seed": (_set("seed", -1), "seed: -1: must be a whole number in 0..9223372036854775807"),
    "seed of 2^63": (
        _set("seed", 2**63),
        "seed: 9223372036854775808: must be a whole number in 0..9223372036854775807",
    ),
    "400-digit duration": (
        _set("duration_s", 10**399),
        "duration_s: '<400-digit number>': expected a finite number",
    ),
    "duration of 1e12 s": (
        _set("duration_s", 1e12),
        "duration_s: 1000000000000.0: must be > 0 and <= 31622400 (366 days)",
    ),
    "epoch after 2038-01-19": (
        _set("epoch", "2040-01-01T00:00:00"),
        "epoch: '2040-01-01T00:00:00': must be before 2038-01-19T03:14:07 (int32 ROS stamps)",
    ),
    "run ending after 2038-01-19": (
        _set("epoch", "2038-01-15T00:00:00"),
        "duration_s: 550800.0: the run would end after 2038-01-19T03:14:07 (GPS)",
    ),
    "epoch before 1972": (
        _set("epoch", "1971-12-31T00:00:00"),
        "epoch: '1971-12-31T00:00:00': must be 1972-01-01T00:00:00 or later",
    ),
    "Cartesian start inside the Earth": (
        _cartesian([6.0e6, 0.0, 0.0], [0.0, 8.0e3, 0.0]),
        "spacecraft[mms1].initial.cartesian: |r_m| = 6e+06 m, |v_m_per_s| = 8000 m/s: perigee radius",
    ),
    "Cartesian start at the origin": (
        _cartesian([0.0, 0.0, 0.0], [0.0, 8.0e3, 0.0]),
        "spacecraft[mms1].initial.cartesian: |r_m| = 0 m, |v_m_per_s| = 8000 m/s: perigee radius 0 m",
    ),
    "Cartesian start NaN": (
        _cartesian([float("nan"), 0.0, 0.0], [0.0, 8.0e3, 0.0]),
        "spacecraft[mms1].initial.cartesian.r_m[0]: nan: expected a finite number",
    ),
    "Cartesian start hyperbolic": (
        _cartesian([7.0e6, 0.0, 0.0], [0.0, 12.0e3, 0.0]),
        "spacecraft[mms1].initial.cartesian: |r_m| = 7e+06 m, |v_m_per_s| = 12000 m/s: not a closed orbit",
    ),
    "1 MN burn with Isp 1 s": (
        _all(_set("spacecraft.0.burns.0.thrust_n", 1e6), _set("spacecraft.0.burns.0.isp_s", 1.0)),
        "spacecraft[mms1].burns: burn M1 at 240690.0 s (1000000.0 N, isp_s 1.0): the burns so far use "
        "1.315e+07 kg of propellant, the spacecraft's whole mass_kg 1140.0",
    ),
    "USO bias of 1e9 s": (
        _set("uso_clock.bias0_s", 1e9),
        "uso_clock.bias0_s: 1000000000.0: must be within +-1.0 s",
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


def _anchor_bomb() -> str:
    """Nine levels of nine aliases: 9**9 values once expanded, from a 1-kB file."""
    lines = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]" for k in range(1, 9)]
    return "\n".join(lines) + f"\ndescription: [{', '.join(['*l8'] * 9)}]\n"


FILES = {  # id -> (file content, bytes or text, expected after "<file>: ")
    "Latin-1": (b"name: x\ndescription: caf\xe9\n", "byte 24: 0xe9: not UTF-8 text (save the file as UTF-8)"),
    "binary": (b"name: x\n\x00\x01\x02", "byte 8: 0x00: a binary file, not YAML text"),
    "non-string key": ("name: x\n1: one\n", "malformed YAML: line 2, column 1: key 1 is not text"),
    "unhashable key": (
        "name: x\n? [a, b]\n: c\n",
        "malformed YAML: line 2, column 3: a list as a key (field names are text)",
    ),
    "20 000-deep nesting": (
        "a: " + "[" * 20000 + "]" * 20000 + "\n",
        "malformed YAML: line 1, column 67: nested deeper than 64",
    ),
    "50 MB description": (
        "name: x\ndescription: " + "x" * 50_000_000 + "\n",
        "50000022 bytes: larger than 1048576 (not a configuration file?)",
    ),
    "billion-laughs anchors": (
        _anchor_bomb(),
        "malformed YAML: line 1, column 1: expands to more than 100000 values through its aliases",
    ),
}


@pytest.mark.parametrize("content, expected", FILES.values(), ids=FILES.keys())
def test_a_file_that_is_not_a_scenario_gives_one_clear_error(tmp_path: Path, content, expected: str) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(ConfigError) as err:
        load_scenario(bad)
    assert str(err.value).startswith(f"{bad}: {expected}")


def test_a_fifo_a_device_or_a_directory_is_refused_without_reading_it(tmp_path: Path) -> None:
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)  # reading it would block forever: nobody writes
    for path in (fifo, Path("/dev/zero"), tmp_path):
        with pytest.raises(
            ConfigError,
            match="^" + re.escape(f"{path}: ") + "(not a regular file|cannot read: Is a directory)$",
        ):
            load_scenario(path)


def test_a_burn_past_the_end_is_flown_in_part_with_a_warning(tmp_path: Path) -> None:
    mapping = yaml.safe_load(GOOD.read_text())
    end = mapping["duration_s"]
    mapping["spacecraft"][0]["burns"][1]["start_s"] = end - 29.0
    path = tmp_path / "late_burn.yaml"
    path.write_text(yaml.dump(mapping, sort_keys=False))
    assert load_scenario(path).warnings == (
        f"{path}: spacecraft[mms1].burns: burn M2 ends at {end + 100.0} s, after the run's end ({end} s): "
        "only its first 29 s are flown",
    )
    assert load_scenario(GOOD).warnings == ()


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(
        ConfigError, match=re.escape(f"{tmp_path / 'nope.yaml'}: cannot read: No such file or directory")
    ):
        load_scenario(tmp_path / "nope.yaml")


def _navloop_run(argv_prefix: list[str], tmp_path: Path) -> tuple[subprocess.CompletedProcess, Path, Path]:
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.read_text().replace("duration_s: 550800.0", 'duration_s: "6 days"'))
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
