"""The run seed and its named random streams (``seeding.py``)."""
import hashlib

import numpy as np
import pytest

from vessel_sim.core import ParamsError
from vessel_sim.core.seeding import MAX_RUN_SEED, RandomStreams, run_seed


def test_the_run_seed_is_a_documented_stable_function_of_its_inputs():
    # The encoding is part of the format: a run re-created on another machine or a later
    # version must get this seed (a changed encoding needs a new version string).
    encoded = b"\0".join([b"autosim-run-seed-v1", b"0", b"case1",
                          b"theta=" + (30.0).hex().encode(), b"0"])
    expected = int.from_bytes(hashlib.sha256(encoded).digest()[:8], "big")
    assert run_seed(0, "case1", {"theta": 30.0}, 0) == expected == 4244833707027714261


def test_every_input_changes_the_run_seed_and_the_point_order_does_not():
    base = run_seed(7, "case1", {"theta": 30.0, "speed": 5.0}, 2)
    assert base == run_seed(7, "case1", {"speed": 5.0, "theta": 30.0}, 2)
    others = {run_seed(8, "case1", {"theta": 30.0, "speed": 5.0}, 2),
              run_seed(7, "case2", {"theta": 30.0, "speed": 5.0}, 2),
              run_seed(7, "case1", {"theta": 30.000000000000004, "speed": 5.0}, 2),
              run_seed(7, "case1", {"theta": 30.0, "speed": 5.0}, 3),
              run_seed(7, "case1", {"theta": 30.0}, 2)}
    assert base not in others and len(others) == 5
    assert 0 <= base <= MAX_RUN_SEED


@pytest.mark.parametrize("arguments, field", [
    ((-1, "k", {}, 0), "campaign_seed"), ((0, "k", {}, 1.5), "repetition"),
    ((0, 3, {}, 0), "run_key"), ((0, "k", {"x": float("nan")}, 0), "point"),
    ((True, "k", {}, 0), "campaign_seed"),
])
def test_bad_seed_inputs_are_refused_by_name(arguments, field):
    with pytest.raises(ParamsError) as error:
        run_seed(*arguments)
    assert error.value.field == field


def test_a_stream_depends_on_the_seed_and_its_name_only():
    first = RandomStreams(42)
    a = first.generator("radar/ts1").random(5)
    # Other streams drawn first, or created at all, leave it unchanged.
    second = RandomStreams(42)
    second.generator("ais/ts2").random(100)
    second.generator("radar/clutter").random(3)
    assert np.array_equal(second.generator("radar/ts1").random(5), a)
    assert not np.array_equal(RandomStreams(43).generator("radar/ts1").random(5), a)
    assert not np.array_equal(first.generator("radar/ts2").random(5), a)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.0, "1", None])
def test_a_run_seed_is_an_unsigned_64_bit_integer(seed):
    with pytest.raises(ParamsError):
        RandomStreams(seed)
