"""Property tests (issue 14): any keywords of ``run_trial``, ``parallel_env`` and ``parse_map``.

Every example either runs, with dirt conserved (arrived = vacuumed + remaining) and the other
bookkeeping consistent, or raises ``ValueError`` or ``TypeError``; any other exception is a
bug. The strategies mix valid values (small, so a run takes milliseconds) with junk: NaN,
infinities, negative and huge numbers, bools, numpy scalars, strings, None, containers. The
examples are derandomized, so CI plays the same ones every time; the regression tests at the
end pin the bugs the properties found.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import warnings
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import ccpp_env
from ccpp_env import config as config_module
from ccpp_env.config import CHOICES, REGIMES, STRATEGIES, ModelConfig
from ccpp_env.core.dirt import ARRIVED, REMAINING, VACUUMED
from ccpp_env.envs.config import ENV_FIELDS, EnvConfig
from ccpp_env.envs.copies import FLOAT_MAX
from ccpp_env.envs.observations import Scalar, _squash
from ccpp_env.maps import MAP_NAMES, GridMap, parse_map
from ccpp_env.maps.layouts import MAX_HALF_SIZE, _half_size
from ccpp_env.planning.codes import Gain
from ccpp_env.trial import default_warmup

#: What every property test shares: the same examples on every run, no time limit per example.
DETERMINISTIC: dict[str, Any] = {
    "derandomize": True,
    "deadline": None,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}

# ---------------------------------------------------------------------------- junk values

#: Integers that fit no option: <= 0 and beyond what the compiled core's int64 holds.
BAD_INTS = st.sampled_from([-(2**63) - 1, -(2**31), -1, 0, 2**62 + 1, 2**63, 2**64, 10**400])
BAD_FLOATS = st.sampled_from([math.nan, math.inf, -math.inf, -0.0, -1.5, 1e308, -1e308, 5e-324])
NUMPY_JUNK = st.sampled_from(
    [
        np.float64(math.nan),
        np.float32(math.inf),
        np.int64(-3),
        np.uint64(2**64 - 1),
        np.int8(0),
        np.bool_(True),
        np.bool_(False),
        np.str_("b"),
        np.array([1, 2]),
        np.array(3),
        np.zeros((0,)),
    ]
)
#: Values of the wrong kind that are not ints (for a value that might be an int's place).
NOT_INT_JUNK = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    BAD_FLOATS,
    NUMPY_JUNK,
    st.text(max_size=4),
    st.binary(max_size=3),
    st.lists(st.integers(-1, 3), max_size=3),
    st.tuples(st.integers(0, 3), st.integers(0, 3)),
    st.dictionaries(st.text(max_size=2), st.integers(0, 2), max_size=2),
    st.sampled_from([1 + 2j, Fraction(1, 3), Decimal("1.5"), Decimal("nan"), object(), {1, 2}]),
)
#: A value of the wrong kind for (almost) any keyword.
JUNK = st.one_of(st.booleans(), st.integers(-3, 3), BAD_INTS, NOT_INT_JUNK)


def rarely(common: st.SearchStrategy[Any], rare: st.SearchStrategy[Any], one_in: int = 10) -> Any:
    """``common``, and one time in ``one_in`` ``rare`` (one_of would draw each half the time)."""
    return st.sampled_from([False] * (one_in - 1) + [True]).flatmap(
        lambda spoil: rare if spoil else common
    )


def ints(low: int, high: int) -> st.SearchStrategy[Any]:
    """Integers in [low, high], as Python or numpy integers (they must act alike)."""
    values = st.integers(low, high)
    return st.one_of(values, values.map(np.int64))


def floats(low: float, high: float) -> st.SearchStrategy[Any]:
    """Floats in [low, high], as Python or numpy floats (float32 rounds, maybe out of range)."""
    values = st.floats(low, high)
    return st.one_of(values, values.map(np.float64), values.map(np.float32))


def choices(name: str) -> st.SearchStrategy[Any]:
    return st.sampled_from(CHOICES[name])


# ---------------------------------------------------------------------------- maps

#: Symbols of the generated maps: the legend's, and two dirty ones for ``DIRTY_LEGEND``.
CELLS = "...xxxyyggrou#"
DIRTY_LEGEND = {"x": 0.3, "y": 0.05}


@st.composite
def tiny_maps(draw: st.DrawFn) -> str:
    """A small rectangle of cells with one base, sometimes broken (ragged, two bases, ...)."""
    height, width = draw(st.integers(1, 5)), draw(st.integers(2, 6))
    rows = [
        draw(st.lists(st.sampled_from(CELLS), min_size=width, max_size=width))
        for _ in range(height)
    ]
    rows[draw(st.integers(0, height - 1))][draw(st.integers(0, width - 1))] = "B"
    lines = ["".join(row) for row in rows]
    damage = draw(st.sampled_from(["none"] * 6 + ["ragged", "bases", "no_base", "junk", "eol"]))
    if damage == "ragged":
        lines[-1] += draw(st.sampled_from(".x#"))
    elif damage == "bases":
        lines[0] = "B" + lines[0][1:]
        lines[-1] = lines[-1][:-1] + "B"
    elif damage == "no_base":
        lines = [line.replace("B", ".") for line in lines]
    elif damage == "junk":
        lines[0] += draw(st.sampled_from(["\t", "\f", "\v", " .", "\u00a0", "\u2028", "é", "-"]))
    eol = "\r\n" if damage == "eol" else "\n"
    return (
        draw(st.sampled_from(["", "\n", "  \n"]))
        + eol.join(lines)
        + draw(st.sampled_from(["", "\n", "\n\n", "  "]))
    )


LEGENDS = st.one_of(
    st.just(DIRTY_LEGEND),
    st.fixed_dictionaries({"x": floats(0, 1), "y": floats(0, 0.5)}),
    st.dictionaries(
        st.sampled_from(["x", "y", ".", "B", "#", "-", "xy", " ", ""]),
        st.one_of(floats(0, 1), JUNK),
        max_size=3,
    ),
    JUNK,
)
MAP_OPTIONS = st.one_of(
    st.fixed_dictionaries(
        {},
        optional={
            "share": floats(0, 1),
            "seed": ints(0, 5),
            "half_size": ints(1, 12),
            "bases": st.sampled_from(["centre", "corners"]),
        },
    ),
    st.fixed_dictionaries(
        {},
        optional={
            "half_size": ints(1, 12),
            "red_band": st.tuples(ints(0, 12), ints(0, 12)),
            "gray_band": st.lists(ints(0, 12), max_size=3),
            "block_offset": ints(0, 12),
            "block_size": ints(0, 9),
            "core_size": ints(0, 5),
            "ring_width": ints(0, 2),
        },
    ),
    st.dictionaries(
        st.sampled_from(["share", "shares", "seed", "half_size", "", 1, None]),
        st.one_of(ints(-2, 8), NOT_INT_JUNK),
        max_size=2,
    ),
)


@st.composite
def map_arguments(draw: st.DrawFn) -> dict[str, Any]:
    """The map keywords of ``run_trial`` and ``parallel_env``: a paper map, an ASCII map, ..."""
    kind = draw(st.sampled_from(["default", "paper", *["ascii"] * 4, "grid", "junk"]))
    out: dict[str, Any] = {}
    if kind == "paper":
        out["map_name"] = draw(st.sampled_from(["a", "b", "c", "d", "e", "A", np.str_("d")]))
        if draw(st.booleans()):
            out["map_options"] = draw(MAP_OPTIONS)
    elif kind in ("ascii", "grid"):
        text = draw(tiny_maps())
        legend = draw(rarely(st.sampled_from([DIRTY_LEGEND, None]), LEGENDS, one_in=4))
        if kind == "grid":  # a GridMap from the parser (or the parser's error)
            try:
                out["map_name"] = parse_map(text, legend=legend)
            except (ValueError, TypeError):
                out["map_name"] = text
        else:
            out["map_str"] = text
            if legend is not None or draw(st.booleans()):
                out["legend"] = legend
    elif kind == "junk":
        for key in draw(
            st.sets(st.sampled_from(["map_name", "map_str", "map_options", "legend"]), min_size=1)
        ):
            out[key] = draw(JUNK)
    return out


# ---------------------------------------------------------------------------- the model's options

#: Valid values of every ModelConfig option (small where a big one would only be slow).
MODEL_OPTIONS: dict[str, st.SearchStrategy[Any]] = {
    "strategy": st.sampled_from(tuple(STRATEGIES)),
    "regime": st.sampled_from(REGIMES),
    "n_agents": ints(1, 8),
    "b_max": floats(1, 5000) | st.lists(floats(1, 5000), min_size=1, max_size=3),
    "b_cons": floats(0.01, 10) | st.lists(floats(0.01, 10), min_size=1, max_size=3),
    "k_charge": floats(1e-3, 10) | st.lists(floats(1e-3, 10), min_size=1, max_size=3),
    "initial_battery": choices("initial_battery"),
    "n_g": ints(1, 10),
    "n_rep": ints(1, 150),
    "bnps_alpha": floats(0, 1),
    "d_th": ints(1, 20),
    "epsilon": floats(0, 1),
    "q_alpha": floats(0, 1),
    "q_init": floats(-1e3, 1e3),
    "n_range": ints(1, 150),
    "d_req": st.one_of(st.none(), floats(1e-3, 1e4)),
    "t_s": rarely(ints(1, 19), ints(20, 60)),  # t_s < t_l, the default 50 (and 20 < t_l)
    "t_l": rarely(ints(21, 120), ints(1, 20)),
    "t_check": ints(1, 200),
    "k_return": floats(0, 1),
    "t_wait": ints(1, 100),
    "return_mode": choices("return_mode"),
    "rs_rule": choices("rs_rule"),
    "rs_include_self": st.booleans(),
    "rs_sample": choices("rs_sample"),
    "bnps_learn_zero": st.booleans(),
    "bnps_update": choices("bnps_update"),
    "path_rule": choices("path_rule"),
    "requirement_scale": choices("requirement_scale"),
    "requirement_sample": choices("requirement_sample"),
    "contribution_ticks": choices("contribution_ticks"),
    "update_on_forced": st.booleans(),
    "min_visited": st.one_of(st.none(), ints(0, 150)),
    "max_rest": st.one_of(st.none(), ints(0, 150)),
    "wait_at_start": st.booleans(),
    "el_time": choices("el_time"),
    "window": ints(1, 400),
    "release_estimate": choices("release_estimate"),
    "release_margin": floats(0, 1),
    "release_gap": ints(1, 100),
    "pgs_weight": choices("pgs_weight"),
    "tours_margin": floats(0, 0.95),
    "tours_reserve": floats(0, 60),
    "home_bases": st.sampled_from(["round_robin", "first"]) | st.lists(ints(0, 2), max_size=3),
    "failure_schedule": st.lists(
        st.tuples(ints(0, 3), ints(1, 300)) | st.tuples(ints(0, 3), ints(1, 300), ints(1, 100)),
        max_size=3,
    ),
    "failure_rate": st.just(0.0) | floats(0, 0.01),
    "repair_time": st.none() | ints(1, 100),
    "join_schedule": st.lists(st.tuples(ints(0, 3), ints(1, 300)), max_size=2),
}
_MODEL_FIELDS = {f.name: f for f in dataclasses.fields(ModelConfig)}
assert set(config_module.MODEL_OPTIONS) - set(_MODEL_FIELDS) <= set(MODEL_OPTIONS)  # drawn
# Any other option: its choices, or its default (each may still be spoilt by junk).
MODEL_OPTIONS = {
    name: MODEL_OPTIONS[name] if name in MODEL_OPTIONS
    else choices(name) if name in CHOICES else st.just(_MODEL_FIELDS[name].default)
    for name in config_module.MODEL_OPTIONS
}  # fmt: skip

#: Valid values of ``run_trial``'s own keywords.
TRIAL_OPTIONS: dict[str, st.SearchStrategy[Any]] = {
    "ticks": ints(1, 2000),
    "seed": st.one_of(ints(0, 2**32), st.integers(2**32, 2**80)),
    "warmup": ints(0, 1000),
    "record_checks": st.booleans(),
    "progress": st.sampled_from([False, False, False, True]),
}


@st.composite
def keywords(
    draw: st.DrawFn, valid: dict[str, st.SearchStrategy[Any]], max_size: int
) -> dict[str, Any]:
    """Some of the keywords of ``valid``, at most two of them junk, sometimes an unknown one."""
    names = sorted(draw(st.sets(st.sampled_from(sorted(valid)), max_size=max_size)))
    n_spoilt = draw(st.sampled_from([0] * 6 + [1, 1, 2]))
    spoilt = draw(st.permutations(names))[:n_spoilt]
    out = {name: draw(JUNK if name in spoilt else valid[name]) for name in names}
    if draw(st.sampled_from([False] * 19 + [True])):
        out[draw(st.sampled_from(["n_gg", "ticks_", "Strategy", "map", "env_config"]))] = 1
    return out


@st.composite
def trial_keywords(draw: st.DrawFn) -> dict[str, Any]:
    out = {**draw(map_arguments()), **draw(keywords({**TRIAL_OPTIONS, **MODEL_OPTIONS}, 10))}
    if "ticks" not in out:  # the default, 500,000, takes seconds
        out["ticks"] = draw(st.integers(1, 2000))
    return out


def _quietly(call: Any, what: str) -> Any:
    """``call()`` with its warnings silenced; None for a ValueError or TypeError.

    Hypothesis's statistics (``--hypothesis-show-statistics``) count the outcomes.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = call()
        except (ValueError, TypeError) as error:
            assert str(error), "an error must say what is wrong"
            event(f"{what}: {type(error).__name__}")
            return None
    event(f"{what}: ran")
    return result


