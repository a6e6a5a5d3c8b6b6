"""The node graph of a run (pure): which processes, with which namespace and parameters.

Each process is ``python -m nodes.roles.<role> --ros-args ...``; what each node publishes and subscribes
to comes from the topic contract (``msgs_py.contract``). The launcher knows every publisher and
subscriber, so it tells each node how many subscribers to wait for on each of its topics before it
announces itself: no message can then be published before its readers exist, and the run's start
does not depend on discovery timing.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field

import yaml

from msgs_py.contract import (
    CLOCK,
    RECORDER,
    SIM_CLOCK,
    TOPICS,
    inputs_of,
    node_name,
    outputs_of,
    producer_of,
    progress_topic,
    spacecraft_roles,
    spacecraft_topics,
    topic_name,
)
from nodes.roles import SPACECRAFT_ROLES


@dataclass
class Process:
    module: str  # python -m <module>
    name: str  # full node name
    namespace: str
    params: dict[str, object] = field(default_factory=dict)
    publishes: list[str] = field(default_factory=list)  # full topic names
    subscribes: list[str] = field(default_factory=list)
    watches: list[str] = field(default_factory=list)  # nodes whose progress records it follows
    speaks_for: list[str] = field(default_factory=list)  # nodes whose progress it publishes (replay)

    def argv(self, python: str) -> list[str]:
        args = [python, "-m", self.module, "--ros-args", "-r", f"__ns:={self.namespace}"]
        for key, value in self.params.items():
            args += ["-p", f"{key}:={_param(value)}"]
        return args


def _param(value: object) -> str:
    if isinstance(value, list):  # a string array; [''] for an empty one (ROS cannot type [])
        value = value or [""]
        return "[" + ",".join(f"'{v}'" for v in value) + "]"
    if isinstance(value, str) and not isinstance(yaml.safe_load(value or "''"), str):
        return f"'{value}'"  # ROS reads the value as YAML: a run id of digits only would be an integer
    return str(value)


def spacecraft_nodes(spacecraft: list[str], roles: tuple[str, ...] | None = None) -> list[Process]:
    """One process per spacecraft and role (default: every spacecraft role of the contract)."""
    out = []
    for sc in spacecraft:
        for role in spacecraft_roles() if roles is None else roles:
            subscribes = [topic_name(sc, t) for t in inputs_of(role)]
            out.append(
                Process(
                    SPACECRAFT_ROLES[role].node,
                    node_name(role, sc),
                    f"/{sc}",
                    publishes=[topic_name(sc, t) for t in outputs_of(role)],
                    subscribes=subscribes,
                    watches=sorted({producer_of(t) for t in subscribes}),
                )
            )
    return out


def recorder(spacecraft: list[str], bag_dir: str, producers: list[str], view: dict | None = None) -> Process:
    """The recorder; ``view``: its live-view parameters (``view_interval_s``, ``foxglove``), if any."""
    topics = recorded_topics(spacecraft)
    return Process(
        "nodes.roles.recorder",
        RECORDER,
        "/navloop",
        {"bag": bag_dir, "nodes": producers, "topics": topics, **(view or {})},
        subscribes=[t.partition("=")[0] for t in topics],
        watches=producers,
    )


def wire(processes: list[Process], scenario_path: str, seed: int, run_id: str = "") -> list[Process]:
    """Common parameters, and the subscribers each publisher must see before its node announces itself
    (every node also subscribes to /clock through its sim-time source)."""
    run_id = run_id or uuid.uuid4().hex[:12]  # every record of the run carries it
    readers: dict[str, int] = {}
    for q in processes:
        for topic in {*q.subscribes, *map(progress_topic, q.watches)}:
            readers[topic] = readers.get(topic, 0) + 1
    for p in processes:
        p.params = {"scenario": scenario_path, "seed": seed, "run_id": run_id, **p.params}
        topics = [*p.publishes, *map(progress_topic, [p.name, *p.speaks_for])]
        expect = {t: readers.get(t, 0) + (len(processes) if t == CLOCK.name else 0) for t in topics}
        p.params["expect_subscribers"] = [f"{t}={n}" for t, n in expect.items() if n]
    return processes


def build_graph(
    spacecraft: list[str],
    scenario_path: str,
    seed: int,
    bag_dir: str,
    rate: float = 0.0,
    external: tuple[str, ...] = (),
    view: dict | None = None,
) -> list[Process]:
    """A live run: recorder first, the nodes of every spacecraft, the clock driver last.

    ``external`` roles are left out: the user runs them (their own flight software on the same
    topics). Nobody waits for them, and their outputs are recorded as they arrive."""
    nodes = [p for p in spacecraft_nodes(spacecraft) if p.name.rsplit("/", 1)[1] not in external]
    names = [p.name for p in nodes]
    watched = [*names, RECORDER]
    driver = Process(
        "nodes.roles.sim_clock",
        SIM_CLOCK,
        "/navloop",
        {"nodes": watched, "rate": float(rate)},
        publishes=[CLOCK.name],
        watches=watched,
    )
    rec = recorder(spacecraft, bag_dir, [*names, SIM_CLOCK], view)
    return wire([rec, *nodes, driver], scenario_path, seed)


def recorded_topics(spacecraft: list[str]) -> list[str]:
    """``name=type`` of every topic of the run."""
    topics = [f"{t.name}={t.type}" for t in TOPICS if not t.per_spacecraft and t.recorded]
    for sc in spacecraft:
        topics += [f"{topic_name(sc, t)}={t.type}" for t in spacecraft_topics()]
    return topics
