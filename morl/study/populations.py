"""Which runs of a study train together as populations (``morl study --population``).

Runs that differ only in scalarizer and seed (``morl.train_population.population_problem``)
can share one process, where their networks step as stacked arrays. This module groups the
pending runs of a study into tasks, each a list of runs that one worker trains at once: a
single run, or a population of up to K members.

``auto`` chooses K from the machine: enough populations to keep every worker busy, balanced so
that no worker is left with a long last population, within the memory that the members'
replay buffers need.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

from morl.study.backends import training_config
from morl.study.expand import RunSpec

POPULATION_MODES = ("auto", "off")
MAX_POPULATION = 32
"""The largest population ``auto`` forms (the benchmarks measure up to 32)."""

# The cost of a population of K >= 2 members, in solo runs: FIXED + PER_MEMBER * K, a line
# fitted to benchmarks/population_speed.py (K = 1 to 32 on one core: K / speed-up was 1.2,
# 1.7, 2.4, 4.5, 6.0 and 11.4). Used only to compare ways of splitting the runs.
_PER_MEMBER = 0.33
_FIXED = 1.0

# Memory ``auto`` lets the populations of all workers use, as a share of what is available.
_MEMORY_SHARE = 0.5


def parse_population(value: str) -> str | int:
    """``--population``'s value: ``"auto"``, ``"off"`` or a maximum size K >= 1."""
    if value in POPULATION_MODES:
        return value
    try:
        size = int(value)
    except ValueError:
        size = 0
    if size < 1 or str(size) != value.strip():
        raise ValueError(f"--population {value!r}: expected auto, off or a population size K >= 1")
    return size


def plan_tasks(runs: Sequence[RunSpec], population: str | int, workers: int) -> list[list[RunSpec]]:
    """The runs as tasks for ``workers`` workers, largest first: runs that can share a
    population in groups of up to K (``population``: auto, off, or K), every other run alone."""
    if population == "off" or population == 1:
        return [[run] for run in runs]
    from morl.train_population import (  # lazy: torch
        joins_auto_populations,
        population_key,
        population_problem,
    )

    groups: dict[str, list[RunSpec]] = {}
    alone: list[list[RunSpec]] = []
    for run in runs:
        config = training_config(run.config, run.hyperparameters)
        if population_problem([config]) is not None or (
            population == "auto" and not joins_auto_populations(config)
        ):
            alone.append([run])
        else:
            groups.setdefault(population_key(config), []).append(run)
    sizes = [len(group) for group in groups.values()]
    if population == "auto":
        limit = min(MAX_POPULATION, _memory_limit(groups, workers))
        size = best_population_size(sizes, workers, limit, solo_tasks=len(alone))
    else:
        size = int(population)
    tasks = alone
    for group in groups.values():
        tasks.extend(_split(group, size))
    tasks.sort(key=len, reverse=True)  # the longest tasks first, so that none is left last
    return tasks


def best_population_size(
    group_sizes: Sequence[int], workers: int, limit: int, solo_tasks: int = 0
) -> int:
    """The population size up to ``limit`` whose tasks finish soonest on ``workers`` workers,
    by the cost model above (of sizes that split the runs alike, the smallest)."""
    best, best_time = 1, math.inf
    for size in range(1, max(1, limit) + 1):
        costs = [1.0] * solo_tasks
        for total in group_sizes:
            costs.extend(_task_cost(len(part)) for part in _split(list(range(total)), size))
        finish = _makespan(costs, workers)
        if finish < best_time - 1e-9:
            best, best_time = size, finish
    return best


def _task_cost(members: int) -> float:
    # A task of one run trains it alone, as a solo run.
    return 1.0 if members == 1 else _FIXED + _PER_MEMBER * members


def _split(group: list, size: int) -> list[list]:
    """``group`` in as few parts of at most ``size`` as possible, of nearly equal length."""
    parts = math.ceil(len(group) / size)
    base, extra = divmod(len(group), parts)
    out, start = [], 0
    for index in range(parts):
        end = start + base + (index < extra)
        out.append(group[start:end])
        start = end
    return out


def _makespan(costs: list[float], workers: int) -> float:
    """When the last of these tasks ends if each goes, longest first, to the freest worker."""
    loads = [0.0] * max(1, workers)
    for cost in sorted(costs, reverse=True):
        loads[loads.index(min(loads))] += cost
    return max(loads)


def _memory_limit(groups: dict[str, list[RunSpec]], workers: int) -> int:
    """The most members per population that the available memory holds for every worker."""
    available = _available_memory()
    if available is None or not groups:
        return MAX_POPULATION
    per_member = max(_member_bytes(group[0]) for group in groups.values())
    return max(1, int(available * _MEMORY_SHARE / (max(1, workers) * per_member)))


def _member_bytes(run: RunSpec) -> int:
    """A generous estimate of one member's memory: its replay buffer, or an on-policy run's
    rollout (float32 observations twice, rewards, and the small fields), plus a fixed part for
    its envs and network."""
    hyperparameters = run.hyperparameters or {}
    steps = int(run.config.get("steps", 0))
    capacity = hyperparameters.get("buffer_size")
    if capacity is None and "n_steps" in hyperparameters:
        # An on-policy run holds one rollout of n_steps per env (16 envs: the most a preset
        # recommends, where the study leaves num_envs to the preset).
        capacity = int(hyperparameters["n_steps"]) * int(run.config.get("num_envs") or 16)
    capacity = capacity or steps
    observation, reward = 8, 8  # the lander's sizes; other envs are of this order or smaller
    transition = 4 * (2 * observation + reward + 4)
    return int(min(capacity, max(steps, 1)) * transition + 64 * 2**20)


def _available_memory() -> int | None:
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