def check_trial(kwargs: dict[str, Any]) -> None:
    """The property of ``run_trial``: conserved dirt and consistent measures, or an error."""
    result = _quietly(lambda: ccpp_env.run_trial(**kwargs), "run_trial")
    if result is None:
        return
    config = result.config
    ticks = int(kwargs.get("ticks", 500_000))
    assert result.dirt_arrived == result.dirt_vacuumed + result.dirt_remaining
    assert min(result.dirt_arrived, result.dirt_vacuumed, result.dirt_remaining) >= 0
    assert result.ticks == ticks
    windows = math.ceil(ticks / config.window)
    assert result.D.shape == result.C.shape == (windows,)
    assert np.all(np.isfinite(result.D)) and np.all(result.D >= 0)
    assert np.all(np.isfinite(result.C)) and np.all(result.C >= 0)
    fleet_energy = config.n_agents * float(np.max(config.b_cons))  # per tick, at most
    assert np.all(result.C <= fleet_energy * (1 + 1e-12))
    assert math.isfinite(result.energy) and result.energy >= 0
    assert result.energy <= fleet_energy * ticks * (1 + 1e-9)
    assert all(v >= 0 for v in (*result.selections.values(), *result.actions.values()))
    assert result.q.shape == (config.n_agents, 4) and result.theta.shape == (config.n_agents,)
    assert 0 <= result.warmup < ticks
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a mean over no windows warns: there must be one
        assert math.isfinite(result.D_mean) and math.isfinite(result.C_mean)
        assert result.met_share is None or 0 <= result.met_share <= 1
        assert result.summary()
    if result.checks is not None:
        assert kwargs.get("record_checks")


