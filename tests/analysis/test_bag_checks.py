"""A bag's metadata.yaml is checked against its MCAP file before anything is analysed (#14 item 9):
a wrong epoch, wrong counts, a missing summary, or no estimate at all get one line naming the problem."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from synthetic import SyntheticSpacecraft, kepler_states, write_bag

from nodes.analysis.bagio import BagError, read_bag
from nodes.astro.constants import RE
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")


def _bag(path: Path, with_estimates: bool = True) -> Path:
    t = np.arange(0.0, 3600.0 + 1, 10.0)
    rv = kepler_states(t, 13.1 * RE, 0.908, 0.5, 0.2, 0.3, 0.0)
    clock = np.zeros((len(t), 3))
    est_t = t[::6] if with_estimates else np.zeros(0)
    est = np.hstack([rv[::6], np.zeros((len(est_t), 3))]) if with_estimates else np.zeros((0, 9))
    craft = SyntheticSpacecraft("mms1", t, rv, clock, est_t, est, np.eye(9))
    return write_bag(path, EPOCH, {"name": "checks", "duration_s": 3600.0}, [craft], for_tools=False)


def _edit_metadata(bag: Path, edit) -> None:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    edit(meta["rosbag2_bagfile_information"])
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))


def test_a_good_bag_passes(tmp_path: Path) -> None:
    assert len(read_bag(_bag(tmp_path / "good"), jobs=1).spacecraft["mms1"].est_t) == 61


def test_an_epoch_that_is_not_the_bags(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "epoch")
    _edit_metadata(bag, lambda info: info["custom_data"].update({"navloop.epoch": "2017-05-16T00:00:00"}))
    with pytest.raises(
        BagError,
        match=r"navloop\.epoch = '2017-05-16T00:00:00', but the recorder wrote '2017-05-15T00:00:00.*' into epoch_0\.mcap",
    ):
        read_bag(bag, jobs=1)


def test_counts_that_are_not_the_files(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "counts")

    def lie(info):
        info["topics_with_message_count"][0]["message_count"] += 5
        info["topics_with_message_count"].append(
            {"topic_metadata": {"name": "/mms1/ghost"}, "message_count": 3}
        )

    _edit_metadata(bag, lie)
    with pytest.raises(BagError, match=r"message counts disagree .*: .* vs .*; /mms1/ghost: 3 vs absent"):
        read_bag(bag, jobs=1)


def test_an_mcap_file_without_summary(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "cut")
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:-200])
    with pytest.raises(BagError, match=r"navloop recover"):
        read_bag(bag, jobs=1)


def test_a_bag_without_estimates_says_so(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "noest", with_estimates=False)
    out = subprocess.run(
        [sys.executable, "-m", "nodes.cli", "analyze", str(bag), "--no-plots"], capture_output=True, text=True
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"navloop analyze: {bag}: /mms1/geons/state has no messages: no estimate to compare with the truth "
        "(an external estimator that published nothing, or a bag of inputs only?)"
    ]
