"""How a lander run's final greedy policy ends its episodes, and what its Q-values say there.

For each run folder (one written by ``morl train`` or by a study), its checkpoint plays fresh
greedy episodes on the run's env (env seeds ``--first-seed`` onwards; a run's own training and
evaluation episodes draw seeds derived from its seed instead). It prints, per run:

- how the episodes end: landed (at rest, landing +100), crashed (-100), or cut at the time limit,
  and of those cut, how many were sitting on both legs at the end;
- while both legs touch the ground: the share of steps whose greedy action fires an engine (at
  rest only a run of no-op steps ends the episode with the landing bonus);
- in vector mode, the landing objective's Q-values: their median over those steps (the value
  the policy expects from sitting), and in the last ``--before`` steps before each crash the
  median of the greedy action's landing value and of its spread over the actions (a value
  that foresees the crash is near -100 there; one that does not is near 0), and the same
  value in the last steps before each landing (one that foresees it is near +100);
- under a lexicographic rule, which key narrowed the choice in those last steps: how many
  actions the first key keeps before a crash (of the 4), and how often the action taken is not
  the second key's best among those (a later key, fuel in the lander's usual order, overrode
  it), with the median of the second objective's value given up there; before a crash and
  before a landing.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/greedy_outcomes.py RUN_DIR [RUN_DIR ...]

Prints one markdown table with a row per run. ``--scalarizer SPEC`` (a ``morl train`` spec)
replays a vector-mode run's Q-values under another rule instead of the run's own: the values
were learned under the run's rule, so this probes a rule at test time, it trains nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from morl import scalarizers  # noqa: E402
from morl.envs.adapters import make_env  # noqa: E402
from morl.evaluate import load_run_checkpoint  # noqa: E402
from morl.runs import TrainConfig, resolve_scalarizer  # noqa: E402
from morl.scalarizers import Lexicographic  # noqa: E402

# The lander's observation: [x, y, vx, vy, angle, spin, right leg down, left leg down].
RIGHT_LEG, LEFT_LEG = 6, 7
NOOP = 0


def on_both_legs(obs: np.ndarray) -> bool:
    """Whether both of the lander's legs touch the ground in observation ``obs``."""
    return bool(obs[LEFT_LEG] > 0.5 and obs[RIGHT_LEG] > 0.5)


@dataclass
class Outcomes:
    """What a run's greedy episodes came to (see the module docstring)."""

    landed: int = 0
    crashed: int = 0
    time_limit: int = 0
    time_limit_on_legs: int = 0
    steps_on_legs: int = 0
    firing_on_legs: int = 0
    landing_values_on_legs: list[float] = field(default_factory=list)
    landing_value_before_crash: list[float] = field(default_factory=list)
    landing_spread_before_crash: list[float] = field(default_factory=list)
    landing_value_before_landing: list[float] = field(default_factory=list)
    # Under a lexicographic rule (else empty): per step of the last `before` steps.
    first_key_kept_before_crash: list[int] = field(default_factory=list)
    overridden_before_crash: list[bool] = field(default_factory=list)
    given_up_before_crash: list[float] = field(default_factory=list)  # where overridden
    overridden_before_landing: list[bool] = field(default_factory=list)
    given_up_before_landing: list[float] = field(default_factory=list)


@dataclass(frozen=True)
class KeyReading:
    """Which key of a lexicographic rule narrowed one step's choice."""

    first_key_kept: int
    overridden: bool  # the action taken is not the second key's best among the first's
    given_up: float  # the second objective's value of that best, less the action taken's


def read_keys(rule: Lexicographic, q: np.ndarray, action: int) -> KeyReading:
    """The key reading of one step: ``q[A, d]`` ranked by ``rule``, ``action`` taken.

    The second key's best is read from the raw values of its objective (its threshold, where it
    has one, is not applied: the lander's usual second key, shaping, has none), so an action
    taken on a tie there that a later key broke counts as overridden with 0 given up."""
    first_key = rule.candidates(q)[0]
    second = rule.comparison_keys[1][0]
    best = int(np.argmax(np.where(first_key, q[:, second], -np.inf)))
    return KeyReading(
        int(first_key.sum()), action != best, float(q[best, second] - q[action, second])
    )


