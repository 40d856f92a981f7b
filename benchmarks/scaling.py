"""Ticks per second against map size and fleet size: growth exponents, memory, size limits.

Usage::

    python benchmarks/scaling.py                # the full benchmark (about 4-8 minutes)
    python benchmarks/scaling.py --quick true   # tiny maps and fleets (seconds; the smoke test)

**Maps.** Open rectangles of side 51 .. 501, base in the middle, no walls (so d is the
Manhattan distance and no distance table is built): floor '.' (P = 1e-6) with a gray node
(P = 1e-4) on every fifth row and column (4% of the nodes), and clean floor (P = 0) beyond
half a battery's range B_max / (2 B_cons) = 450 from the base, so every dirty node can be
cleaned (only the 501 map has such corners). The maps carry no D_req: the paper's
calibration rule (``docs/model.md``: usual behaviour gives D near 0.8 D_req) derives it as
D_req = D_usual / 0.8, with D_usual the mean D of amtds-esc usual over its timed ticks at the
same map and fleet, which is always measured first (its row shows the D_req it gives).
The walled sweep (``--walled-sides``) adds rooms of 50 x 50 nodes to the same maps: a wall
on every 50th row and column (25 from the base), each with a door of three cells in the
middle of every room's side. Up to ``MAX_TABLE_NODES`` nodes (side 179) the distances come
from an m x m table; a larger map keeps distance fields (``ccpp_env.core.fields``), and the
note says how many breadth-first searches filled them.

**Points.** The map sweep (``--sides`` at ``--side-fleet`` robots), the fleet sweep
(``--fleets`` on the ``--fleet-side`` map), the largest map with the largest fleet and the
walled sweep (``--walled-sides`` at ``--side-fleet`` robots). Each
point (map, fleet, strategy/regime) runs in a fresh subprocess: a tiny trial loads (or
compiles) the numba kernels, then the map is parsed and the ``Simulation`` built ("setup s"),
then a burn-in of whole battery cycles ((1 + k_charge B_cons) B_max / B_cons = 3,600 ticks; at
least one, and at least 12 m / n ticks, about three times the fleet's coverage time), then
whole cycles are timed one by one (``--seconds`` per point, ``--min-cycles`` to
``--max-cycles``). ticks/s is one cycle over the best (shortest) cycle time, as
``benchmarks/speed.py`` reports the best of its repeats: other processes on a shared machine
only ever slow a cycle down.

**Memory.** "held MB": the ``nbytes`` of every array the ``Static`` and the ``Episode`` hold
(each array once), numpy's and numba's alike: what is allocated, touched or not (np.zeros
commits pages at the first write). "robot x node MB": the arrays among them with both a robot
and a node axis. "RSS +MB": the growth of the subprocess's peak resident set
(``resource.getrusage``, ``ru_maxrss``) from after the warm-up to after the timed ticks,
temporaries of the setup included. tracemalloc is not used: it misses numba's allocations.

**Fits.** Least squares on log-log: us/tick ~ nodes^a over the map sweep, us/tick ~ robots^b
over the fleet sweep, us/tick ~ nodes^w over the walled sweep's maps with distance fields;
held bytes per node and per robot are the slopes of a straight line.

**Env.** ``ccpp_env.parallel_env(action_mode="strategy")``, every deciding robot choosing
PGS, on the ``--fleet-side`` map at ``--env-fleets`` robots and on the ``--env-sides`` maps
at ``--side-fleet`` robots: env steps/s, and the ticks/s they play.

**Limits.** Which sizes the library refuses today (``check_sizes``, ``build_graph``), checked
on the graph alone, without building an episode. Only numbers are printed.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import resource
import subprocess
import sys
import time
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ccpp_env import STRATEGIES, parse_map, run_trial
from ccpp_env.cli import args as cli_args
from ccpp_env.config import REGIMES, ModelConfig

#: The paper's calibration: usual behaviour gives D of about this share of D_req.
USUAL_SHARE = 0.8
#: The strategy and regime whose D gives each point's D_req (always measured first).
CALIBRATION = ("amtds-esc", "usual")


@dataclass(frozen=True)
class Args:
    """Options of the benchmark (each field is a ``--field-name`` option)."""

    sides: str = "51,101,201,351,501"
    """comma-separated map sides of the map sweep (odd: the base in the middle)"""
    side_fleet: int = 20
    """robots on every map of the map sweep"""
    fleets: str = "10,20,50,100,200,500"
    """comma-separated fleets of the fleet sweep"""
    fleet_side: int = 201
    """map side of the fleet sweep"""
    largest: bool = True
    """also measure the largest side with the largest fleet"""
    walled_sides: str = "101,201,351,501"
    """comma-separated map sides of the walled sweep at --side-fleet robots (empty: none)"""
    strategies: str = "amtds-esc/usual,amtds-esc/both,pgs/usual,rs/usual,tours/usual"
    """comma-separated strategy/regime pairs"""
    seconds: float = 1.0
    """timed seconds per point (whole battery cycles, within --min-cycles..--max-cycles)"""
    min_cycles: int = 2
    """fewest battery cycles timed per point"""
    max_cycles: int = 30
    """most battery cycles timed per point"""
    env_fleets: str = "10,50,200,500"
    """comma-separated fleets of the env measurement on the --fleet-side map (empty: none)"""
    env_sides: str = "101,501"
    """comma-separated map sides of the env measurement at --side-fleet robots (empty: none)"""
    env_seconds: float = 1.0
    """timed seconds per env point"""
    seed: int = 0
    """seed of every run"""
    quick: bool = False
    """tiny maps, fleets and budgets (seconds in all; the smoke test)"""
    worker: str = ""
    """internal: measure the one point given as JSON and print the result as JSON"""


#: The options ``--quick`` changes (those left at their defaults).
QUICK: dict[str, Any] = {
    "sides": "21,31",
    "side_fleet": 3,
    "fleets": "2,4",
    "fleet_side": 21,
    "walled_sides": "61",
    "seconds": 0.01,
    "min_cycles": 1,
    "max_cycles": 1,
    "env_fleets": "2",
    "env_sides": "",
    "env_seconds": 0.05,
}


def numbers(text: str) -> list[int]:
    """The integers of a comma-separated list ('' is none)."""
    return [int(x) for x in text.split(",") if x.strip()]


def strategy_pairs(text: str) -> list[tuple[str, str]]:
    """The (strategy, regime) pairs of ``--strategies``."""
    pairs = []
    for item in text.split(","):
        strategy, _, regime = item.strip().partition("/")
        pairs.append((strategy, regime or "usual"))
    return pairs


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """Build ``Args`` from the command line; ``--quick`` swaps in the tiny sizes."""
    args = cli_args.parse_args(Args, argv, description=(__doc__ or "").split("\n\n")[0])
    bad = [f"{s}/{r}" for s, r in strategy_pairs(args.strategies)
           if s not in STRATEGIES or r not in REGIMES]  # fmt: skip
    sides = numbers(args.sides) + numbers(args.env_sides) + numbers(args.walled_sides)
    sides.append(args.fleet_side)
    if bad:
        message = f"--strategies: unknown {', '.join(bad)}"
    elif any(side < 3 or side % 2 == 0 for side in sides):
        message = "map sides must be odd and at least 3 (the base sits in the middle)"
    else:
        if not args.quick or args.worker:
            return args
        defaults = Args()  # --quick changes only the options left at their defaults
        tiny = {k: v for k, v in QUICK.items() if getattr(args, k) == getattr(defaults, k)}
        return dataclasses.replace(args, **tiny)
    print(f"scaling.py: error: {message}", file=sys.stderr)
    raise SystemExit(2)


# ---------------------------------------------------------------- maps and measurements


def battery_cycle(config: ModelConfig) -> int:
    """Ticks of one move-then-charge cycle of a robot: (1 + k_charge B_cons) B_max / B_cons.

    A battery given per robot counts by its largest values.
    """
    values = (config.b_max, config.b_cons, config.k_charge)
    b_max, b_cons, k_charge = (float(np.max(np.asarray(value, dtype=float))) for value in values)
    return math.ceil((1.0 + k_charge * b_cons) * b_max / b_cons)


def open_map(side: int, reach: float = 450.0) -> str:
    """An open side x side map, base in the middle (see the module docstring).

    Floor '.', a gray 'g' on every fifth row and column, clean 'o' beyond ``reach`` moves.
    """
    middle = side // 2
    rows = []
    for r in range(side):
        cells = []
        for c in range(side):
            if r == middle and c == middle:
                cells.append("B")
            elif abs(r - middle) + abs(c - middle) > reach:
                cells.append("o")
            else:
                cells.append("g" if r % 5 == 0 and c % 5 == 0 else ".")
        rows.append("".join(cells))
    return "\n".join(rows)


#: The walled sweep's rooms: a wall every ``ROOM`` rows and columns, doors of ``DOOR`` cells.
ROOM, DOOR = 50, 3


def walled_map(side: int) -> str:
    """``open_map(side)`` with rooms of ``ROOM`` x ``ROOM`` nodes (see the module docstring).

    The walls lie ``ROOM // 2`` rows and columns from the base, each with a door of ``DOOR``
    cells in the middle of every room's side; a side cut short by the map's edge that this
    leaves without a door gets one in its middle, so that every node is reachable.
    """
    middle, half_door = side // 2, DOOR // 2
    rows = [list(row) for row in open_map(side).splitlines()]
    lines = [k for k in range(side) if (k - middle) % ROOM == ROOM // 2]
    door = np.array([min(o, ROOM - o) <= half_door for o in (np.arange(side) - middle) % ROOM])
    cuts = [-1, *lines, side]
    for start, end in zip(cuts[:-1], cuts[1:], strict=True):  # a room's side: start+1..end-1
        if end - start > 1 and not door[start + 1 : end].any():
            door[(start + end) // 2] = True
    for k in lines:  # every wall has the same doors
        for j in np.flatnonzero(~door):
            rows[k][j] = rows[j][k] = "#"  # row k and column k
    return "\n".join("".join(row) for row in rows)


def held_arrays(value: Any, path: str) -> Iterator[tuple[str, np.ndarray]]:
    """(path, array) of every array inside nested (named) tuples."""
    if isinstance(value, np.ndarray):
        yield path, value
    elif isinstance(value, tuple):
        names = getattr(value, "_fields", None) or [str(k) for k in range(len(value))]
        for name, item in zip(names, value, strict=True):
            yield from held_arrays(item, f"{path}.{name}")


def memory_held(static: Any, episode: Any, n: int, m: int) -> dict[str, Any]:
    """Bytes held by the episode's arrays: all, the robot x node ones, and the largest."""
    seen: set[tuple[int, int]] = set()
    total = pairs = 0
    largest = []
    for path, array in (*held_arrays(static, "static"), *held_arrays(episode, "episode")):
        key = (array.__array_interface__["data"][0], array.nbytes)
        if key in seen:
            continue
        seen.add(key)
        total += array.nbytes
        if array.shape[:2] == (n, m):  # per robot, then per node (``World.visited``)
            pairs += array.nbytes
        dtype = f"record of {array.dtype.itemsize} B" if array.dtype.names else str(array.dtype)
        largest.append((array.nbytes, path, list(array.shape), dtype))
    largest.sort(reverse=True)
    return {"held": total, "pairs": pairs, "largest": largest[:8]}


