"""`navloop lincov` end to end on a small scenario, and scenario validation messages."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from nodes.cli import main

SMALL = """
name: small
epoch_utc: "2014-10-25T12:00:00"
orbit: {perigee_altitude_km: 1275.6, apogee_radius_re: 12.0, inclination_deg: 28.5, raan_deg: 21.0}
spacecraft: [mms1, mms2]
maneuver: {apogee: 1, delta_v_mps: 2.5}
planning_lead_h: 2
predictions_h: [2]
dynamics: {gravity: {degree: 4}, gravity_error: {degree: 8}}
tracking: {dsn_contacts_per_rev: [4]}
cases:
  - {name: dsn, arc_h: 8, sn: false}
  - {name: both, arc_h: 8}
  - {name: bias, arc_h: 8, solve_for: [MEASBI-GDSA, MEASBI-WHSK]}
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scen.yaml"
    p.write_text(text)
    return p


def test_small_scenario_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["lincov", str(_write(tmp_path, SMALL)), "--out", str(out)]) == 0
    data = json.loads((out / "lincov.json").read_text())
    md = (out / "lincov.md").read_text()
    assert "Performance vs requirements" in md and "Relative errors" in md
    assert (out / "schedule.png").stat().st_size > 1000
    assert (out / "history_both.png").exists() and (out / "relative_both.png").exists()
    cases = {c["name"]: c for c in data["cases"]}
    dsn, both = cases["dsn"]["figures"], cases["both"]["figures"]
    # adding SN tracking to the same DSN contacts can only improve the solution
    assert both["avg_maneuver_planning_vel_mps"] < dsn["avg_maneuver_planning_vel_mps"]
    assert both["relative_pos_at_planning_m"] < dsn["relative_pos_at_planning_m"]
    sc = cases["both"]["spacecraft"][0]
    assert {c["kind"] for c in sc["contacts"]} == {"dsn", "sn"}
    assert sc["contributors_at_planning"]["position_m"][0][0] == "NOISE"
    # solved-for biases are no longer consider parameters
    names = [n for n, _ in cases["bias"]["spacecraft"][0]["contributors_at_planning"]["position_m"]]
    assert "MEASBI-GDSA" not in names and "MEASBI-WHSK" not in names


