"""How long a first run waits for numba: cold compiles, incremental ones, and cache loads.

Usage::

    python benchmarks/compile_time.py                          # every strategy (many minutes)
    python benchmarks/compile_time.py --strategies r,tours      # a subset

Every figure is measured in a fresh Python process (so nothing compiled earlier in this run
is reused) and, where it says "cold", with a fresh, empty numba cache folder:

- ``reference``: a small numba function (a breadth-first search over a grid) compiled cold,
  the same run's yardstick for how fast numba compiles on this machine now;
- ``trial <strategy>``: the first ``run_trial`` of each strategy, cold;
- ``env move (cold)``: the first ``reset`` and ``step`` of ``parallel_env`` in move mode,
  cold: what an RL researcher's first step waits;
- ``env move`` / ``env strategy``: the same in each mode, after a trial of ``r`` compiled in
  the same cache (what a user who ran a trial waits);
- ``vector env``: the first step of ``CCPPVecEnv`` (4 copies, move mode) after the env;
- ``pickled env``: the first step of a pickled and restored env, in a warm cache;
- ``edited command line``: the first trial after appending a function to a copy of the
  package's command-line module (not compiled code): it should load the cache, not compile;
- ``warm trial``: the first trial in a process whose cache is warm (the load alone).

Each row prints the seconds of the call itself and of the whole process (import included).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from dataclasses import dataclass
from pathlib import Path

from ccpp_env import STRATEGIES
from ccpp_env.cli import args as cli_args

ROOT = Path(__file__).resolve().parents[1]

REFERENCE = """
import numpy as np
from numba import njit

@njit
def bfs(neighbours, source):
    m = neighbours.shape[0]
    dist = np.full(m, -1, dtype=np.int64)
    queue = np.empty(m, dtype=np.int64)
    dist[source], queue[0], head, tail = 0, source, 0, 1
    while head < tail:
        u = queue[head]
        head += 1
        for k in range(neighbours.shape[1]):
            v = neighbours[u, k]
            if v >= 0 and dist[v] < 0:
                dist[v] = dist[u] + 1
                queue[tail] = v
                tail += 1
    return dist

side = 30
index = np.arange(side * side).reshape(side, side)
neighbours = np.full((side * side, 4), -1, dtype=np.int64)
neighbours[index[1:].ravel(), 0] = index[:-1].ravel()
neighbours[index[:-1].ravel(), 1] = index[1:].ravel()
start = time.perf_counter()
bfs(neighbours, 0)
"""

TRIAL = """
import ccpp_env
start = time.perf_counter()
ccpp_env.run_trial({map!r}, {strategy!r}, "usual", ticks=200, seed=0)
"""

ENV = """
import ccpp_env
ccpp_env.run_trial({map!r}, "r", "usual", ticks=10, seed=0)
start = time.perf_counter()
env = ccpp_env.parallel_env(map_name={map!r}, action_mode={mode!r})
env.reset(seed=0)
env.step({{agent: 0 for agent in env.agents}})
"""

ENV_COLD = """
import ccpp_env
start = time.perf_counter()
env = ccpp_env.parallel_env(map_name={map!r}, action_mode="move")
env.reset(seed=0)
env.step({{agent: 0 for agent in env.agents}})
"""

VECTOR = """
import numpy as np
import ccpp_env
from ccpp_env.vector import CCPPVecEnv
env = ccpp_env.parallel_env(map_name={map!r}, action_mode="move")
env.reset(seed=0)
env.step({{agent: 0 for agent in env.agents}})
start = time.perf_counter()
vec = CCPPVecEnv(4, map_name={map!r}, action_mode="move")
vec.seed(0)
vec.reset()
vec.step(np.zeros(vec.num_envs, dtype=np.int64))
"""

PICKLED = """
import pickle
import ccpp_env
env = ccpp_env.parallel_env(map_name={map!r}, action_mode="move")
env.reset(seed=0)
env.step({{agent: 0 for agent in env.agents}})
clone = pickle.loads(pickle.dumps(env))
start = time.perf_counter()
clone.step({{agent: 0 for agent in clone.agents}})
"""

FOOTER = """
call = time.perf_counter() - start
print(f"{call:.3f} {time.perf_counter() - process_start:.3f}")
"""


@dataclass(frozen=True)
class Args:
    """Options of the benchmark (each field is a ``--field-name`` option)."""

    strategies: str = ",".join(STRATEGIES)
    """comma-separated strategies whose cold first trial is timed"""
    map: str = "d"
    """paper map of every run"""
    source: str = ""
    """a checkout whose package is measured (default: this one), e.g. a worktree of main"""


def measure(snippet: str, cache: Path, path: Path) -> tuple[float, float]:
    """(seconds of the call, seconds of the process) of ``snippet`` in a fresh process.

    ``cache`` is the process's cache home (``XDG_CACHE_HOME``): the package picks its numba
    cache folder under it as a user's run does, so an edit that changes the folder shows.
    """
    code = "import time\nprocess_start = time.perf_counter()\n" + snippet + FOOTER
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_CACHE_DIR"}
    env.update(XDG_CACHE_HOME=str(cache), PYTHONPATH=str(path))
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env, capture_output=True, text=True, check=False, cwd=path,
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"the measurement failed:\n{done.stderr[-3000:]}")
    call, process = done.stdout.split()[-2:]
    return float(call), float(process)


def row(what: str, seconds: tuple[float, float]) -> None:
    """Print one measurement."""
    print(f"{what:<24} {seconds[0]:>9.1f} {seconds[1]:>10.1f}", flush=True)


def main(argv: list[str] | None = None) -> int:
    """Run every measurement and print a table."""
    args = cli_args.parse_args(Args, argv, __doc__)
    source = Path(args.source).resolve() if args.source else ROOT
    print(f"{source}: map {args.map}; python {sys.version.split()[0]}; {os.cpu_count()} cores")
    print(f"{'what':<24} {'call (s)':>9} {'process (s)':>10}")
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        row("reference (cold)", measure(REFERENCE, folder / "reference", source))
        for strategy in args.strategies.split(","):
            cache = folder / f"trial-{strategy}"
            trial = TRIAL.format(map=args.map, strategy=strategy)
            row(f"trial {strategy} (cold)", measure(trial, cache, source))
        cold = ENV_COLD.format(map=args.map)
        row("env move (cold)", measure(cold, folder / "env-cold", source))
        shared = folder / "shared"
        for mode in ("move", "strategy"):
            row(f"env {mode}", measure(ENV.format(map=args.map, mode=mode), shared, source))
        row("vector env", measure(VECTOR.format(map=args.map), shared, source))
        row("pickled env (warm)", measure(PICKLED.format(map=args.map), shared, source))
        row("warm trial", measure(TRIAL.format(map=args.map, strategy="r"), shared, source))
        copy = folder / "package"
        shutil.copytree(source / "ccpp_env", copy / "ccpp_env")
        edited = folder / "edited"
        measure(TRIAL.format(map=args.map, strategy="r"), edited, copy)
        command = copy / "ccpp_env" / "cli" / "command.py"
        if not command.exists():  # a checkout from before the command line was a package
            command = copy / "ccpp_env" / "cli.py"
        with open(command, "a") as cli:
            cli.write("\n\ndef _an_edit() -> None:\n    return None\n")
        row("edited command line", measure(TRIAL.format(map=args.map, strategy="r"), edited, copy))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