@pytest.mark.slow  # 4-7 s: the fast tier leaves it to make test
@settings(max_examples=800, **DETERMINISTIC)
@given(trial_keywords())
def test_run_trial_runs_with_dirt_conserved_or_raises_value_or_type_error(kwargs):
    check_trial(kwargs)


# ---------------------------------------------------------------------------- parallel_env

#: Valid values of the env's own keywords (``EnvConfig``'s fields).
ENV_OPTIONS: dict[str, st.SearchStrategy[Any]] = {
    "action_mode": st.sampled_from(["move", "strategy"]),
    "max_cycles": ints(1, 40),
    "max_ticks": st.one_of(st.none(), ints(1, 400)),
    "render_mode": st.sampled_from([None, None, "ansi", "rgb_array"]),
    "flat_observation": st.booleans(),
    "reward": st.sampled_from(["paper", "dirt", "dirt_energy", "constrained"]),
    "energy_weight": floats(0, 10),
    "requirement_penalty": floats(0, 10),
    "team_reward": st.booleans(),
    "obs_radius": ints(1, 6),
    "coarse_size": ints(1, 10),
    "sequential_decisions": st.booleans(),
    "start": st.sampled_from(["paper", "staggered", "warm"]),
    "warm_fleet": st.sampled_from(["r", "pgs", "rs", "bnps", "amtds", "amtds-esc", "tours"]),
    "warm_ticks": ints(1, 400),
    "info_windows": st.booleans(),
}
ENV_OPTIONS = {
    f.name: ENV_OPTIONS.get(f.name, st.just(f.default)) for f in dataclasses.fields(EnvConfig)
}
#: The model's options the env takes (``initial_battery`` is the env's ``start``'s to set).
ENV_MODEL_OPTIONS = {
    k: v for k, v in MODEL_OPTIONS.items() if k not in ("n_agents", "initial_battery")
}