@pytest.mark.parametrize(
    ("old", "new", "expect"),
    [
        ("apogee_radius_re: 12.0", "apogee_radius_re: 0.5", "orbit.apogee_radius_re: 0.5: must be > 1"),
        ("arc_h: 8, sn: false", "arc_h: 80, sn: false", ": cases: 80: the longest arc"),
        (
            "sn: false}",
            "sn: false, dsn_types: [range, phase]}",
            "cases[0].dsn_types: 'phase': entries must be",
        ),
        ("tracking: {", "colour: red\ntracking: {", "colour: 'red': unknown field"),
        ('epoch_utc: "2014-10-25T12:00:00"', 'epoch_utc: "yesterday"', "epoch_utc: 'yesterday': not an ISO"),
        ("- {name: both, arc_h: 8}", "- {name: dsn, arc_h: 8}", "case names must be unique"),
        ("gravity: {degree: 4}", "gravity: {degree: 31}", "dynamics.gravity.degree: 31: must be in 0..30"),
        (
            "gravity: {degree: 4}",
            "gravity: {degree: 4}, drag: {model: jacchia}",
            "dynamics.drag.model: 'jacchia'",
        ),
        ("gravity: {degree: 4}", "gravity: {degree: 4}, srp: {cr: -1}", "dynamics.srp.cr: -1.0: must be > 0"),
        ("tracking: {", "weights: {dsn: {range_m: 0}}\ntracking: {", "weights.dsn.range_m: 0.0: must be > 0"),
        (
            "tracking: {",
            "weights: {GWMK: {range_m: 1}}\ntracking: {",
            "weights.GWMK: {'range_m': 1}: unknown",
        ),
        ("tracking: {", "noise: {sn: {doppler: 1}}\ntracking: {", "noise.sn.doppler: 1: unknown field"),
        ("tracking: {", "weights: optimal\ntracking: {", "weights: 'optimal': expected a mapping"),
        (
            "tracking: {",
            "consider: {IONOS: false}\ntracking: {",
            "consider.IONOS: False: not an error source",
        ),
        (
            "tracking: {",
            "consider: {IONO: -2}\ntracking: {",
            "consider.IONO: -2: expected true, false or a factor",
        ),
        ("tracking: {", "consider: {ION-DS99: 2}\ntracking: {", "consider.ION-DS99: 2: no such station"),
        ("tracking: {", "apriori_pos_m: 1.0e6x\ntracking: {", "apriori_pos_m: '1.0e6x': expected a finite number"),
        (
            "gravity: {degree: 4}",
            "gravity: {degree: 4}, srp: off",
            "cases[3].solve_for: 'SOLRAD': entries must be",
        ),
        (
            "tracking: {",
            "variants: [{name: v, set: {orbit.raan_deg: big}}]\ntracking: {",
            "variants[0].set: orbit.raan_deg: 'big': expected a finite number",
        ),
        (
            "tracking: {",
            "variants: [{name: v, set: {orbit.raan_deg: 1}, cases: [zz]}]\ntracking: {",
            "variants[0].cases: 'zz': entries must be among",
        ),
    ],
)
def test_bad_scenarios_name_file_field_and_value(
    tmp_path: Path, capsys, old: str, new: str, expect: str
) -> None:
    assert old in SMALL
    # a fourth case solving for C_R: valid until the dynamics has no SRP
    text = SMALL.replace(old, new) + "  - {name: cr, arc_h: 8, solve_for: [SOLRAD]}\n"
    path = _write(tmp_path, text)
    assert main(["lincov", str(path), "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{path}: " in err and expect in err, err


def test_numbers_in_exponent_form_and_switches(tmp_path: Path) -> None:
    """1.0e6 is a number; switching every consider term off and weighting with the noise leaves the
    noise-only covariance, which a factor on one group's 3-sigma does not touch."""
    text = SMALL.replace("tracking: {", "apriori_pos_m: 1.0e6\napriori_vel_mps: 1e+3\ntracking: {")
    text += """  - {name: bare, arc_h: 8, consider: none, weights: noise}
  - {name: no-bias, arc_h: 8, consider: {MEASBI: false}}
  - {name: bias-x2, arc_h: 8, consider: {MEASBI: 2, EPHERTDR: false, IONO: 0.5}}
variants: [{name: raan, label: RAAN + 90 deg, set: {orbit.raan_deg: 111.0}, cases: [both]}]
"""
    out = tmp_path / "out"
    assert main(["lincov", str(_write(tmp_path, text)), "--out", str(out), "--no-plots"]) == 0
    data = json.loads((out / "lincov.json").read_text())
    cases = {c["name"]: c for c in data["cases"]}

    def contributors(name):
        return dict(cases[name]["spacecraft"][0]["contributors_at_planning"]["position_m"])

    assert list(contributors("bare")) == ["NOISE"]
    assert not any(n.startswith("MEASBI-") for n in contributors("no-bias"))
    both, x2 = contributors("both"), contributors("bias-x2")
    assert not any(n.startswith("EPHERTDR-") for n in x2)
    for name, value in x2.items():
        if name.startswith("MEASBI-") and name in both:
            assert abs(value - 2 * both[name]) < 1e-9 * value
    assert x2["NOISE"] == both["NOISE"] and contributors("no-bias")["NOISE"] == both["NOISE"]
    md = (out / "lincov.md").read_text()
    assert "Case bare: weights = noise; consider ALL off" in md
    # the variant reran the one case on the rotated orbit
    (variant,) = data["variants"]
    assert variant["name"] == "raan" and [c["name"] for c in variant["cases"]] == ["both"]
    moved = variant["cases"][0]["figures"]["avg_maneuver_planning_vel_mps"]
    assert moved != cases["both"]["figures"]["avg_maneuver_planning_vel_mps"]
    assert "| raan: RAAN + 90 deg | both |" in md


def test_explicit_schedule(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rules"
    assert main(["lincov", str(_write(tmp_path, SMALL)), "--out", str(out), "--no-plots"]) == 0
    rules = json.loads((out / "lincov.json").read_text())["cases"][1]["spacecraft"]
    picked = [(s["name"], c) for s in rules for c in s["contacts"][:2]]
    lines = "".join(
        f"  - {{spacecraft: {n}, tracker: {c['tracker']}, start_h: {c['start_h']:.6f}}}\n" for n, c in picked
    )
    text = SMALL + "schedule:\n" + lines
    out2 = tmp_path / "explicit"
    assert main(["lincov", str(_write(tmp_path, text)), "--out", str(out2), "--no-plots"]) == 0
    got = json.loads((out2 / "lincov.json").read_text())["cases"][1]["spacecraft"]
    for s in got:
        want = [(c["tracker"], round(c["start_h"], 4)) for n, c in picked if n == s["name"]]
        assert [(c["tracker"], round(c["start_h"], 4)) for c in s["contacts"]] == want
        assert s["figures"]["measurements"] == 2 * 121 * len(s["contacts"])  # range + rate, 20 min at 10 s
    # a contact the tracker cannot see is refused with the entry named
    bad = SMALL + "schedule:\n  - {spacecraft: mms1, tracker: GDSA, start_h: 0.0, duration_min: 600}\n"
    assert main(["lincov", str(_write(tmp_path, bad)), "--out", str(out2), "--no-plots"]) == 2
    assert "schedule[0]: " in capsys.readouterr().err


@pytest.mark.parametrize("name", ["first_perigee_raise", "final_perigee_raise"])
def test_shipped_scenarios_validate_and_their_notes_cite_real_cases(name: str) -> None:
    import re

    from nodes.ground import scenario

    scen = scenario.load(Path(__file__).parents[2] / "scenarios" / "lincov" / f"{name}.yaml")
    cases = {c.name for c in scen.cases}
    assert scen.dynamics.gravity_degree == 30 and scen.dynamics.error_model == "jgm3"  # Table A-1 defaults
    assert scen.orbit.elements == "mean"  # the seed gives the orbits by size and period
    assert scen.variants and all(set(v.cases) <= cases for v in scen.variants)
    for entry in scen.seed_comparison.values():
        for cited in re.findall(r"\bS\d+-\d+h[-\w]*", entry.get("note", "")):
            assert cited in cases, cited
