"""``--foxglove [HOST:]PORT`` and ``--view-interval``: defaults, the warning beyond loopback, one-line errors."""

from __future__ import annotations

import pytest

from nodes.errors import UserError
from nodes.launch.command import VIEW_INTERVAL_S, view_parameters
from nodes.roles.view.server import is_loopback, parse_address


def test_addresses() -> None:
    assert parse_address("8765") == ("127.0.0.1", 8765)
    assert parse_address("localhost:9000") == ("localhost", 9000)
    assert parse_address("[::1]:9000") == ("::1", 9000)
    assert is_loopback("127.0.0.2") and is_loopback("::1") and not is_loopback("0.0.0.0")
    assert not is_loopback("example.org")  # a name may resolve anywhere


def test_view_parameters(capsys) -> None:
    assert view_parameters(None, None) == {}
    assert view_parameters(None, 30.0) == {"view_interval_s": 30.0}
    assert view_parameters("127.0.0.1:8765", None) == {
        "view_interval_s": VIEW_INTERVAL_S,
        "foxglove": "127.0.0.1:8765",
    }
    assert capsys.readouterr().err == ""
    assert view_parameters("0.0.0.0:9000", None)["foxglove"] == "0.0.0.0:9000"  # parsed, not bound
    assert "WARNING: --foxglove 0.0.0.0:9000 serves the run beyond this machine" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("foxglove", "interval", "message"),
    [("127.0.0.1:0", None, "--foxglove '127.0.0.1:0': expected [HOST:]PORT"), ("x", None, "expected [HOST:]PORT"),
     ("8765", 0.0, "--view-interval 0: must be > 0 s"), (None, -5.0, "--view-interval -5")],
)  # fmt: skip
def test_bad_options_are_one_line_errors(foxglove, interval, message) -> None:
    with pytest.raises(UserError, match=message.replace("[", r"\[").replace("]", r"\]")) as exc:
        view_parameters(foxglove, interval)
    assert "\n" not in str(exc.value)
