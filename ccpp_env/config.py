"""The model's parameters: one frozen, validated dataclass with the paper's values as defaults.

Table 1 (target decision), Table 2 (energy saving) and Sec. 5.1 (batteries) give the numbers.
Fields marked [fix] or [recon] are the readings of ``docs/model.md``: the paper
contradicts itself there, or defers to papers we do not have; each is an option so that a
user holding the original papers can switch it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, TypeVar

from ccpp_env.checks import (
    MAX_INTEGER,
    check_bool,
    check_choice,
    check_int,
    check_number,
    normalize_numbers,
    plain_number,
)
from ccpp_env.controllers import registry
from ccpp_env.planning.codes import PathRule
from ccpp_env.planning.fleet import PlanParams

#: Strategy names of ``run_trial`` and the CLI, and their controller codes (every
#: controller's names, ``ccpp_env.controllers.registry``).
STRATEGIES = dict(registry.STRATEGIES)
#: The paper's strategies: the names of the scripted agents' controller.
PAPER_STRATEGIES = registry.unit_for_mode("strategy").names
#: The paper's behaviour regimes: no energy saving, Return, Wait, Return (docking) plus Wait.
PAPER_REGIMES = ("usual", "return", "wait", "both")
#: Every regime: the paper's, and ``release`` (a charged robot stays at the base while the
#: fleet's estimate of D_t is below (1 - release_margin) D_req; ``docs/controllers.md``).
REGIMES = (*PAPER_REGIMES, "release")
#: What the ``release`` regime estimates D_t from: the shared visit times, or the true floor.
RELEASE_ESTIMATES = ("visit_times", "true")
#: What PGS ranks nodes by: EL = P_v (t - t_visit^v) (the paper), or sqrt(P_v) (t - t_visit^v).
PGS_WEIGHTS = ("p", "sqrt_p")
RETURN_MODES = ("charge", "dock")
INITIAL_BATTERIES = ("full", "staggered")
RS_RULES = ("farthest", "nearest")
PATH_RULES = {"gpg": PathRule.GPG, "shortest": PathRule.SHORTEST}
REQUIREMENT_SCALES = ("total", "per_node")
CONTRIBUTION_TICKS = ("moving", "all")
SAMPLINGS = ("distinct", "replacement")
EL_TIMES = {"decision": 1, "tick": 0}
BNPS_UPDATES = ("every", "fallback")

#: Where a robot on a map of several bases charges: its home base, or the nearest base.
CHARGE_AT = ("home", "nearest")
#: The rules that give each robot its home base (besides a tuple of base numbers).
HOME_RULES = ("round_robin", "first")

#: A controller's options class (``Unit.options``).
_Options = TypeVar("_Options")

#: The battery fields that take one value for the fleet or one per robot.
BATTERY_FIELDS = ("b_max", "b_cons", "k_charge")

#: The allowed values of every string option (used by validation and by the command line).
CHOICES: dict[str, tuple[str, ...]] = {
    "strategy": tuple(STRATEGIES),
    "regime": REGIMES,
    "return_mode": RETURN_MODES,
    "release_estimate": RELEASE_ESTIMATES,
    "charge_at": CHARGE_AT,
    "pgs_weight": PGS_WEIGHTS,
    "initial_battery": INITIAL_BATTERIES,
    "rs_rule": RS_RULES,
    "path_rule": tuple(PATH_RULES),
    "requirement_scale": REQUIREMENT_SCALES,
    "contribution_ticks": CONTRIBUTION_TICKS,
    "rs_sample": SAMPLINGS,
    "requirement_sample": SAMPLINGS,
    "el_time": tuple(EL_TIMES),
    "bnps_update": BNPS_UPDATES,
}


@dataclass(frozen=True)
class ModelConfig:
    """Parameters of the CCPP model and the paper's agents; defaults are the paper's.

    Override with keyword arguments or ``dataclasses.replace``; every value is validated on
    construction and a bad one raises ``ValueError`` naming the field.
    """

    strategy: str = "amtds-esc"
    """Target decision: ``r``, ``pgs``, ``rs``, ``bnps``, ``amtds`` or ``amtds-esc``; or
    another controller of ``ccpp_env.controllers`` (``docs/controllers.md``)."""
    regime: str = "usual"
    """Energy saving: ``usual`` (none), ``return``, ``wait`` or ``both`` (Return docking + Wait)."""
    n_agents: int = 20
    """|A|, the number of agents (Sec. 5.1: 20)."""
    b_max: float | tuple[float, ...] = 2700.0
    """B_max, battery capacity (Sec. 5.1); a sequence of n_agents values gives each robot its
    own (a heterogeneous fleet)."""
    b_cons: float | tuple[float, ...] = 3.0
    """B_cons, battery used per tick of moving, eq. (3); one value or one per robot."""
    k_charge: float | tuple[float, ...] = 1.0
    """k_charge, ticks of charging per unit of battery, eq. (4); one value or one per robot."""
    initial_battery: str = "full"
    """[recon] ``full``: all agents start full; ``staggered``: agent i starts at B_max (n-i)/n."""
    n_g: int = 5
    """N_g, size of the PGS candidate set (Table 1)."""
    n_rep: int = 100
    """N_rep, nodes sampled by RS (Table 1)."""
    bnps_alpha: float = 0.1
    """alpha, learning rate of the BNPS threshold (Table 1)."""
    d_th: int = 15
    """d_th, radius of the BNPS neighbourhood (Table 1)."""
    epsilon: float = 0.05
    """epsilon of AMTDS's epsilon-greedy choice (Table 1)."""
    q_alpha: float = 0.1
    """alpha, learning rate of Q(s) in eq. (15) (Table 1)."""
    q_init: float = 0.0
    """[recon] Q(s) at the start."""
    n_range: int = 100
    """N_range, visited nodes sampled by the requirement estimate, eq. (9) (Table 2)."""
    d_req: float | None = None
    """D_req^{e,20}, the requirement (Table 2); None takes the map's own value."""
    t_s: int = 20
    """T_s, short window of eq. (10) (Table 2)."""
    t_l: int = 50
    """T_l, long window of eq. (10) (Table 2)."""
    t_check: int = 100
    """T_check, ticks of moving between Return checks; also the docking period (Table 2)."""
    k_return: float = 1.0 / 3.0
    """k_return, Return only when b < k_return B_max (Table 2)."""
    t_wait: int = 20
    """T_wait, ticks of one Wait (Table 2)."""
    return_mode: str = "charge"
    """[recon] after a Return: ``charge`` to full and resume, or ``dock`` (charge, then rest)."""
    rs_rule: str = "farthest"
    """[fix] RS takes the ``farthest`` sample (the text) or the ``nearest`` (eq. 6 as printed)."""
    rs_include_self: bool = False
    """[recon] whether RS sums the distance to the deciding agent itself."""
    rs_sample: str = "replacement"
    """[recon] RS draws its N_rep nodes with ``replacement`` or as ``distinct`` nodes."""
    bnps_learn_zero: bool = False
    """[recon] whether an EL of 0 may set or update the BNPS threshold (it would fix it at 0)."""
    bnps_update: str = "every"
    """[recon] BNPS's theta learns from ``every`` chosen target, or only from PGS ``fallback``s
    (the earlier reading; it locks theta at the value of the first ticks for the whole run)."""
    path_rule: str = "gpg"
    """[recon] ``gpg``: dirtiest shortest-path neighbour; ``shortest``: any shortest path."""
    requirement_scale: str = "total"
    """[fix] ``total``: met when |V| EV < D_req; ``per_node``: EV < D_req as printed."""
    requirement_sample: str = "distinct"
    """[recon] eq. (9) samples N_range ``distinct`` visited nodes or draws with ``replacement``."""
    contribution_ticks: str = "moving"
    """[fix] U_s, U_l count the agent's last ``moving`` ticks or ``all`` its last ticks."""
    update_on_forced: bool = False
    """[recon] whether a trip ended by the battery check or a Return still updates Q."""
    min_visited: int | None = None
    """[recon] distinct nodes an agent visits before any energy saving; None means N_range."""
    max_rest: int | None = None
    """Cap on continuous resting in ticks (None: no cap, as in the paper)."""
    wait_at_start: bool = False
    """[recon] whether the full battery at tick 0 counts as a charge for the Wait check."""
    el_time: str = "decision"
    """[recon] EL for tick t's plans: at the ``decision`` time t - 1, or at the ``tick`` t."""
    window: int = 100
    """Ticks per measurement window t_e - t_s of eqs. (7)-(8) (Sec. 5.1: 100)."""
    release_estimate: str = "visit_times"
    """``release``: D_t's estimate, sum_v P_v (t - t_visit^v) from the shared visit times
    (``visit_times``, unbiased, what the paper's robots know) or the true D_t (``true``)."""
    release_margin: float = 0.1
    """``release``: a charged robot stays at the base while the estimate is below
    (1 - release_margin) D_req."""
    release_gap: int = 20
    """``release``: ticks between two robots leaving the base (pooled at the base)."""
    pgs_weight: str = "p"
    """What PGS (alone, in BNPS's fallback and in AMTDS) ranks by: ``p``, EL = P_v (t - t_visit)
    (the paper), or ``sqrt_p``, sqrt(P_v) (t - t_visit): greedy on it visits nodes at rates
    proportional to sqrt(P_v), the energy bound's allocation (``docs/bounds.md``)."""
    home_bases: str | tuple[int, ...] = "round_robin"
    """On a map of several bases (``B`` cells, numbered row-major from 0), each robot's home:
    ``round_robin`` (robot i at base i mod k), ``first`` (all at base 0), or one base number
    per robot. Robots start at their home."""
    failure_schedule: tuple[tuple[int, ...], ...] = ()
    """Robots that fail: (robot, tick) stops it for good at that tick, (robot, tick, ticks)
    for that many ticks (a repair). A failed robot stands where it is and does nothing."""
    failure_rate: float = 0.0
    """Per robot and tick, the probability that a working robot fails (drawn from the run's
    generator only when above 0)."""
    repair_time: int | None = None
    """Ticks until a robot failed at random works again (None: it fails for good)."""
    join_schedule: tuple[tuple[int, int], ...] = ()
    """Robots that join mid-run: (robot, tick); the robot is absent until then and joins at
    its home base, full."""
    charge_at: str = "home"
    """``home``: a robot charges, waits and returns only at its home base; ``nearest``: at the
    base nearest to it (its home follows it: the battery check and trips home use the base
    nearest to the target, a Return the base nearest to the robot)."""
    known_p: bool = True
    """Whether the robots know every P_v (the paper). False: they estimate it from the dirt
    they vacuum, pooled over the fleet: P^_v = (F_v + kappa P_bar) / (t_visit^v + kappa),
    with F_v the dirt found on v, P_bar the fleet's mean rate and kappa ``rate_prior_ticks``
    (``ccpp_env.planning.rates``, ``docs/scenarios.md``); EL, GPG, PGS, BNPS, the energy
    saving and the env's observations read the estimate."""
    rate_prior_ticks: float = 1000.0
    """``known_p=False``: kappa, how many ticks of watching a node the prior (the fleet's
    mean rate) weighs as; 0 gives each node its own rate F_v / t_visit^v."""
    controller_options: tuple[tuple[str, Any], ...] = ()
    """The options controllers declare (``Unit.options``, each named after its controller)
    that differ from their defaults, as sorted (name, value) pairs; ``from_options``,
    ``run_trial`` and the env take them by name, ``options_of`` gives a controller's back."""

    def __post_init__(self) -> None:
        normalize_numbers(self)  # np.float32(2700) is 2700.0, np.int64(3) is 3
        for name, allowed in CHOICES.items():
            check_choice(name, getattr(self, name), allowed)
        integers = ("n_agents", "n_g", "n_rep", "d_th", "n_range", "t_s", "t_l", "t_check")
        for name in (*integers, "t_wait", "window", "release_gap"):
            check_int(name, getattr(self, name), maximum=MAX_INTEGER)
        for name in BATTERY_FIELDS:
            self._check_per_robot(name)
        self._check_battery_spans()
        self._check_home_bases()
        self._check_events()
        for name in ("bnps_alpha", "epsilon", "q_alpha", "k_return"):
            check_number(name, getattr(self, name), minimum=0, maximum=1)
        check_number("release_margin", self.release_margin, minimum=0, maximum=1)
        self._check_controller_options()
        registry.check_regime(self.strategy, self.regime)
        check_number("q_init", self.q_init)
        if self.d_req is not None:
            check_number("d_req", self.d_req, minimum=0, above=True)
        check_int("min_visited", self.min_visited, 0, none_ok=True, maximum=MAX_INTEGER)
        check_int("max_rest", self.max_rest, 0, none_ok=True, maximum=MAX_INTEGER)
        if self.t_s >= self.t_l:
            raise ValueError(f"t_s={self.t_s} must be smaller than t_l={self.t_l} (eq. 10)")
        check_number("rate_prior_ticks", self.rate_prior_ticks, minimum=0, maximum=MAX_INTEGER)
        bools = ("rs_include_self", "update_on_forced", "bnps_learn_zero", "wait_at_start")
        for name in (*bools, "known_p"):
            check_bool(name, getattr(self, name))

    @property
    def c_reference(self) -> float:
        """C_ref = sum_i B_cons^i / (1 + k_charge^i B_cons^i): the energy per tick without rest.

        An agent that only moves or charges moves 1 / (1 + k_charge B_cons) of the time
        (15 for the paper's fleet of 20).
        """
        if not self.heterogeneous:
            b, k = self.robot_batteries()[0][1:] if self.n_agents else (1.0, 1.0)
            return self.n_agents * b / (1.0 + k * b)
        return sum(b / (1.0 + k * b) for _, b, k in self.robot_batteries())

    def robot_batteries(self) -> list[tuple[float, float, float]]:
        """(B_max, B_cons, k_charge) of each robot."""
        values = [getattr(self, name) for name in BATTERY_FIELDS]
        if not any(isinstance(v, tuple) for v in values):  # one battery: no per-robot work
            return [(float(values[0]), float(values[1]), float(values[2]))] * self.n_agents
        columns = [v if isinstance(v, tuple) else (v,) * self.n_agents for v in values]
        return [(float(a), float(b), float(k)) for a, b, k in zip(*columns, strict=True)]

    @property
    def heterogeneous(self) -> bool:
        """Whether the robots' batteries differ (a field given per robot, not all equal)."""
        values = [getattr(self, name) for name in BATTERY_FIELDS]
        return any(isinstance(v, tuple) and len(set(v)) > 1 for v in values)

    def _check_events(self) -> None:
        """The failure and join schedules: robots in range, ticks >= 1, repairs >= 1."""
        check_number("failure_rate", self.failure_rate, minimum=0, maximum=1)
        if self.failure_rate >= 1:
            raise ValueError(f"failure_rate={self.failure_rate!r} is not valid; it must be < 1")
        check_int("repair_time", self.repair_time, 1, none_ok=True, maximum=MAX_INTEGER)
        for name, sizes in (("failure_schedule", (2, 3)), ("join_schedule", (2,))):
            value = getattr(self, name)
            try:
                rows = tuple(tuple(plain_number(v) for v in row) for row in value)
            except TypeError:
                raise ValueError(
                    f"{name}={value!r} is not valid; give a sequence of (robot, tick"
                    f"{', ticks' if 3 in sizes else ''}) rows"
                ) from None
            for k, row in enumerate(rows):
                if len(row) not in sizes:
                    raise ValueError(
                        f"{name}[{k}]={row!r} is not valid; a row is (robot, tick"
                        f"{'[, ticks]' if 3 in sizes else ''})"
                    )
                check_int(f"{name}[{k}] robot", row[0], 0, maximum=self.n_agents - 1)
                check_int(f"{name}[{k}] tick", row[1], 1, maximum=MAX_INTEGER)
                if len(row) == 3:
                    check_int(f"{name}[{k}] ticks", row[2], 1, maximum=MAX_INTEGER)
            object.__setattr__(self, name, rows)
        joining = [robot for robot, _ in self.join_schedule]
        if len(set(joining)) < len(joining):
            raise ValueError(
                f"join_schedule={self.join_schedule!r} is not valid: a robot joins once"
            )

    @property
    def has_events(self) -> bool:
        """Whether robots fail or join (the fleet does not stay whole)."""
        return bool(self.failure_schedule or self.failure_rate or self.join_schedule)

    def _check_home_bases(self) -> None:
        """A rule of ``HOME_RULES``, or one base number (>= 0) per robot (stored as a tuple)."""
        value = self.home_bases
        if isinstance(value, str):
            check_choice("home_bases", value, HOME_RULES)
            return
        if not hasattr(value, "__len__") or len(value) != self.n_agents:
            raise ValueError(
                f"home_bases={value!r} is not valid; use {' or '.join(map(repr, HOME_RULES))}, "
                f"or one base number per robot (n_agents={self.n_agents})"
            )
        numbers = tuple(plain_number(v) for v in value)
        for i, v in enumerate(numbers):
            check_int(f"home_bases[{i}]", v, 0)
        object.__setattr__(self, "home_bases", numbers)

    def _check_battery_spans(self) -> None:
        """Each robot's full battery lasts and charges at most ``MAX_INTEGER`` ticks.

        A full battery lasts B_max / B_cons moves and charges in k_charge B_max ticks; ticks
        are 64-bit integers, and the planners and C_ref count in both.
        """
        mixed = self.heterogeneous
        batteries = self.robot_batteries() if mixed else self.robot_batteries()[:1]
        for i, (b_max, b_cons, k_charge) in enumerate(batteries):
            robot = f" (robot {i})" if mixed else ""
            spans = {
                "a full battery lasts b_max / b_cons": b_max / b_cons,
                "a full charge takes k_charge * b_max": k_charge * b_max,
            }
            for what, span in spans.items():
                if span > MAX_INTEGER:
                    raise ValueError(
                        f"b_max={b_max!r}, b_cons={b_cons!r} and k_charge={k_charge!r}{robot} "
                        f"are not valid together: {what} = {span:.3g} ticks; at most "
                        f"{MAX_INTEGER:,}"
                    )

    def _check_per_robot(self, name: str) -> None:
        """One positive number, or a sequence of one per robot (stored as a tuple)."""
        value = getattr(self, name)
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
            check_number(name, value, minimum=0, above=True)
            return
        values = tuple(plain_number(v) for v in value)
        if len(values) != self.n_agents:
            raise ValueError(
                f"{name}={value!r} is not valid: give one number, or one per robot "
                f"(n_agents={self.n_agents}), not {len(values)}"
            )
        for i, v in enumerate(values):
            check_number(f"{name}[{i}]", v, minimum=0, above=True)
        object.__setattr__(self, name, tuple(float(v) for v in values))

    @property
    def needs_requirement(self) -> bool:
        """Whether the run needs a D_req (its regime or its controller plans from it)."""
        return self.regime != "usual" or registry.unit_named(self.strategy).needs_requirement

    def _check_controller_options(self) -> None:
        """Each controller option validated by its controller's options class; defaults out."""
        given = self.controller_options
        try:
            pairs = [(name, plain_number(value)) for name, value in dict(given).items()]
        except (TypeError, ValueError):
            raise TypeError(
                f"controller_options={given!r} is not valid; give (name, value) pairs"
            ) from None
        unknown = sorted(name for name, _ in pairs if name not in registry.OPTION_OWNERS)
        if unknown:
            raise TypeError(
                f"unknown model option(s) {', '.join(unknown)}; controllers' options: "
                f"{', '.join(registry.OPTION_OWNERS)}"
            )
        kept = []
        for unit in {registry.OPTION_OWNERS[name] for name, _ in pairs}:
            assert unit.options is not None
            own = {name: value for name, value in pairs if registry.OPTION_OWNERS[name] is unit}
            defaults = unit.options()  # a bad value raises its options class's error:
            unit.options(**own)
            kept += [(k, v) for k, v in own.items() if v != getattr(defaults, k)]
        object.__setattr__(self, "controller_options", tuple(sorted(kept)))

    def options_of(self, options: type[_Options]) -> _Options:
        """The options of a controller (its ``Unit.options`` class) in this config."""
        names = {f.name for f in dataclasses.fields(options)}  # type: ignore[arg-type]
        return options(**{k: v for k, v in self.controller_options if k in names})

    def as_options(self) -> dict[str, Any]:
        """Every model option by name (``MODEL_OPTIONS``), controllers' with their defaults.

        ``from_options(**config.as_options())`` is ``config`` again.
        """
        options = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        del options["controller_options"]
        for owner in registry.OPTION_CLASSES:
            options.update(dataclasses.asdict(self.options_of(owner)))
        return options

    @classmethod
    def from_options(cls, **options: Any) -> ModelConfig:
        """Build a config from keyword options (``MODEL_OPTIONS``), controllers' by name.

        Raises:
            TypeError: for an unknown keyword.
        """
        unknown = sorted(set(options) - set(MODEL_OPTIONS))
        if unknown:
            raise TypeError(
                f"unknown model option(s) {', '.join(unknown)}; valid options: "
                f"{', '.join(sorted(MODEL_OPTIONS))}"
            )
        own = {k: v for k, v in options.items() if k in registry.OPTION_OWNERS}
        fields = {k: v for k, v in options.items() if k not in own}
        return cls(**fields, controller_options=tuple(own.items()))

    def plan_params(self, d_req: float | None) -> PlanParams:
        """The planners' scalar parameters, with ``d_req`` the requirement in force."""
        min_visited = self.n_range if self.min_visited is None else self.min_visited
        b_max, b_cons, _ = self.robot_batteries()[0]  # the first robot's
        return PlanParams(
            controller=int(STRATEGIES[self.strategy]),
            n_g=self.n_g,
            n_rep=self.n_rep,
            rs_farthest=self.rs_rule == "farthest",
            rs_include_self=self.rs_include_self,
            rs_distinct=self.rs_sample == "distinct",
            bnps_alpha=float(self.bnps_alpha),
            d_th=self.d_th,
            bnps_learn_zero=self.bnps_learn_zero,
            bnps_every=self.bnps_update == "every",
            epsilon=float(self.epsilon),
            q_alpha=float(self.q_alpha),
            update_on_forced=self.update_on_forced,
            path_rule=int(PATH_RULES[self.path_rule]),
            use_return=self.regime in ("return", "both"),
            use_wait=self.regime in ("wait", "both", "release"),
            dock=self.regime == "both" or self.return_mode == "dock",
            n_range=self.n_range,
            estimate_distinct=self.requirement_sample == "distinct",
            min_visited=min_visited,
            wait_at_start=self.wait_at_start,
            d_req=float(d_req) if d_req is not None else math.inf,
            scale_to_total=self.requirement_scale == "total",
            t_s=self.t_s,
            t_l=self.t_l,
            moving_ticks_only=self.contribution_ticks == "moving",
            t_check=self.t_check,
            k_return=float(self.k_return),
            t_wait=self.t_wait,
            max_rest=-1 if self.max_rest is None else self.max_rest,
            b_max=b_max,
            b_cons=b_cons,
            el_lag=EL_TIMES[self.el_time],
            sequential=False,
            charge_nearest=self.charge_at == "nearest",
            known_p=self.known_p,
            rate_prior_ticks=float(self.rate_prior_ticks),
            pgs_sqrt=self.pgs_weight == "sqrt_p",
        )


#: Every keyword of ``ModelConfig.from_options``: its fields (but the pairs of
#: ``controller_options``) and every controller's options by name (``Unit.options``).
MODEL_OPTIONS: tuple[str, ...] = (
    *(f.name for f in dataclasses.fields(ModelConfig) if f.name != "controller_options"),
    *registry.OPTION_OWNERS,
)