@st.composite
def env_keywords(draw: st.DrawFn) -> dict[str, Any]:
    out = {**draw(map_arguments()), **draw(keywords(ENV_OPTIONS, 6))}
    out.update(draw(keywords(ENV_MODEL_OPTIONS, 4)))
    if draw(st.booleans()):
        out["n_agents"] = draw(st.one_of(ints(1, 6), JUNK))
    else:
        out["n_agents"] = draw(st.integers(1, 4))  # the default 20 would only be slower
    if draw(st.sampled_from([False] * 9 + [True])):  # the env's fields at once, or beside their own
        own = {k: out.pop(k) for k in list(out) if k in ENV_FIELDS}
        try:
            out["env_config"] = EnvConfig(**own)
        except (ValueError, TypeError):
            out["env_config"] = draw(JUNK)
        if draw(st.booleans()):
            out["max_cycles"] = 5
    if draw(st.sampled_from([False] * 19 + [True])):
        out["initial_battery"] = draw(st.one_of(choices("initial_battery"), JUNK))
    return out


#: Seeds of ``reset``: None, any int (negative ones raise), junk.
ENV_SEEDS = st.one_of(st.none(), st.integers(0, 2**70), JUNK)


def _legal_actions(rng: np.random.Generator, masks: dict[str, np.ndarray]) -> dict[str, int]:
    actions = {}
    for agent, mask in masks.items():
        legal = np.flatnonzero(mask)
        assert legal.size, f"{agent} has no legal action"
        if rng.random() < 0.9:  # a missing agent plays action 0
            actions[agent] = int(rng.choice(legal))
    return actions