def peak_rss() -> int:
    """The process's peak resident set in bytes (Linux reports KiB)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else 1024 * peak


def warm_up(strategy: str, regime: str) -> None:
    """Load (or compile) the kernels of ``strategy``/``regime`` on a tiny map."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_trial(map_str=open_map(11), strategy=strategy, regime=regime, ticks=200,
                  n_agents=3, d_req=1.0)  # fmt: skip


def note_of(caught: list[warnings.WarningMessage]) -> str:
    """A short note of the warnings a setup gave."""
    notes = []
    for warning in caught:
        text = str(warning.message)
        wanted = re.search(r"needs about (\d+) robots", text)
        notes.append(f"tours wants {wanted.group(1)} robots" if wanted else text[:60])
    return "; ".join(dict.fromkeys(notes))


def measure_trial(point: dict[str, Any]) -> dict[str, Any]:
    """Time one scripted-fleet point (module docstring): setup, burn-in, timed cycles."""
    from ccpp_env.simulation import Simulation

    side, n, strategy, regime = point["side"], point["robots"], point["strategy"], point["regime"]
    warm_up(strategy, regime)
    rss = peak_rss()
    start = time.perf_counter()
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=n, d_req=point["d_req"])
    walled = point.get("walled", False)
    text = walled_map(side) if walled else open_map(side)
    grid_map = parse_map(text, name=f"{'walled' if walled else 'open'}{side}")
    m = grid_map.n_nodes
    cycle = battery_cycle(config)
    burn = cycle * max(1, math.ceil(12 * m / n / cycle))
    capacity = math.ceil((burn + point["max_cycles"] * cycle) / config.window) + 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim = Simulation(grid_map, config, point["seed"], capacity)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    sim.run(burn)
    rate = burn / (time.perf_counter() - start)
    cycles = min(
        point["max_cycles"], max(point["min_cycles"], round(point["seconds"] * rate / cycle))
    )
    metrics = sim.episode.metrics
    first = int(metrics.window[0]["n_closed"])
    times = []
    for _ in range(cycles):
        start = time.perf_counter()
        sim.run(cycle)
        times.append(time.perf_counter() - start)
    last = int(metrics.window[0]["n_closed"])
    dirt = float(np.mean(metrics.D[np.arange(first, last) % capacity])) if last > first else 0.0
    note = note_of(caught)
    graph = sim.static.graph
    if walled:
        cache = graph.fields
        searched = f"fields: {cache.capacity} rows, {int(cache.searches[0]):,} searches"
        distances = f"table {m:,}^2" if graph.dist.size else searched
        if graph.open_grid:
            distances = "no wall fits"
        note = "; ".join(filter(None, (distances, note)))
    return {
        **point, "nodes": m, "ticks": cycles * cycle, "rate": cycle / min(times),
        "setup": setup, "rss": max(0, peak_rss() - rss), "D": dirt, "note": note,
        "fields": bool(graph.fields.capacity),
        **memory_held(sim.static, sim.episode, n, m),
    }  # fmt: skip


