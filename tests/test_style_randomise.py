"""Style randomisation (teams.randomise; MatchConfig.permute_roles / formation_jitter): known answers."""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.match import STYLE_STREAM, Match, MatchConfig
from ss2d_env.core.teams.fitted import FittedFormation
from ss2d_env.core.teams.randomise import CENTRE_CIRCLE, randomise_style, role_permutation
from ss2d_env.core.teams.scripted import STYLES, resolve_style


def _fitted_style():
    """A scripted style with a fitted table: unum k stands at (-k, k/2) for every ball, group g adds 5 g to y."""
    table = np.zeros((4, 11, 3, 2, 2))
    for k in range(11):
        table[:, k, :, :, 0] = -float(k + 1)
        table[:, k, :, :, 1] = (k + 1) / 2
    table[:, :, :, :, 1] += np.arange(4)[:, None, None, None] * 5.0  # each group its own places
    from dataclasses import replace

    kickoff = tuple((-float(k + 1) - 10.0, 0.5 * (k + 1)) for k in range(11))
    return replace(STYLES["possession"], fitted=FittedFormation(table, -50, 50, -30, 30), kickoff=kickoff)


def test_no_option_returns_the_style_and_draws_nothing():
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    st = STYLES["counter"]
    assert randomise_style(st, rng, permute_roles=False, formation_jitter=0.0) is st
    assert rng.bit_generator.state == state


def test_the_permutation_keeps_the_goalie_and_shuffles_the_ten():
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(20):
        perm = role_permutation(rng, True)
        assert perm[0] == 0 and sorted(perm[1:]) == list(range(1, 11))
        seen.add(tuple(perm))
    assert len(seen) > 15  # 10! orders: repeats are rare
    assert list(role_permutation(rng, False)) == list(range(11))


def test_permuted_roles_move_every_table_and_the_kickoff_places_together():
    st = _fitted_style()
    rng = np.random.default_rng(7)
    out = randomise_style(st, rng, permute_roles=True, formation_jitter=0.0)
    perm = role_permutation(np.random.default_rng(7), True)  # the same draw
    for g in range(4):
        assert np.array_equal(out.fitted.table[g, :, 1, 1], st.fitted.table[g, perm, 1, 1])
    # unum k+1 now stands where unum perm[k]+1 stood: x = -(perm[k]+1)
    assert np.array_equal(out.fitted.table[0, :, 0, 0, 0], -(perm + 1.0))
    assert np.array_equal(np.array(out.formation), np.array(st.formation)[perm])
    assert np.array_equal(np.array(out.kickoff), np.array(st.kickoff)[perm])
    assert out.fitted.table[0, 0, 0, 0, 0] == -1.0  # the goalie


def test_jitter_is_one_constant_offset_per_player_with_the_asked_spread():
    st = _fitted_style()
    offsets = []
    for seed in range(200):
        out = randomise_style(st, np.random.default_rng(seed), permute_roles=False, formation_jitter=3.0)
        d = out.fitted.table - st.fitted.table  # (4, 11, nx, ny, 2)
        assert np.allclose(d, d[:1, :, :1, :1])  # the same offset in every group and ball cell
        assert np.all(d[:, 0] == 0)  # the goalie keeps its goal
        offsets.append(d[0, 1:, 0, 0])
    sd = np.std(np.concatenate(offsets))
    assert 2.8 < sd < 3.2  # 4000 draws of N(0, 3^2): the sd within 7 %
    assert abs(np.mean(np.concatenate(offsets))) < 0.2  # centred: 6 standard errors


def test_the_formation_the_tables_and_the_kickoff_move_by_the_same_offset():
    st = _fitted_style()
    out = randomise_style(st, np.random.default_rng(3), permute_roles=False, formation_jitter=1.0)
    d = out.fitted.table[0, :, 1, 1] - st.fitted.table[0, :, 1, 1]
    assert np.abs(d[1:]).max() > 0.05
    assert np.allclose(np.array(out.formation) - np.array(st.formation), d)
    moved = np.array(out.kickoff) - np.array(st.kickoff)  # these kick-off places are far from every bound
    assert np.allclose(moved, d)


