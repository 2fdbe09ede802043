"""Player names and indices (object order: ball, left_1..11, right_1..11), worked out by hand."""

from __future__ import annotations

import pytest

from ss2d_env.core.constants import COUNT_MAX, N_OBJECTS, object_index, player_index, player_name, side_of


@pytest.mark.parametrize("name, index", [("l_1", 1), ("left_9", 9), ("l_11", 11), ("r_1", 12), ("right_5", 16),
                                         ("r_11", 22), ("1", 1), ("22", 22), (" l_9 ", 9)])
def test_player_index(name, index):
    assert player_index(name) == index


@pytest.mark.parametrize("name", ["0", "23", "l_0", "l_12", "x_1", "l9", "left_", "r_-1", "", "ball"])
def test_player_index_refuses(name):
    with pytest.raises(ValueError, match="player"):
        player_index(name)


def test_names_round_trip_and_sides():
    assert [player_name(i) for i in (1, 11, 12, 22)] == ["l_1", "l_11", "r_1", "r_11"]
    assert [side_of(i) for i in (1, 11, 12, 22)] == [0, 0, 1, 1]
    assert object_index("r", 11) == 22 and object_index("left", 1) == 1
    for bad in (0, 23):
        with pytest.raises(ValueError):
            side_of(bad)
    with pytest.raises(ValueError, match="side"):
        object_index("m", 1)
    with pytest.raises(ValueError, match="number"):
        object_index("l", True)
    assert N_OBJECTS == 23 and COUNT_MAX == 1000  # rcssserver/librcsc's cap of the counters
