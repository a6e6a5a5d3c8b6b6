"""The launcher's node graph: every parameter reaches the node with the type it was given."""

from __future__ import annotations

import yaml

from nodes.launch.graph import build_graph


def test_parameters_keep_their_type_on_the_ros_command_line() -> None:
    graph = build_graph(["mms1"], "/tmp/s.yaml", 3, "/tmp/bag", 0.5)
    for p in graph:
        p.params["run_id"] = "310726155527"  # a uuid prefix of digits only: ROS would read an integer
        argv = p.argv("python")
        given = dict(argv[i + 1].split(":=", 1) for i, a in enumerate(argv) if a == "-p")
        parsed = {k: yaml.safe_load(v) for k, v in given.items()}  # ROS parses -p values as YAML
        assert parsed["run_id"] == "310726155527"
        assert parsed["seed"] == 3 and parsed["scenario"] == "/tmp/s.yaml"
        assert all(isinstance(x, str) for x in parsed["expect_subscribers"])


def test_the_graph_follows_the_contract() -> None:
    graph = {p.name: p for p in build_graph(["mms1", "mms2"], "/tmp/s.yaml", 3, "/tmp/bag")}
    assert len(graph) == 2 * 4 + 2
    nav, geons = graph["/mms2/navigator"], graph["/mms2/geons"]
    assert nav.module == "nodes.roles.navigator" and nav.subscribes == [
        "/mms2/truth/odom",
        "/mms2/truth/clock",
    ]
    assert nav.watches == ["/mms2/truth_world"]
    assert geons.subscribes == ["/mms2/gnc/accel", "/mms2/gps/pseudoranges"]
    assert geons.watches == ["/mms2/gnc_averager", "/mms2/navigator"]
    assert graph["/mms1/truth_world"].subscribes == ["/clock"]
    assert graph["/mms1/truth_world"].watches == ["/navloop/sim_clock"]
    assert set(graph["/navloop/sim_clock"].watches) == set(graph) - {"/navloop/sim_clock"}
    topics = graph["/navloop/recorder"].params["topics"]
    assert len(topics) == 1 + 2 * 9 and topics[0] == "/clock=rosgraph_msgs/msg/Clock"


def test_a_split_run_is_the_same_graph_on_every_host() -> None:
    """Each host builds the whole graph with the run's id and starts only its share, so every node
    waits for the same subscribers, wherever they run, as on one host."""
    from nodes.launch.graph import split

    names = ["mms1", "mms2", "mms3", "mms4"]
    whole = build_graph(names, "/tmp/s.yaml", 3, "/tmp/bag", run_id="0123abcd9f9f")
    first = split(
        build_graph(names, "/tmp/s.yaml", 3, "/tmp/bag", run_id="0123abcd9f9f"), ["mms1", "mms2"], False
    )
    second = split(
        build_graph(names, "/tmp/s.yaml", 3, "/tmp/bag", run_id="0123abcd9f9f"), ["mms3", "mms4"], True
    )
    assert [p.params for p in first] == [p.params for p in second] == [p.params for p in whole]
    here = {p.name for p in first if not p.remote}
    there = {p.name for p in second if not p.remote}
    assert here | there == {p.name for p in whole} and not here & there
    assert {"/navloop/sim_clock", "/navloop/recorder", "/mms2/geons"} <= here
    assert {"/mms3/truth_world", "/mms4/geons"} <= there and len(there) == 2 * 4


def test_a_composed_process_runs_each_node_with_its_own_arguments() -> None:
    """``--compose``: the nodes of a spacecraft (or of the run) in one process, each given the very
    arguments it has alone; the remote nodes of a split run are left to their host."""
    from nodes.launch.graph import compose, split
    from nodes.sim.compose import members

    def graph():
        return build_graph(["mms1", "mms2"], "/tmp/s.yaml", 3, "/tmp/b", run_id="0123abcd9f9f")

    alone = sorted((p.module, p.argv("python")[3:]) for p in graph())
    for scope, names in [("spacecraft", ["/navloop", "/mms1", "/mms2"]), ("run", ["/navloop/run"])]:
        composed = compose(graph(), scope)
        assert [p.name for p in composed] == names
        given = [m for p in composed for m in members(p.argv("python")[3:])]
        assert given == [(m.module, m.argv("python")[3:]) for p in composed for m in p.nodes()]
        assert sorted(given) == alone
    composed = compose(split(graph(), ["mms2"], joining=True), "run")
    assert [p.name for p in composed if not p.remote] == ["/navloop/run"]
    assert [m.name for m in composed[0].members] == [
        f"/mms2/{r}" for r in ("truth_world", "navigator", "gnc_averager", "geons")
    ]
    assert len(composed) == 1 + 2 + 4 and all(p.remote for p in composed[1:])
