"""``morl rollout``: the lander under a fixed policy, its vector return per objective."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from morl import limits
from morl.commands.arguments import add_seed_argument, int_at_least
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, OBJECTIVES
from morl.envs.rollout import POLICIES, rollout
from morl.extras import MissingExtraError


def _run(args: argparse.Namespace) -> int:
    env_id = CONTINUOUS_ID if args.continuous else DISCRETE_ID
    animation = None if args.no_animation else Path(args.animation)
    try:
        returns = rollout(env_id, args.episodes, args.seed, args.policy, animation)
    except (ValueError, MissingExtraError) as error:
        # A suffix that is no animation format, or MP4 without its extra: said before playing.
        print(f"morl rollout: --animation {args.animation}: {error}", file=sys.stderr)
        return 2
    objectives = OBJECTIVES
    print(f"{env_id}: {args.episodes} episode(s) of the {args.policy} policy, seed {args.seed}")
    width = max(len(name) for name in objectives)
    print(f"{'objective':<{width}}  {'mean':>10}  {'std':>10}")
    for index, name in enumerate(objectives):
        column = returns[:, index]
        print(f"{name:<{width}}  {column.mean():>10.3f}  {column.std():>10.3f}")
    if animation is not None:
        print(f"animation of episode 0 written to {animation}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``rollout`` subcommand."""
    parser = subparsers.add_parser(
        "rollout",
        help="roll out the lander; print the vector return per objective, write an animation",
        description=__doc__.replace("\n", " "),
    )
    parser.add_argument(
        "--episodes", type=int_at_least(1, limits.EVAL_EPISODES), default=5, help="episodes to run"
    )
    add_seed_argument(parser, "seed of the first episode")
    parser.add_argument(
        "--policy",
        choices=POLICIES,
        default="random",
        help="random: uniform random actions (seeded by --seed); noop: the engines stay off",
    )
    parser.add_argument("--continuous", action="store_true", help="continuous actions")
    parser.add_argument(
        "--animation",
        default="results/rollout.gif",
        help="where to write episode 0 (.gif, or .mp4 with imageio-ffmpeg)",
    )
    parser.add_argument("--no-animation", action="store_true", help="write no animation")
    parser.set_defaults(func=_run)