def measure_env(point: dict[str, Any]) -> dict[str, Any]:
    """Env steps/s in strategy mode, every deciding robot choosing PGS."""
    import ccpp_env
    from ccpp_env.envs import Choice

    side, n = point["side"], point["robots"]
    warm = ccpp_env.parallel_env(map_str=open_map(11), n_agents=3, action_mode="strategy")
    warm.reset(seed=0)
    warm.step({})
    rss = peak_rss()
    start = time.perf_counter()
    env = ccpp_env.parallel_env(map_str=open_map(side), n_agents=n, action_mode="strategy",
                                max_cycles=10**9)  # fmt: skip
    observations, _ = env.reset(seed=point["seed"])
    setup = time.perf_counter() - start
    pgs, noop = int(Choice.PGS), int(Choice.NOOP)

    def play(seconds: float) -> tuple[int, int, float]:
        nonlocal observations
        steps, tick, begin = 0, env.tick, time.perf_counter()
        while steps == 0 or time.perf_counter() - begin < seconds:
            actions = {a: pgs if o["action_mask"][pgs] else noop for a, o in observations.items()}
            observations, *_ = env.step(actions)
            steps += 1
        return steps, env.tick - tick, time.perf_counter() - begin

    play(point["seconds"] / 2)  # past the start, when every robot decides at once
    steps, ticks, seconds = play(point["seconds"])
    return {**point, "nodes": env.graph.p.shape[0], "steps": steps, "ticks": ticks,
            "seconds": seconds, "setup": setup, "rss": max(0, peak_rss() - rss)}  # fmt: skip


