"""Bags are inputs (#14 items 7, 9): replaying or analysing one writes nothing into it, a read-only bag
works (or gets one line), and metadata.yaml that contradicts its MCAP file is caught."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest
import yaml
from emulator_helpers import in_mount_namespace, navloop

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _copy(base_run: Path, to: Path) -> Path:
    shutil.copytree(base_run, to, ignore=shutil.ignore_patterns("analysis", "logs"))
    return to


@pytest.mark.skipif(not (os.geteuid() == 0 and shutil.which("unshare")), reason="needs root and unshare")
def test_a_read_only_bag_is_replayed_and_analysed(base_run: Path, tmp_path: Path) -> None:
    """#14 item 7: replay used to write .replay-scenario.yaml into the bag (a traceback on a read-only
    one), and analyze without --out gave a traceback there."""
    bag = _copy(base_run, tmp_path / "bag")
    files = sorted(p.name for p in bag.iterdir())
    script = (
        'mount --bind "$1" "$1" && mount -o remount,ro,bind "$1" || exit 9; '
        '"$2" -m nodes.cli replay "$1" --wait-s 0 --domain "$4"; echo "rc=$?"; '
        '"$2" -m nodes.cli analyze "$1" --no-plots; echo "rc=$?"; '
        '"$2" -m nodes.cli analyze "$1" --no-plots --out "$3"; echo "rc=$?"'
    )
    report, domain = str(tmp_path / "report"), os.environ["ROS_DOMAIN_ID"]
    res = in_mount_namespace(script, str(bag), sys.executable, report, domain)
    assert "Traceback" not in res.stdout + res.stderr, res.stdout + res.stderr
    codes = [ln for ln in res.stdout.splitlines() if ln.startswith("rc=")]
    assert codes == ["rc=0", "rc=2", "rc=0"], res.stdout + res.stderr
    assert (
        f"navloop analyze: {bag / 'analysis'}: cannot write the analysis there: Read-only file system "
        "(inside the bag, the default): give --out DIR" in res.stderr.splitlines()
    )
    assert (tmp_path / "report" / "report.md").exists()
    assert sorted(p.name for p in bag.iterdir()) == files


def test_metadata_that_contradicts_the_mcap_file_is_an_error(base_run: Path, tmp_path: Path) -> None:
    """#14 item 9: a wrong epoch in metadata.yaml used to give all n/a and exit 0; counts were trusted."""
    bag = _copy(base_run, tmp_path / "epoch")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info["custom_data"]["navloop.epoch"] = "2017-05-16T00:00:00.000000"
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
    res = navloop("analyze", str(bag), "--no-plots", "--out", str(tmp_path / "a1"))
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        f"navloop analyze: {bag}/metadata.yaml: custom_data navloop.epoch = '2017-05-16T00:00:00.000000', "
        f"but the recorder wrote '{yaml.safe_load((base_run / 'metadata.yaml').read_text())['rosbag2_bagfile_information']['custom_data']['navloop.epoch']}' "
        f"into {base_run.name}_0.mcap"
    ]

    bag = _copy(base_run, tmp_path / "counts")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    for entry in meta["rosbag2_bagfile_information"]["topics_with_message_count"]:
        if entry["topic_metadata"]["name"] == "/mms1/truth/odom":
            entry["message_count"] = 999
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
    res = navloop("analyze", str(bag), "--no-plots", "--out", str(tmp_path / "a2"))
    assert res.returncode == 2
    line = res.stderr.strip()
    assert (
        "message counts disagree with" in line and "/mms1/truth/odom: 999 vs 361" in line and "\n" not in line
    )
