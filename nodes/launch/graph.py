"""The node graph of a run (pure): which processes, with which namespace and parameters.

Each process is ``python -m nodes.roles.<role> --ros-args ...``; what each node publishes and subscribes
to comes from the topic contract (``msgs_py.contract``). The launcher knows every publisher and
subscriber, so it tells each node how many subscribers to wait for on each of its topics before it
announces itself: no message can then be published before its readers exist, and the run's start
does not depend on discovery timing.

A run can be split across hosts (:func:`split`): every host builds the same graph, with the same run
id, and starts only its share; the others' processes are *remote* here, full participants of the run
that another host's launcher starts. So the subscriber counts each node waits for are the same on every
host, and flow control is the same as on one host: only DDS carries it between them.
"""

from __future__ import annotations

import hashlib
import uuid
from dataclasses import dataclass, field

from msgs_py.contract import (
    CLOCK,
    RECORDER,
    RUN_NAMESPACE,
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
    external: bool = False  # run by the user, not started: its subscriptions are waited for at start
    open_end: bool = False  # its end waits for external nodes (the recorder of a run with one)
    remote: bool = False  # a process of the run that another host starts (``navloop run --only``)
    members: list[Process] = field(default_factory=list)  # the nodes of a composed process (:func:`compose`)

    def nodes(self) -> list[Process]:
        """The nodes this process runs: its members if composed, else itself."""
        return self.members or [self]

    def argv(self, python: str) -> list[str]:
        if self.members:
            return [
                python,
                "-m",
                self.module,
                *(a for m in self.members for a in ["-m", *m.argv(python)[2:]]),
            ]
        args = [python, "-m", self.module, "--ros-args", "-r", f"__ns:={self.namespace}"]
        for key, value in self.params.items():
            args += ["-p", f"{key}:={_param(value)}"]
        return args


def _quoted(text: str) -> str:
    """A YAML single-quoted string: ROS parses ``-p`` values as YAML, so an unquoted run id such as
    ``2481085759e6`` would arrive as a number."""
    return "'" + text.replace("'", "''") + "'"


def _param(value: object) -> str:
    if isinstance(value, list):  # a string array; [''] for an empty one (ROS cannot type [])
        return "[" + ",".join(_quoted(str(v)) for v in value or [""]) + "]"
    if isinstance(value, str):
        return _quoted(value)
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


def external_outputs(external: list[str]) -> list[str]:
    """The topic each external node must publish before simulated time starts: its role's first output
    (``/mms1/geons`` -> ``/mms1/geons/state``, the estimate)."""
    out = []
    for name in external:
        namespace, _, role = name.rpartition("/")
        out.append(f"{namespace}/{outputs_of(role)[0].name}")
    return out


def recorder(
    spacecraft: list[str],
    bag_dir: str,
    producers: list[str],
    external: list[str] = (),
    quiet_s: float = 0.0,
    view: dict | None = None,
) -> Process:
    """The recorder of every topic. It waits for a publisher of each ``external`` node's estimate at
    start, and records them until they say they are done (their progress, if they publish it) or have
    been quiet for ``quiet_s`` wall seconds after the rest. ``view``: its live-view parameters
    (``view_interval_s``, ``foxglove``), if any."""
    topics = recorded_topics(spacecraft)
    params = {"bag": bag_dir, "nodes": producers, "topics": topics, **(view or {})}
    if external:
        params |= {
            "external": list(external),
            "external_outputs": external_outputs(external),
            "quiet_s": float(quiet_s),
        }
    return Process(
        "nodes.roles.recorder",
        RECORDER,
        "/navloop",
        params,
        subscribes=[t.partition("=")[0] for t in topics],
        watches=producers,
        open_end=bool(external),
    )


def fingerprint(*parts: object) -> str:
    """4 hex digits of what every host of a split run must agree on (the scenario as loaded, the seed,
    the external roles): the last 4 of the run id, so a host joining with another scenario is refused."""
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:4]


def new_run_id(agreed: str) -> str:
    """A fresh run id: 8 random hex digits and the :func:`fingerprint` ``agreed``."""
    return uuid.uuid4().hex[:8] + agreed


