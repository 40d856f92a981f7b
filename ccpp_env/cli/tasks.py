"""``ccpp tasks``: the registry of named tasks (``ccpp_env.tasks``) as a table or JSON."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ccpp_env.maps import resolve_requirement
from ccpp_env.tasks import get_task, task_names


def add_tasks(commands: argparse._SubParsersAction) -> None:
    """Register ``ccpp tasks``."""
    parser = commands.add_parser(
        "tasks",
        help="list the named tasks (parallel_env(task=...), sweep --task, evaluate --task)",
        description="The registered tasks: each a map, a fleet and options under a versioned "
        "name (docs/tasks.md).",
    )
    parser.add_argument("--json", action="store_true", help="print every task's fields as JSON")
    parser.set_defaults(handler=tasks_command)


def rows() -> list[dict[str, Any]]:
    """One row per registered task: id, map, robots, D_req, options and description."""
    table = []
    for name in task_names():
        task = get_task(name)
        options = {**task.model_options, **task.env_options}
        table.append({
            "task": task.id, "map": task.map_label, "robots": task.n_agents,
            "d_req": resolve_requirement(task.d_req, task.grid_map()),
            "options": ", ".join(f"{k}={v}" for k, v in options.items()) or "-",
            "description": task.description,
        })  # fmt: skip
    return table


def tasks_command(args: argparse.Namespace) -> int:
    """Print the registry."""
    if args.json:
        print(json.dumps([get_task(name).as_dict() for name in task_names()], indent=2))
        return 0
    table = rows()
    width = {key: max(len(key), *(len(str(row[key])) for row in table)) for key in table[0]}
    print("  ".join(f"{key:<{width[key]}}" for key in table[0]).rstrip())
    for row in table:
        print("  ".join(f"{row[key]!s:<{width[key]}}" for key in row).rstrip())
    return 0