def worker(text: str) -> int:
    """Measure the point given as JSON; print the result as one JSON line."""
    point = json.loads(text)
    result = measure_env(point) if point["kind"] == "env" else measure_trial(point)
    print(json.dumps(result))
    return 0


def run_point(point: dict[str, Any]) -> dict[str, Any]:
    """``point`` measured in a fresh subprocess; on failure, the error as ``error``."""
    done = subprocess.run(
        [sys.executable, __file__, "--worker", json.dumps(point)],
        capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        return {**point, "error": lines[-1] if lines else f"exit {done.returncode}"}
    return {**point, **json.loads(done.stdout.splitlines()[-1])}


# ---------------------------------------------------------------- tables

MB = 2**20
TRIAL_HEADER = (
    "| sweep | side | nodes | robots | strategy | ticks | ticks/s | us/tick | ns/robot-tick "
    "| setup s | held MB | robot x node MB | RSS +MB | D | D_req | note |"
)


def trial_row(sweep: str, r: dict[str, Any]) -> str:
    """One markdown row of a trial point."""
    name = f"{r['strategy']}/{r['regime']}"
    head = f"| {sweep} | {r['side']} | {r.get('nodes', r['side'] ** 2):,} | {r['robots']} | {name} "
    if "error" in r:
        return head + f"| - | - | - | - | - | - | - | - | - | - | failed: {r['error']} |"
    us = 1e6 / r["rate"]
    d_req = r.get("derived_d_req", r["d_req"])
    return (
        head + f"| {r['ticks']:,} | {r['rate']:.3g} | {us:.3g} | {1e3 * us / r['robots']:.3g} "
        f"| {r['setup']:.2f} | {r['held'] / MB:.1f} | {r['pairs'] / MB:.1f} "
        f"| {r['rss'] / MB:.0f} | {r['D']:.4g} | {'-' if d_req is None else f'{d_req:.4g}'} "
        f"| {r['note']} |"
    )


#: A point's results key: (side, robots, strategy, regime, walled).
Key = tuple[int, int, str, str, bool]


def fit(xs: Sequence[float], ys: Sequence[float], log: bool = True) -> float:
    """The least-squares slope of ys on xs (of their logarithms with ``log``); NaN if < 2."""
    if len(xs) < 2:
        return math.nan
    x, y = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    if log:
        x, y = np.log(x), np.log(y)
    return float(np.polyfit(x, y, 1)[0])


def print_fits(args: Args, results: dict[Key, dict[str, Any]]) -> None:
    """The growth exponents and the memory slopes of every strategy."""
    sides, fleets, walled = numbers(args.sides), numbers(args.fleets), numbers(args.walled_sides)
    print(
        f"\n| strategy | a: us/tick ~ nodes^a ({args.side_fleet} robots) "
        f"| b: us/tick ~ robots^b (side {args.fleet_side}) "
        f"| w: us/tick ~ nodes^w (walled, fields, {args.side_fleet} robots) "
        f"| held bytes per node ({args.side_fleet} robots) "
        f"| held bytes per robot ({args.fleet_side**2:,} nodes) | robot x node bytes per pair |"
    )
    print("|---|---|---|---|---|---|---|")
    for strategy, regime in strategy_pairs(args.strategies):
        by_side = [results.get((s, args.side_fleet, strategy, regime, False)) for s in sides]
        by_fleet = [results.get((args.fleet_side, n, strategy, regime, False)) for n in fleets]
        by_walls = [results.get((s, args.side_fleet, strategy, regime, True)) for s in walled]
        ok_side = [r for r in by_side if r and "error" not in r]
        ok_fleet = [r for r in by_fleet if r and "error" not in r]
        ok_walls = [r for r in by_walls if r and "error" not in r and r["fields"]]
        a = fit([r["nodes"] for r in ok_side], [1 / r["rate"] for r in ok_side])
        b = fit([r["robots"] for r in ok_fleet], [1 / r["rate"] for r in ok_fleet])
        w = fit([r["nodes"] for r in ok_walls], [1 / r["rate"] for r in ok_walls])
        per_node = fit([r["nodes"] for r in ok_side], [r["held"] for r in ok_side], log=False)
        per_robot = fit([r["robots"] for r in ok_fleet], [r["held"] for r in ok_fleet], log=False)
        pair = [r["pairs"] / (r["robots"] * r["nodes"]) for r in ok_side + ok_fleet]
        print(
            f"| {strategy}/{regime} | {a:.2f} | {b:.2f} | {w:.2f} | {per_node:,.0f} "
            f"| {per_robot:,.0f} "
            f"| {max(pair, default=math.nan):.2f} |"
        )


def print_largest(result: dict[str, Any] | None) -> None:
    """The largest arrays of the largest point."""
    if not result or "error" in result:
        return
    print(
        f"\nlargest arrays at side {result['side']}, {result['robots']} robots, "
        f"{result['strategy']}/{result['regime']}:\n"
    )
    print("| array | shape | dtype | MB |\n|---|---|---|---|")
    for nbytes, path, shape, dtype in result["largest"]:
        print(f"| {path} | {tuple(shape)} | {dtype} | {nbytes / MB:.1f} |")


def print_env(args: Args) -> None:
    """Env steps/s in strategy mode."""
    points = [(args.fleet_side, n) for n in numbers(args.env_fleets)]
    points += [(s, args.side_fleet) for s in numbers(args.env_sides)]
    if not points:
        return
    print("\nPettingZoo env, action_mode='strategy', deciding robots choose PGS:\n")
    print("| side | nodes | robots | steps | steps/s | ticks/step | ticks/s | us/step "
          "| setup s | RSS +MB |\n|---|---|---|---|---|---|---|---|---|---|")  # fmt: skip
    for side, n in dict.fromkeys(points):
        point = {"kind": "env", "side": side, "robots": n, "seconds": args.env_seconds,
                 "seed": args.seed}  # fmt: skip
        r = run_point(point)
        if "error" in r:
            print(f"| {side} | {side**2:,} | {n} | failed: {r['error']} |||||||")
            continue
        print(
            f"| {side} | {r['nodes']:,} | {n} | {r['steps']} | {r['steps'] / r['seconds']:.3g} "
            f"| {r['ticks'] / r['steps']:.2f} | {r['ticks'] / r['seconds']:.3g} "
            f"| {1e6 * r['seconds'] / r['steps']:.3g} | {r['setup']:.2f} | {r['rss'] / MB:.0f} |",
            flush=True,
        )


def limit_floor(side: int, kind: str) -> np.ndarray:
    """The floor of a limit case: ``open``, ``walled`` (a wall border) or ``serpentine``.

    The serpentine's walls fill every other row but one cell, at alternate ends: one path
    that winds through the whole map, its middle node ``side**2 / 4`` moves from its ends.
    """
    floor = np.ones((side, side), dtype=bool)
    if kind == "walled":
        floor[[0, -1], :] = floor[:, [0, -1]] = False
    elif kind == "serpentine":
        floor[1::2, :] = False
        floor[1::4, -1] = floor[3::4, 0] = True
    return floor


def limit_cases() -> list[tuple[str, int, int, str]]:
    """(map, nodes, robots, verdict) of the sizes the library accepts or refuses today."""
    from ccpp_env.core.graph import MAX_TABLE_NODES, build_graph
    from ccpp_env.simulation import MAX_ROBOT_NODES, check_sizes

    cases = []
    for side, kind, n in ((501, "open", 500), (501, "open", 1594), (1001, "open", 500),
                          (179, "walled", 20), (181, "walled", 20), (501, "walled", 500),
                          (2001, "walled", 20), (501, "serpentine", 20)):  # fmt: skip
        floor = limit_floor(side, kind)
        m = int(floor.sum())
        names = {"open": "open", "walled": "with a wall border",
                 "serpentine": "serpentine (one winding path)"}  # fmt: skip
        name = f"{side} x {side} {names[kind]}"
        if kind == "walled" and m <= MAX_TABLE_NODES:  # accepted, but the table is not built
            verdict = (f"accepted (not built here): an m x m int16 distance table of "
                       f"{2 * m * m / 2**30:.2f} GiB, {m:,} breadth-first searches")  # fmt: skip
        else:
            try:
                base = (side // 2, side // 2) if kind != "serpentine" else (side // 2, 0)
                graph = build_graph(floor, np.where(floor, 1e-6, 0.0), base, robots=n)
                with warnings.catch_warnings():  # of floor beyond a battery's range
                    warnings.simplefilter("ignore")
                    check_sizes(graph, ModelConfig(n_agents=n))
                verdict = (f"accepted: robot x node arrays {5 * n * m / 2**30:.2f} GiB "
                           f"(at most {MAX_ROBOT_NODES // m:,} robots)")  # fmt: skip
                cache = graph.fields
                if cache.capacity:
                    rows = f"{cache.capacity} rows of {2 * m / MB:.2f} MB"
                    verdict += f"; distance fields: {rows} ({cache.rows.nbytes / MB:.0f} MB)"
            except ValueError as error:
                verdict = f"refused: {error}"
        cases.append((name, m, n, verdict))
    return cases


def measure(args: Args) -> dict[Key, dict[str, Any]]:
    """Measure and print every trial point; return the results by ``Key``."""
    sweeps = [("nodes", s, args.side_fleet, False) for s in numbers(args.sides)]
    sweeps += [("robots", args.fleet_side, n, False) for n in numbers(args.fleets)]
    if args.largest and args.sides and args.fleets:
        sweeps.append(("largest", max(numbers(args.sides)), max(numbers(args.fleets)), False))
    sweeps += [("walled", s, args.side_fleet, True) for s in numbers(args.walled_sides)]
    pairs = strategy_pairs(args.strategies)
    results: dict[Key, dict[str, Any]] = {}
    print(TRIAL_HEADER)
    print("|" + "---|" * (TRIAL_HEADER.count("|") - 1))
    for sweep, side, n, walled in sweeps:
        base = {"kind": "trial", "side": side, "robots": n, "seed": args.seed,
                "seconds": args.seconds, "min_cycles": args.min_cycles,
                "max_cycles": args.max_cycles, "walled": walled}  # fmt: skip
        key: Key = (side, n, *CALIBRATION, walled)
        if key not in results:
            calibration = run_point({**base, "strategy": CALIBRATION[0],
                                     "regime": CALIBRATION[1], "d_req": None})  # fmt: skip
            usual = calibration.get("D", 0.0)
            calibration["derived_d_req"] = max(usual / USUAL_SHARE, 1.0)
            results[key] = calibration
        d_req = results[key]["derived_d_req"]
        for strategy, regime in pairs:
            key = (side, n, strategy, regime, walled)
            if key not in results:
                results[key] = run_point({**base, "strategy": strategy, "regime": regime,
                                          "d_req": d_req})  # fmt: skip
            print(trial_row(sweep, results[key]), flush=True)
    return results


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.worker:
        return worker(args.worker)
    start = time.perf_counter()
    print(f"scripted fleets (best of whole battery cycles; D_req = D of "
          f"{'/'.join(CALIBRATION)} / {USUAL_SHARE}):\n")  # fmt: skip
    results = measure(args)
    print_fits(args, results)
    sides, fleets = numbers(args.sides), numbers(args.fleets)
    if sides and fleets:
        pair = strategy_pairs(args.strategies)[0]
        print_largest(results.get((max(sides), max(fleets) if args.largest else args.side_fleet,
                                   *pair, False)))  # fmt: skip
    print_env(args)
    print("\nsizes the library accepts and refuses today:\n")
    print("| map | nodes | robots | verdict |\n|---|---|---|---|")
    for name, m, n, verdict in limit_cases():
        print(f"| {name} | {m:,} | {n} | {verdict} |")
    print(f"\ntotal {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
