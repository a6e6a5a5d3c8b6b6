"""The filter's state layout is the geons/state contract's (field names and order)."""

from __future__ import annotations

from msgs_py.records import GEONS_STATE_DTYPE, STATE_NAMES
from nodes.roles.geons import NAV9


def test_state_names_and_covariance_fields_are_the_contract_ones():
    assert NAV9.output_names == STATE_NAMES
    names = set(GEONS_STATE_DTYPE.names)
    n = NAV9.n
    assert {f"cov_{i}_{j}" for i in range(n) for j in range(i, n)} <= names
