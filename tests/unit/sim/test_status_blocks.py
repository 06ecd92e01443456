"""The shared exit-status enum and the block declarations the layouts are derived from."""

from __future__ import annotations

from enum import IntEnum

import pytest

from iicontrol.sim.blocks import Block, Param, Quantity, choice_names, extent, index
from iicontrol.sim.status import ExitStatus


def test_exit_codes_are_stable_and_every_member_has_a_message():
    assert [int(s) for s in ExitStatus] == list(range(len(ExitStatus)))
    assert ExitStatus.OK.message is None
    assert ExitStatus.NON_FINITE == 1 and ExitStatus.THRUST_DIRECTION == 5  # written to metrics files
    for status in ExitStatus:
        if status != ExitStatus.OK:
            assert status.message
    assert ExitStatus.TRACKING.describe(limit=0.5) == "|H - H_ref| > 0.5 m"


def test_index_lays_fields_out_in_order_and_rejects_bad_names():
    offsets = index("Demo", [("a", 3), ("b", 1), ("c", 2)], start=10)
    assert offsets == (10, 13, 14) and offsets.b == 13
    assert extent([("a", 3), ("b", 1), ("c", 2)]) == 6
    with pytest.raises(ValueError, match="declared twice"):
        index("Demo", [("a", 1), ("a", 1)])
    with pytest.raises(ValueError, match="not an identifier"):
        index("Demo", [("lambda", 1)])


def test_block_offsets_follow_its_records():
    block = Block(
        "demo",
        "a test block",
        states=(Quantity("s0", "m", "first"), Quantity("s1", "m/s", "second")),
        params=(Param("k", "1/s", "a gain", size=3, default=(1.0, 2.0, 3.0)), Param("c", "-", "a scalar")),
    )
    assert block.n_states == 2 and block.n_params == 4
    assert block.param_offsets().c == 3 and block.state_offsets().s1 == 1
    assert block.param("k").size == 3
    with pytest.raises(KeyError, match="has k, c"):
        block.param("nope")


def test_choice_names_need_codes_from_zero():
    class Good(IntEnum):
        NONE = 0
        SOME_KIND = 1

    class Bad(IntEnum):
        ONE = 1

    assert choice_names(Good) == ("none", "some-kind")
    with pytest.raises(ValueError, match="codes must be"):
        choice_names(Bad)