def _check_env_state(env: Any, observations: dict, infos: dict) -> None:
    dirt = env.episode.dirt.counters
    assert dirt[ARRIVED] == dirt[VACUUMED] + dirt[REMAINING]
    assert min(dirt) >= 0
    battery = env.world.agents["battery"]
    assert np.all(battery >= -1e-9) and np.all(battery <= np.asarray(env.config.b_max))
    # every robot, or with robots that fail and join: the working ones and those just stopped
    assert set(env.agents) <= set(observations) == set(infos) <= set(env.possible_agents)
    for agent, obs in observations.items():
        assert env.observation_space(agent).contains(obs)
        assert math.isfinite(infos[agent]["cost"])
        assert infos[agent]["dirt"] == dirt[REMAINING]
        assert infos[agent]["tick"] == env.tick
    assert env.state_space.contains(env.state())


def check_env(kwargs: dict[str, Any], seed: Any, steps: int, actions_seed: int) -> None:
    """The property of ``parallel_env``: reset and a few legal steps conserve dirt, or an error."""
    env = _quietly(lambda: ccpp_env.parallel_env(**kwargs), "parallel_env")
    if env is None:
        return
    reset = _quietly(lambda: env.reset(seed=seed), "reset")
    if reset is None:
        return
    observations, infos = reset
    _check_env_state(env, observations, infos)
    rng = np.random.default_rng(actions_seed)
    tick = env.tick
    for _ in range(steps):
        if not env.agents:
            break
        actions = _legal_actions(rng, {a: infos[a]["action_mask"] for a in env.agents})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            observations, rewards, terminations, truncations, infos = env.step(actions)
        _check_env_state(env, observations, infos)
        # finite, even for a huge price (energy_weight=1e308) or a subnormal D_req
        assert all(math.isfinite(r) for r in rewards.values())
        assert not any(terminations.values()) or env.config.has_events
        assert env.tick >= tick
        tick = env.tick
        assert tick <= env.max_ticks
        if any(truncations.values()):
            assert not env.agents
    if env.render_mode is not None:
        frame = env.render()
        assert isinstance(frame, str if env.render_mode == "ansi" else np.ndarray)


@settings(max_examples=250, **DETERMINISTIC)
@given(env_keywords(), ENV_SEEDS, st.integers(0, 6), st.integers(0, 2**32 - 1))
def test_parallel_env_steps_with_dirt_conserved_or_raises_value_or_type_error(
    kwargs, seed, steps, actions_seed
):
    check_env(kwargs, seed, steps, actions_seed)


# ---------------------------------------------------------------------------- parse_map