def play(
    run: Path, episodes: int, first_seed: int, before: int, scalarizer: str | None = None
) -> tuple[TrainConfig, Outcomes]:
    """Play ``episodes`` greedy episodes of the checkpoint in ``run``, ranking its vector
    Q-values by ``scalarizer`` (a spec) where given; see the module docstring."""
    try:
        learner, config, objectives = load_run_checkpoint(run / "checkpoint.pt")
    except ValueError as error:
        raise SystemExit(str(error)) from None
    if "landing" not in objectives:
        raise SystemExit(
            f"{run}: env {config.env_id} has objectives {list(objectives)}; this script reads "
            "the lander's (landing, leg_first, shaping, fuel)"
        )
    landing = objectives.index("landing")
    vector = bool(getattr(learner, "vector_mode", False))
    if scalarizer is not None:
        if not vector:
            raise SystemExit(
                f"{run}: --scalarizer ranks vector Q-values, but this run learned scalar Q "
                "(vector_mode off); give a vector-mode run or leave --scalarizer out"
            )
        try:
            spec = scalarizers.parse(scalarizer).to_config()
            learner.scalarizer = resolve_scalarizer(spec, len(objectives), tuple(objectives))
        except ValueError as error:
            raise SystemExit(f"--scalarizer {scalarizer!r}: {error}") from None
    rule = learner.scalarizer  # read key by key where it is a lexicographic rule of 2+ keys
    if not (vector and isinstance(rule, Lexicographic) and len(rule.comparison_keys) > 1):
        rule = None
    env = make_env(config.env_id, **(config.env_kwargs or {}))
    out = Outcomes()
    try:
        for k in range(episodes):
            obs, _ = env.reset(seed=first_seed + k)
            done = False
            landing_return = 0.0
            # The last `before` steps' (greedy action's landing value, spread over actions).
            recent: deque[tuple[float, float]] = deque(maxlen=before)
            keys: deque[KeyReading] = deque(maxlen=before)
            while not done:
                batch = np.asarray(obs, dtype=np.float32)[None]
                q = learner.q_values(batch)
                action = int(learner.greedy_choice(q)[0])
                on_legs = on_both_legs(obs)
                if on_legs:
                    out.steps_on_legs += 1
                    out.firing_on_legs += action != NOOP
                if vector:
                    values = q[0, :, landing]
                    recent.append((float(values[action]), float(np.ptp(values))))
                    if on_legs:
                        out.landing_values_on_legs.append(float(values[action]))
                if rule is not None:
                    keys.append(read_keys(rule, q[0], action))
                obs, reward, terminated, truncated, _ = env.step(action)
                landing_return += float(np.asarray(reward)[landing])
                done = terminated or truncated
            if landing_return > 0:
                out.landed += 1
                out.landing_value_before_landing += [value for value, _ in recent]
                out.overridden_before_landing += [key.overridden for key in keys]
                out.given_up_before_landing += [key.given_up for key in keys if key.overridden]
            elif landing_return < 0:
                out.crashed += 1
                out.landing_value_before_crash += [value for value, _ in recent]
                out.landing_spread_before_crash += [spread for _, spread in recent]
                out.first_key_kept_before_crash += [key.first_key_kept for key in keys]
                out.overridden_before_crash += [key.overridden for key in keys]
                out.given_up_before_crash += [key.given_up for key in keys if key.overridden]
            else:
                out.time_limit += 1
                out.time_limit_on_legs += on_both_legs(obs)
    finally:
        env.close()
    return config, out


def _median(values: list[float]) -> str:
    return f"{np.median(values):.1f}" if values else "-"


def _overrides(overridden: list[bool], given_up: list[float]) -> str:
    """The share of steps overridden, with the median value given up where they were."""
    if not overridden:
        return "-"
    share = f"{np.mean(overridden):.2f}"
    return f"{share} ({np.median(given_up):.2f})" if given_up else share


def table_row(
    run: Path, config: TrainConfig, out: Outcomes, replayed_under: str | None = None
) -> str:
    """One markdown row: the run, its scalarizer (or the spec it was replayed under) and seed,
    and its outcomes."""
    own = (config.scalarizer or {}).get("name", "-")
    scalarizer = own if replayed_under is None else f"{own}, replayed under `{replayed_under}`"
    firing = f"{out.firing_on_legs / out.steps_on_legs:.2f}" if out.steps_on_legs else "-"
    cells = [
        run.name,
        scalarizer,
        str(config.seed),
        f"{out.landed} / {out.crashed} / {out.time_limit} ({out.time_limit_on_legs})",
        firing,
        _median(out.landing_values_on_legs),
        _median(out.landing_value_before_crash),
        _median(out.landing_spread_before_crash),
        _median(out.landing_value_before_landing),
        (
            f"{np.mean(out.first_key_kept_before_crash):.2f}"
            if out.first_key_kept_before_crash
            else "-"
        ),
        _overrides(out.overridden_before_crash, out.given_up_before_crash),
        _overrides(out.overridden_before_landing, out.given_up_before_landing),
    ]
    return "| " + " | ".join(cells) + " |"


HEADER = (
    "| run | scalarizer | seed | landed / crashed / time limit (on both legs) "
    "| firing on both legs | landing Q on both legs | landing Q before a crash "
    "| its spread over actions | landing Q before a landing "
    "| first key keeps, before a crash | second key overridden, before a crash (given up) "
    "| before a landing (given up) |\n"
    "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
)


def main(argv: list[str] | None = None) -> int:
    """Print the outcomes table for the run folders given."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders holding checkpoint.pt")
    parser.add_argument("--episodes", type=int, default=20, help="greedy episodes per run")
    parser.add_argument(
        "--first-seed", type=int, default=5000, help="env seed of the first episode"
    )
    parser.add_argument(
        "--before", type=int, default=10, help="steps before a crash whose values are read"
    )
    parser.add_argument(
        "--scalarizer",
        metavar="SPEC",
        help="rank a vector-mode run's Q-values by this scalarizer (a morl train spec) instead "
        "of the run's own",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.before < 1:
        parser.error("--episodes and --before must be at least 1")
    missing = [str(run) for run in args.runs if not (run / "checkpoint.pt").is_file()]
    if missing:
        parser.error(f"no checkpoint.pt in {', '.join(missing)} (give run folders)")
    print(HEADER)
    for run in args.runs:
        config, out = play(run, args.episodes, args.first_seed, args.before, args.scalarizer)
        print(table_row(run, config, out, args.scalarizer), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