def test_permuting_alone_draws_only_the_permutation():
    rng, ref = np.random.default_rng(8), np.random.default_rng(8)
    randomise_style(_fitted_style(), rng, permute_roles=True, formation_jitter=0.0)
    role_permutation(ref, True)
    assert rng.bit_generator.state == ref.bit_generator.state


@pytest.mark.parametrize("bad", [-0.5, float("nan"), float("-inf")])
def test_randomise_style_refuses_a_bad_jitter(bad):
    with pytest.raises(ValueError, match=r"formation_jitter must be a finite number >= 0 \[m\], got"):
        randomise_style(_fitted_style(), np.random.default_rng(0), permute_roles=True, formation_jitter=bad)


def test_jittered_places_stay_on_the_field_and_kickoffs_in_the_own_half_outside_the_circle():
    st = resolve_style("possession")
    for seed in range(50):
        out = randomise_style(st, np.random.default_rng(seed), permute_roles=True, formation_jitter=40.0)
        f = np.array(out.formation)
        assert np.all(np.abs(f[:, 0]) <= 52.5) and np.all(np.abs(f[:, 1]) <= 34.0)
    st = _fitted_style()
    for seed in range(50):
        ko = np.array(randomise_style(st, np.random.default_rng(seed), permute_roles=False,
                                      formation_jitter=15.0).kickoff)
        assert np.all(ko[:, 0] <= -0.5)
        assert np.all(np.hypot(ko[:, 0], ko[:, 1]) >= CENTRE_CIRCLE - 1e-9)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), True, "2"])
def test_a_bad_jitter_is_refused_naming_the_field(bad):
    with pytest.raises(ValueError, match="formation_jitter"):
        MatchConfig(formation_jitter=bad)
    with pytest.raises(ValueError, match="permute_roles"):
        MatchConfig(permute_roles=1)


def _start(**kw):
    return Match(MatchConfig(left_team="possession", right_team="pressing", max_cycles=30, **kw), seed=4)


def test_a_randomised_match_uses_the_draw_of_its_own_stream_and_is_deterministic():
    plain = _start()
    m = _start(permute_roles=True, formation_jitter=2.0)
    rng = np.random.default_rng([m.sensor_seed, STYLE_STREAM])
    want = randomise_style(STYLES["possession"], rng, permute_roles=True, formation_jitter=2.0)
    assert np.array_equal(m.teams[0].home, np.array(want.formation))
    assert not np.array_equal(m.teams[0].home, plain.teams[0].home)
    # the rest of the game's randomness is untouched: same sensor seed, same player types
    assert m.sensor_seed == plain.sensor_seed and np.array_equal(m.type_ids, plain.type_ids)
    again = _start(permute_roles=True, formation_jitter=2.0)
    for mm in (m, again):
        while not mm.done:
            mm.step()
    assert np.array_equal(m.field.pos, again.field.pos)


def test_without_randomisation_the_game_is_the_plain_one():
    a, b = _start(), _start(permute_roles=False, formation_jitter=0.0)
    for mm in (a, b):
        while not mm.done:
            mm.step()
    assert np.array_equal(a.field.pos, b.field.pos)


def test_generate_records_the_randomisation_in_the_identity_and_refuses_to_mix(tmp_path, capsys):
    import json

    from ss2d_env.cli import main
    from ss2d_env.study.generate import generate

    out = tmp_path / "d"
    generate(1, out, teams=("possession", "counter"), cycles=20, workers=1, progress=False,
             permute_roles=True, formation_jitter=1.5)
    ident = json.loads((out / "dataset.json").read_text())
    assert ident["randomise"] == {"permute_roles": True, "formation_jitter": 1.5}
    with pytest.raises(ValueError, match="different randomise"):
        generate(1, out, teams=("possession", "counter"), cycles=20, workers=1, progress=False)
    plain = tmp_path / "p"
    generate(1, plain, teams=("possession", "counter"), cycles=20, workers=1, progress=False)
    assert "randomise" not in json.loads((plain / "dataset.json").read_text())
    assert main(["generate", "--from-rcg", str(tmp_path), "--out", str(tmp_path / "r"), "--permute-roles"]) != 0
    assert "--from-rcg" in capsys.readouterr().err