def split(processes: list[Process], only: list[str], joining: bool) -> list[Process]:
    """This host's share of a run split across hosts: the nodes of the spacecraft ``only``, and, on
    the first host (not ``joining``), the run-wide nodes (the clock driver, the recorder); every other
    process is marked remote (started by another host)."""
    for p in processes:
        spacecraft = p.namespace.strip("/") if p.namespace != RUN_NAMESPACE else None
        mine = spacecraft in only if spacecraft else not joining
        p.remote = not mine
    return processes


COMPOSE_SCOPES = ("spacecraft", "run")


def compose(processes: list[Process], scope: str) -> list[Process]:
    """The nodes this host starts, composed into processes (``nodes.sim.compose``): one per spacecraft
    (and one for the run-wide nodes, the recorder and the clock driver) with ``scope`` "spacecraft",
    one for them all with "run". External and remote nodes are left as they are. A composed process
    is named after its namespace ("/mms1", "/navloop"), or "/navloop/run" for the whole run."""
    groups: dict[str, list[Process]] = {}
    others = []
    for p in processes:
        if p.external or p.remote:
            others.append(p)
        else:
            groups.setdefault(p.namespace if scope == "spacecraft" else f"{RUN_NAMESPACE}/run", []).append(p)
    composed = []
    for name, members in groups.items():
        namespaces = {m.namespace for m in members}
        namespace = namespaces.pop() if len(namespaces) == 1 else "/"
        composed.append(Process("nodes.sim.compose", name, namespace, members=members))
    return [*composed, *others]


def wire(processes: list[Process], scenario_path: str, seed: int, run_id: str = "") -> list[Process]:
    """Common parameters, and the subscribers each publisher must see before its node announces itself
    (every node also subscribes to /clock through its sim-time source, and the launcher, its watchdog,
    to every node's progress: a run shorter than discovery's delay would otherwise leave it unheard)."""
    run_id = run_id or new_run_id(fingerprint(seed))  # every record of the run carries it
    readers: dict[str, int] = {}
    for q in processes:  # an external node is waited for on its inputs only (not /clock, nor progress)
        for topic in {*q.subscribes, *([] if q.external else map(progress_topic, q.watches))}:
            readers[topic] = readers.get(topic, 0) + 1
    started = sum(not q.external for q in processes)
    for p in processes:
        p.params = {"scenario": scenario_path, "seed": seed, "run_id": run_id, **p.params}
        progress = list(map(progress_topic, [p.name, *p.speaks_for]))
        expect = {t: readers.get(t, 0) + (started if t == CLOCK.name else 0) for t in p.publishes}
        expect |= {t: readers.get(t, 0) + 1 for t in progress}
        p.params["expect_subscribers"] = [f"{t}={n}" for t, n in expect.items() if n]
    return processes


WINDOW_S = 1800.0  # how far (model seconds) the clock driver and a replay run ahead of the slowest node


def build_graph(
    spacecraft: list[str],
    scenario_path: str,
    seed: int,
    bag_dir: str,
    rate: float = 0.0,
    external: tuple[str, ...] = (),
    quiet_s: float = 30.0,
    view: dict | None = None,
    run_id: str = "",
) -> list[Process]:
    """A live run: recorder first, the nodes of every spacecraft, the clock driver last.

    ``external`` roles are not started: the user runs them (their own flight software on the same
    topics). Simulated time starts once they have subscribed to their inputs; no node waits for them
    after that; the recorder keeps their outputs until they are done (see :func:`recorder`)."""
    everyone = spacecraft_nodes(spacecraft)
    for p in everyone:
        p.external = p.name.rsplit("/", 1)[1] in external
    names = [p.name for p in everyone if not p.external]
    outside = [p.name for p in everyone if p.external]
    watched = [*names, RECORDER]
    driver = Process(
        "nodes.roles.sim_clock",
        SIM_CLOCK,
        "/navloop",
        {"nodes": watched, "rate": float(rate), "window_s": WINDOW_S},
        publishes=[CLOCK.name],
        watches=watched,
    )
    rec = recorder(spacecraft, bag_dir, [*names, SIM_CLOCK], outside, quiet_s, view)
    return wire([rec, *everyone, driver], scenario_path, seed, run_id)


def recorded_topics(spacecraft: list[str]) -> list[str]:
    """``name=type`` of every topic of the run."""
    topics = [f"{t.name}={t.type}" for t in TOPICS if not t.per_spacecraft and t.recorded]
    for sc in spacecraft:
        topics += [f"{topic_name(sc, t)}={t.type}" for t in spacecraft_topics()]
    return topics