HEADER_LINES = st.sampled_from(
    [
        "name: m",
        "name:",
        "description: a map",
        "d_req: 5",
        "d_req: none",
        "d_req: nan",
        "d_req: -1",
        "d_req: 1e400",
        "base_p: 0.5",
        "base_p: 2",
        "base_p: x",
        "legend: x=0.1",
        "legend: x=0.1 y=2",
        "legend: xy=1",
        "legend: #=0.1",
        "legend: x=nan",
        "# a comment",
        "",
        "nokey",
        "name: a\u2028b",
        "d_req: 5\x0c",
    ]
)
MAP_TEXT = rarely(
    tiny_maps()
    | st.builds(
        lambda header, grid: "\n".join(header) + "\n---\n" + grid,
        st.lists(HEADER_LINES, max_size=4),
        tiny_maps(),
    ),
    st.text(alphabet="#B.xyg r\n\r\t\f\v-:\u2028\u00e9\x00", max_size=30) | st.text(max_size=20),
    one_in=3,
)


def check_parse(text: Any, kwargs: dict[str, Any]) -> None:
    """The property of ``parse_map``: a valid GridMap that reads back the same, or an error."""
    grid = _quietly(lambda: parse_map(text, **kwargs), "parse_map")
    if grid is None:
        return
    assert isinstance(grid, GridMap)
    assert grid.rows[grid.base[0]][grid.base[1]] == "B"
    assert grid.p_grid.shape == grid.floor.shape == (grid.height, grid.width)
    assert np.all((grid.p_grid >= 0) & (grid.p_grid <= 1)) and grid.n_nodes >= 2
    assert grid.d_req is None or (math.isfinite(grid.d_req) and grid.d_req > 0)
    legend = {
        c: float(p)
        for row, ps in zip(grid.rows, grid.p_grid, strict=True)
        for c, p in zip(row, ps, strict=True)
        if c not in "#B"
    }
    again = parse_map(
        grid.to_ascii(), name=grid.name, legend=legend, d_req=grid.d_req, base_p=grid.base_p
    )
    assert again.rows == grid.rows and np.array_equal(again.p_grid, grid.p_grid)


PARSE_KEYWORDS = st.fixed_dictionaries(
    {},
    optional={
        "name": rarely(st.text(min_size=1, max_size=3), JUNK | st.just("")),
        "legend": rarely(st.just(DIRTY_LEGEND), LEGENDS, one_in=3),
        "d_req": rarely(st.none() | floats(1e-3, 1e4), JUNK),
        "base_p": rarely(st.none() | floats(0, 1), JUNK),
    },
)


@settings(max_examples=800, **DETERMINISTIC)
@given(rarely(MAP_TEXT, JUNK), PARSE_KEYWORDS)
def test_parse_map_returns_a_map_or_raises_value_or_type_error(text, kwargs):
    check_parse(text, kwargs)


# ---------------------------------------------------------------------------- regressions
# Each pins one example the properties found (before the fix: the exception in the comment).

TINY = {"map_str": "B.x\n.x.", "legend": {"x": 0.3}, "ticks": 10, "n_agents": 2}


@pytest.mark.parametrize(
    "option",
    [
        "t_check",
        "t_wait",
        "window",
        "n_g",
        "n_rep",
        "d_th",
        "n_range",
        "release_gap",
        "max_rest",
        "min_visited",
        "repair_time",
        "n_agents",
        "ticks",
    ],
)
def test_an_integer_beyond_what_the_core_holds_raises_value_error_naming_it(option):
    # was OverflowError: Python int too large to convert to C long (numba's int64)
    with pytest.raises(
        ValueError,
        match=rf"{option}={2**63} is not valid; it must be an "
        r"integer in \[\d, 4,611,686,018,427,387,904\]",
    ):
        ccpp_env.run_trial(**{**TINY, option: 2**63})


@pytest.mark.parametrize("option", ["failure_schedule", "join_schedule"])
def test_a_schedule_tick_beyond_what_the_core_holds_raises_value_error(option):
    with pytest.raises(ValueError, match=rf"{option}\[0\] tick={2**64} is not valid"):
        ccpp_env.run_trial(**{**TINY, option: [(0, 2**64)]})


@pytest.mark.parametrize("option", ["b_max", "b_cons", "k_charge", "q_init", "d_req", "epsilon"])
def test_an_int_beyond_the_float_range_raises_value_error_naming_it(option):
    # was OverflowError: int too large to convert to float (in math.isfinite)
    with pytest.raises(ValueError, match=rf"{option}=1000+ is not valid; it must be a finite"):
        ccpp_env.run_trial(**{**TINY, option: 10**400})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"d_req": 10**400}, "d_req must be a positive finite number or None, got 1000"),
        ({"base_p": 10**400}, "base_p must be a finite float in"),
        ({"legend": {"x": 10**400}}, r"legend\['x'\] must be a finite float in"),
    ],
)
def test_parse_map_refuses_an_int_beyond_the_float_range(kwargs, match):
    # was OverflowError: int too large to convert to float
    with pytest.raises(ValueError, match=match):
        parse_map("B.x", **{"legend": {"x": 0.1}, **kwargs})


