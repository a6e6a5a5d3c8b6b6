"""A process that runs several seeds of one scenario (a Monte Carlo worker) reuses the truth orbit and the
force models' time tables; the records stay those of a first run in a fresh process, byte for byte."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from msgs_py import contract
from msgs_py.codec import Codec
from nodes.astro import forces
from nodes.launch.batch import run_models
from nodes.roles.truth_world import world
from nodes.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "emulator" / "short_mms1.yaml"


def _encoded(scenario, run) -> dict[str, list[bytes]]:
    codec = Codec(scenario.epoch.ros_stamp(), child_frame_id="mms1")
    return {
        t.name: [t.encode(codec, r) for r in run.records.get(t.name, [])]
        for t in contract.spacecraft_topics()
    }


def _forget() -> None:
    world._orbits.clear()
    forces._tables.clear()


def test_a_later_run_of_a_seed_equals_its_first_run_in_a_fresh_process() -> None:
    scenario = load_scenario(SCENARIO)
    _forget()
    first = _encoded(scenario, run_models(scenario, "mms1", 7))
    orbit = world.truth_orbit(scenario, scenario.spacecraft_named("mms1"))
    other = _encoded(scenario, run_models(scenario, "mms1", 8))
    again = _encoded(scenario, run_models(scenario, "mms1", 7))
    assert world.truth_orbit(scenario, scenario.spacecraft_named("mms1")) is orbit  # reused, not redone
    assert again == first
    assert other[contract.GEONS_STATE.name] != first[contract.GEONS_STATE.name]  # seeds do differ
    assert len(first[contract.GEONS_STATE.name]) > 10


def test_the_orbit_is_propagated_again_when_what_it_depends_on_changes() -> None:
    scenario = load_scenario(SCENARIO)
    harder = load_scenario(SCENARIO, {"spacecraft": [{**scenario.mapping["spacecraft"][0], "burns": [
        {**scenario.mapping["spacecraft"][0]["burns"][0], "thrust_n": 20.0}]}]})  # fmt: skip
    a = world.truth_orbit(scenario, scenario.spacecraft_named("mms1"))
    b = world.truth_orbit(harder, harder.spacecraft_named("mms1"))
    assert a is not b
    t = np.array([3000.0])
    assert np.linalg.norm(a.states(t)[0, 0, 3:] - b.states(t)[0, 0, 3:]) > 0.1  # m/s: the burn changed


def test_shared_time_table_values_are_read_only() -> None:
    model = forces.ForceModel(forces.onboard_default(), load_scenario(SCENARIO).epoch)
    for value in (model.rotation(120.0), model.sun_moon(120.0)):
        with pytest.raises(ValueError):
            value[0] = 0.0
