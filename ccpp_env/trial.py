"""``run_trial``: one seeded run of the paper's scripted agents, the package's public contract."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ccpp_env.checks import MAX_INTEGER, check_bool, check_int
from ccpp_env.config import STRATEGIES, ModelConfig
from ccpp_env.core.dirt import ARRIVED, REMAINING, VACUUMED
from ccpp_env.maps import GridMap, MapSpec, resolve_map
from ccpp_env.planning.codes import Stat
from ccpp_env.simulation import Simulation

#: Target decision strategies in the order of the AMTDS Q-table and selection counts.
TARGET_STRATEGIES = ("r", "pgs", "rs", "bnps")

#: Ticks per jitted call when a progress bar is shown.
_CHUNK = 10_000
#: The burn-in of a 500,000-tick trial; shorter trials skip their first tenth.
WARMUP_TICKS = 50_000


def measured_windows(warmup: int, window: int) -> slice:
    """The windows after a burn-in of ``warmup`` ticks: those that start at or after it."""
    return slice(-(-warmup // window), None)


def last_fifth(n_windows: int) -> slice:
    """The last fifth of ``n_windows`` windows (at least one)."""
    return slice(n_windows - max(1, n_windows // 5), None)


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    """The mean over seeds and its standard error (NaN with one value)."""
    array = np.asarray(values, dtype=float)
    se = float(array.std(ddof=1) / math.sqrt(array.size)) if array.size > 1 else math.nan
    return float(array.mean()), se


def default_warmup(ticks: int, window: int = 100) -> int:
    """The burn-in stated next to every mean: 50,000 ticks, or a tenth of a shorter trial.

    At most the start of the last ``window``: the means need a window after the burn-in (a
    trial of one window has none).
    """
    return min(WARMUP_TICKS, ticks // 10, (math.ceil(ticks / window) - 1) * window)


@dataclass(frozen=True, eq=False)
class TrialResult:
    """The measures of one trial.

    Attributes:
        D: (windows,) D per window, eq. (7): mean total dirt sum_v L_t(v) over the window.
        C: (windows,) C per window, eq. (8): mean fleet energy per tick over the window.
        dirt_arrived: pieces of dirt that appeared during the trial.
        dirt_vacuumed: pieces the agents cleaned.
        dirt_remaining: pieces on the floor at the end (arrived = vacuumed + remaining).
        energy: the fleet's total energy, sum over t and i of E_t(i).
        selections: per target strategy (``r``, ``pgs``, ``rs``, ``bnps``), the trips whose
            target it chose, summed over agents (for AMTDS: how often each was selected).
        actions: fleet totals of ``trips``, ``forced_home``, ``returns``, ``waits``, ``docks``,
            ``rest_ticks`` and ``charges``.
        q: (n_agents, 4) final Q(s) of AMTDS (zeros for single strategies).
        config: the model parameters used.
        map_name: the map's name.
        seed: the seed.
        ticks: ticks played.
        d_req: the requirement D_req in force (None for a map without one in the usual regime).
        theta: (n_agents,) each agent's final BNPS threshold (NaN where never set).
        warmup: the burn-in in ticks: ``D_mean``, ``C_mean``, ``met_share`` and ``saving``
            are over the windows that start after it (``D`` and ``C`` stay whole).
        checks: with ``record_checks``, one ``CHECK_DTYPE`` record per energy-saving test
            (``ccpp_env.diagnostics`` summarises them); else None.
        seconds: wall-clock time of the simulation (compilation excluded).
    """

    D: np.ndarray
    C: np.ndarray
    dirt_arrived: int
    dirt_vacuumed: int
    dirt_remaining: int
    energy: float
    selections: Mapping[str, int]
    actions: Mapping[str, int]
    q: np.ndarray
    config: ModelConfig
    map_name: str
    seed: int
    ticks: int
    d_req: float | None
    theta: np.ndarray
    warmup: int
    checks: np.ndarray | None = field(compare=False)
    seconds: float = field(compare=False)

    def __eq__(self, other: object) -> bool:
        """Equal measures, counts, Q values and settings (the wall-clock time aside)."""
        if not isinstance(other, TrialResult):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name), equal_nan=True)
            if isinstance(getattr(self, f.name), np.ndarray)
            else getattr(self, f.name) == getattr(other, f.name)
            for f in fields(self)
            if f.compare
        )

    __hash__ = None  # type: ignore[assignment]  # mutable arrays inside

    @property
    def measured(self) -> slice:
        """The windows after the burn-in: those that start at or after ``warmup``."""
        return measured_windows(self.warmup, self.config.window)

    @property
    def D_mean(self) -> float:  # noqa: N802 - the paper's symbol
        """Mean of D over the windows after the burn-in."""
        return float(np.mean(self.D[self.measured]))

    @property
    def C_mean(self) -> float:  # noqa: N802 - the paper's symbol
        """Mean of C over the windows after the burn-in."""
        return float(np.mean(self.C[self.measured]))

    @property
    def met_share(self) -> float | None:
        """Share of the windows after the burn-in with D <= D_req (None without a D_req)."""
        if self.d_req is None:
            return None
        return float(np.mean(self.D[self.measured] <= self.d_req))

    @property
    def c_reference(self) -> float:
        """C_ref = n B_cons / (1 + k_charge B_cons): energy per tick without resting (15 here)."""
        return self.config.c_reference

    @property
    def saving(self) -> float:
        """1 - C_mean / C_ref: the share of the no-saving energy the fleet did not spend."""
        return 1.0 - self.C_mean / self.c_reference

    @property
    def tail(self) -> tuple[float, float]:
        """(D, C) means over the last fifth of the windows: they show a regime not yet settled."""
        tail = last_fifth(len(self.D))
        return float(np.mean(self.D[tail])), float(np.mean(self.C[tail]))

    def summary(self) -> str:
        """A few human-readable lines."""
        cfg = self.config
        req = ""
        if self.d_req:
            req = (f" (D_req {self.d_req:g}, D/D_req {self.D_mean / self.d_req:.3f}, met in "
                   f"{100 * (self.met_share or 0.0):.0f}% of windows)")  # fmt: skip
        tail_d, tail_c = self.tail
        lines = [
            f"map {self.map_name}  strategy {cfg.strategy}  regime {cfg.regime}"
            + (f" ({cfg.return_mode})" if cfg.regime == "return" else "")
            + f"  agents {cfg.n_agents}  ticks {self.ticks}  seed {self.seed}",
            f"after a burn-in of {self.warmup} ticks: D mean {self.D_mean:.2f}{req}",
            f"C mean {self.C_mean:.3f} (C_ref {self.c_reference:g}: saving "
            f"{100 * self.saving:.1f}%)   last fifth: D {tail_d:.2f}, C {tail_c:.3f}",
            f"dirt arrived {self.dirt_arrived}  vacuumed {self.dirt_vacuumed}  "
            f"remaining {self.dirt_remaining}   energy {self.energy:.0f}",
            "selections " + "  ".join(f"{k} {v}" for k, v in self.selections.items()),
            "actions " + "  ".join(f"{k} {v}" for k, v in self.actions.items()),
            f"simulated in {self.seconds:.2f} s",
        ]
        return "\n".join(lines)


#: The most windows a trial keeps (D and C, 16 bytes each: 0.8 GB).
MAX_WINDOWS = 50_000_000


def run_trial(
    map_name: str | GridMap | MapSpec | None = None,
    strategy: str = "amtds-esc",
    regime: str = "usual",
    ticks: int = 500_000,
    seed: int = 0,
    n_agents: int = 20,
    *,
    map_str: str | None = None,
    map_options: Mapping[str, Any] | None = None,
    legend: Mapping[str, float] | None = None,
    warmup: int = 0,
    record_checks: bool = False,
    progress: bool = False,
    **options: Any,
) -> TrialResult:
    """Run the paper's scripted agents for ``ticks`` ticks and measure D and C.

    Args:
        map_name: paper map ``a``, ``b``, ``c`` or ``d``, a ``GridMap`` (e.g. from
            ``parse_map``) or a ``MapSpec`` (e.g. a task's ``map``); None (default) is map
            ``b``, or ``map_str`` when that is given.
        strategy: ``r``, ``pgs``, ``rs``, ``bnps``, ``amtds`` or ``amtds-esc``.
        regime: ``usual``, ``return``, ``wait`` or ``both``.
        ticks: ticks to simulate (> 0).
        seed: seed of the trial's random generator (>= 0).
        n_agents: number of agents (> 0).
        map_str: an ASCII map (see ``ccpp_env.maps``) to use instead of a paper map.
        map_options: layout options of the paper map (e.g. ``{"share": 0.5}`` for map a).
        legend: extra dirt symbols of ``map_str`` and their P_v (e.g. ``{"k": 0.002}``).
        warmup: burn-in in ticks (0 <= warmup < ticks): the means are over the windows
            that start at or after it, so it may not pass the start of the last window;
            ``default_warmup(ticks)`` is the package's convention.
        record_checks: keep every Return, Wait and docking test in ``result.checks`` (a bool).
        progress: show a progress bar (tqdm) on stderr (a bool).
        **options: any other field of :class:`ccpp_env.config.ModelConfig`, e.g.
            ``return_mode="dock"`` or ``d_req=500``.

    Returns:
        The trial's measures.

    Raises:
        ValueError: for an unknown map, strategy or regime, a bad map, or a bad value.
        TypeError: for an unknown option.
    """
    check_int("ticks", ticks, maximum=MAX_INTEGER)
    check_int("seed", seed, 0)
    check_int("n_agents", n_agents)
    check_int("warmup", warmup, 0)
    check_bool("record_checks", record_checks)
    check_bool("progress", progress)
    ticks, seed, n_agents, warmup = int(ticks), int(seed), int(n_agents), int(warmup)
    if warmup >= ticks:
        raise ValueError(f"warmup={warmup} is not valid; it must be less than ticks={ticks}")
    config = ModelConfig.from_options(
        strategy=strategy, regime=regime, n_agents=n_agents, **options
    )
    last_start = (math.ceil(ticks / config.window) - 1) * config.window
    if warmup > last_start:
        raise ValueError(
            f"warmup={warmup} is not valid with ticks={ticks} and window={config.window}: the "
            f"means are over the windows that start at or after it, and the last starts at "
            f"tick {last_start}; use warmup <= {last_start}"
        )
    if config.return_mode == "dock" and config.regime != "return":
        raise ValueError(
            f"return_mode='dock' is not valid with regime={config.regime!r}: it says what a "
            "Return does, and only regime='return' has a choice ('both' always docks)"
        )
    grid_map = resolve_map(map_name, map_str, map_options, legend)
    windows = math.ceil(ticks / config.window)
    if windows > MAX_WINDOWS:
        raise ValueError(
            f"ticks={ticks:,} is not valid with window={config.window}: the trial would keep "
            f"{windows:,} windows of D and C ({16 * windows / 2**30:,.1f} GiB); at most "
            f"{MAX_WINDOWS:,} (ticks <= {MAX_WINDOWS * config.window:,}): use a longer window "
            "or split the run"
        )
    checks = 0
    if record_checks:  # at most one test per agent every min(T_wait, T_check) ticks
        checks = n_agents * (ticks // min(config.t_wait, config.t_check) + 2)
    sim = Simulation(grid_map, config, seed, windows, checks)
    sim.run(0)  # compiles (or loads) the core first, so ``seconds`` is simulation time only
    start = time.perf_counter()
    if progress:
        from tqdm import tqdm

        with tqdm(total=ticks, unit="tick", unit_scale=True, desc="ccpp run") as bar:
            done = 0
            while done < ticks:
                step = min(_CHUNK, ticks - done)
                sim.run(step)
                done += step
                bar.update(step)
    else:
        sim.run(ticks)
    sim.close()
    seconds = time.perf_counter() - start
    return _result(sim, grid_map, seed, warmup, seconds)


def _result(
    sim: Simulation, grid_map: GridMap, seed: int, warmup: int, seconds: float
) -> TrialResult:
    fleet = sim.episode.fleet
    stats = fleet.stats.sum(axis=0)
    action_columns = {
        "trips": Stat.TRIPS,
        "forced_home": Stat.FORCED_HOME,
        "returns": Stat.RETURNS,
        "waits": Stat.WAITS,
        "docks": Stat.DOCKS,
        "rest_ticks": Stat.REST_TICKS,
        "charges": Stat.CHARGES,
    }
    n_windows = int(sim.episode.metrics.window[0]["n_closed"])
    energy = float(sim.episode.metrics.C[:n_windows] @ _window_lengths(sim, n_windows))
    return TrialResult(
        D=sim.episode.metrics.D[:n_windows].copy(),
        C=sim.episode.metrics.C[:n_windows].copy(),
        dirt_arrived=int(sim.episode.dirt.counters[ARRIVED]),
        dirt_vacuumed=int(sim.episode.dirt.counters[VACUUMED]),
        dirt_remaining=int(sim.episode.dirt.counters[REMAINING]),
        energy=energy,
        selections=dict(
            zip(TARGET_STRATEGIES, map(int, fleet.selections.sum(axis=0)), strict=True)
        ),
        actions={name: int(stats[col]) for name, col in action_columns.items()},
        q=fleet.q.copy(),
        config=sim.config,
        map_name=grid_map.name,
        seed=seed,
        ticks=sim.t,
        d_req=sim.d_req,
        theta=fleet.planners["theta"].copy(),
        warmup=warmup,
        checks=_checks(sim) if sim.episode.checks.records.shape[0] else None,
        seconds=seconds,
    )


def _checks(sim: Simulation) -> np.ndarray:
    log = sim.episode.checks
    return log.records[: int(log.written[0])].copy()


def _window_lengths(sim: Simulation, n_windows: int) -> np.ndarray:
    window = sim.config.window
    lengths = np.full(n_windows, float(window))
    if n_windows and sim.t % window:
        lengths[-1] = sim.t % window
    return lengths


__all__ = [
    "STRATEGIES", "TARGET_STRATEGIES", "WARMUP_TICKS", "TrialResult", "default_warmup",
    "run_trial",
]  # fmt: skip