@pytest.mark.parametrize("legend", [[("x", 0.1)], "x=0.1", 0, 0.5])
def test_a_legend_that_is_not_a_mapping_raises_type_error_naming_it(legend):
    # was TypeError: 'list' object is not a mapping; a falsy 0 was taken for no legend
    with pytest.raises(TypeError, match=r"legend=.* is not valid; give a mapping of symbol"):
        parse_map("B..", legend=legend)
    with pytest.raises(TypeError, match=r"legend=.* is not valid"):
        ccpp_env.run_trial(map_str="B..", legend=legend, ticks=10)


def test_map_options_with_a_name_that_is_not_a_str_raises_type_error_naming_them():
    # was TypeError: keywords must be strings
    with pytest.raises(TypeError, match=r"map_options=\{1: 2\} is not valid"):
        ccpp_env.run_trial("b", ticks=10, map_options={1: 2})


def test_a_warmup_past_the_start_of_the_last_window_raises_value_error():
    # was a RuntimeWarning (mean of an empty slice) and D_mean = C_mean = NaN
    with pytest.raises(ValueError, match="warmup=5 is not valid with ticks=10 and window=100"):
        ccpp_env.run_trial(**TINY, warmup=5)
    with pytest.raises(ValueError, match=r"warmup=201 .* the last starts at tick 200"):
        ccpp_env.run_trial(**{**TINY, "ticks": 250}, warmup=201)
    result = ccpp_env.run_trial(**{**TINY, "ticks": 250}, warmup=200)
    assert math.isfinite(result.D_mean) and len(result.D[result.measured]) == 1


def test_default_warmup_leaves_a_window_to_measure():
    assert [default_warmup(t) for t in (10, 100, 101, 1000, 10**6)] == [0, 0, 10, 100, 50_000]
    assert default_warmup(1500, window=1000) == 150 and default_warmup(900, window=1000) == 0


@pytest.mark.parametrize("option", ["record_checks", "progress"])
@pytest.mark.parametrize("value", [1, "yes", None, np.bool_(True)])
def test_run_trial_flags_must_be_bools(option, value):
    # was accepted: any truthy value switched the flag on
    with pytest.raises(ValueError, match=rf"{option}=.* is not valid; use True or False"):
        ccpp_env.run_trial(**TINY, **{option: value})


@pytest.mark.parametrize(
    ("battery", "match"),
    [
        ({"k_charge": 1e308}, r"a full charge takes k_charge \* b_max = inf ticks"),
        ({"b_max": 1e308}, r"a full battery lasts b_max / b_cons = 3.33e\+307 ticks"),
        ({"b_cons": 5e-324}, r"a full battery lasts b_max / b_cons = inf ticks"),
        ({"b_max": [100.0, 1e30]}, r"\(robot 1\) are not valid together"),
    ],
)
def test_a_battery_beyond_the_tick_counter_raises_value_error(battery, match):
    # was ZeroDivisionError in result.saving (C_ref = 0) and in the env's constrained reward,
    # and OverflowError (cannot convert float infinity to integer) in the tours planner
    with pytest.raises(ValueError, match=match):
        ccpp_env.run_trial(**TINY, **battery)
    with pytest.raises(ValueError, match=match):
        ccpp_env.run_trial(**TINY, **battery, strategy="tours", d_req=5.0)
    with pytest.raises(ValueError, match=match):
        ccpp_env.parallel_env(**TINY_ENV, **battery, reward="constrained", d_req=5.0)


