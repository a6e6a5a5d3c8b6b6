"""The filter's output records match the geons/* topic contract of msgs_py (field names and order)."""

from __future__ import annotations

import pytest

from nodes.roles.geons import NAV9, RESIDUAL_DTYPE

convert = pytest.importorskip("msgs_py.convert", exc_type=ImportError)


def test_residual_rows_are_the_contract_dtype():
    assert RESIDUAL_DTYPE == convert.RESIDUAL_DTYPE


def test_state_names_and_covariance_fields_are_the_contract_ones():
    assert NAV9.output_names == convert.STATE_NAMES
    names = set(convert.GEONS_STATE_DTYPE.names)
    n = NAV9.n
    assert {f"cov_{i}_{j}" for i in range(n) for j in range(i, n)} <= names
