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