TINY_ENV = {"map_str": "B.x\n.x.", "legend": {"x": 0.3}, "n_agents": 2, "max_cycles": 5}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (
            {"max_cycles": 2**64},
            r"max_cycles=18446744073709551616 is not valid; it must be an "
            r"integer in \[1, 4,611,686,018,427,387,904\]",
        ),
        ({"start": "warm", "warm_ticks": 2**64}, "warm_ticks=18446744073709551616 is not valid"),
        (
            {"start": "warm", "warm_ticks": 2**62, "max_cycles": 1},
            r"warm_ticks=4,611,686,018,427,387,904 is not valid with max_cycles=1",
        ),
        (
            {"start": "warm", "warm_ticks": 2**62, "action_mode": "strategy"},
            r"warm_ticks=4,611,686,018,427,387,904 is not valid with max_ticks=None",
        ),
    ],
)
def test_env_ticks_beyond_the_clock_raise_value_error(kwargs, match):
    # was ValueError (numba's "Int value is too large") for max_cycles, a numba TypingError for
    # warm_ticks=2**64, and a warm-up of 2**63 ticks (numba's uint64) that never ended
    with pytest.raises(ValueError, match=match):
        ccpp_env.parallel_env(**{**TINY_ENV, **kwargs})


# ---------------------------------------------------------------------------- a subnormal D_req
# D_t / D_req overflows to inf: the observation's x / (1 + x) was NaN, and so was the dirt
# reward (its requirement penalty 0 times the excess inf).


def test_squash_maps_inf_to_its_limit_one():
    assert (_squash(0.0), _squash(3.0), _squash(1e308), _squash(math.inf)) == (0.0, 0.75, 1.0, 1.0)


def test_observation_with_a_subnormal_d_req_stays_in_its_space():
    env = ccpp_env.parallel_env(**TINY_ENV, d_req=5e-324, flat_observation=True)
    observations, infos = env.reset(seed=0)
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(4):  # robots that move see EL > 0: x = m EV / D_req = inf
        actions = _legal_actions(rng, {a: infos[a]["action_mask"] for a in env.agents})
        observations, _, _, _, infos = env.step(actions)
        assert all(env.observation_space(a).contains(o) for a, o in observations.items())
        seen |= {float(o[Scalar.REQUIREMENT]) for o in observations.values()}
    assert seen == {1.0}  # x = m EV / D_req = inf, squashed to its limit 1 (was NaN)


def test_dirt_reward_with_a_subnormal_d_req_is_the_dirt_vacuumed():
    env = ccpp_env.parallel_env(**TINY_ENV, d_req=5e-324, reward="dirt")
    _, infos = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(4):
        actions = _legal_actions(rng, {a: infos[a]["action_mask"] for a in env.agents})
        _, rewards, _, _, infos = env.step(actions)
        vacuumed = env.copy.episode.control.gains[:, Gain.DIRT].tolist()
        assert rewards == dict(zip(env.possible_agents, vacuumed, strict=True))


@pytest.mark.parametrize("team_reward", [False, True])
def test_paper_reward_and_cost_with_a_subnormal_d_req_are_the_largest_float(team_reward):
    env = ccpp_env.parallel_env(**TINY_ENV, d_req=5e-324, team_reward=team_reward)
    env.reset(seed=0)
    dirty = 0
    for _ in range(4):
        _, rewards, _, _, infos = env.step({})
        if infos["robot_0"]["dirt"] > 0:  # excess D_t / D_req - 1 = inf
            dirty += 1
            assert rewards == {"robot_0": -FLOAT_MAX, "robot_1": -FLOAT_MAX}
            assert infos["robot_0"]["cost"] == FLOAT_MAX == sys.float_info.max
    assert dirty > 0


def test_a_huge_half_size_raises_value_error_not_memory_error():
    # was MemoryError: layouts._int had no maximum
    message = (r"half_size=100000 is not valid; it must be an int in \[1, 1000\] \(a grid of at "
               r"most 2001 x 2001 nodes\)")  # fmt: skip
    for name in MAP_NAMES:
        with pytest.raises(ValueError, match=message):
            ccpp_env.get_map(name, half_size=10**5)
    assert (_half_size(1), _half_size(MAX_HALF_SIZE)) == (1, 1000)
    with pytest.raises(ValueError, match=r"half_size=1001 is not valid"):
        _half_size(1001)


def test_tours_with_a_huge_d_req_runs():
    # was ZeroDivisionError (a cursor's speed 0) and NaN (inf / inf) in tours._robots_needed;
    # the periods are capped at MAX_PERIOD, so a larger D_req plans as 1e20 does
    for map_str in ("B.x\n.x.", "xxxx\nxBxx\nxxxx"):
        huge, large = (
            ccpp_env.run_trial(**{**TINY, "map_str": map_str}, strategy="tours", d_req=d_req)
            for d_req in (1e308, 1e20)
        )
        np.testing.assert_array_equal(huge.D, large.D)
        np.testing.assert_array_equal(huge.C, large.C)
