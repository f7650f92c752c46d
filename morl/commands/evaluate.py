"""``morl eval`` and ``morl render``: a checkpoint's greedy policy, evaluated or recorded."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from morl import limits
from morl.commands.arguments import (
    add_device_argument,
    add_env_module_argument,
    add_seed_argument,
    int_at_least,
)
from morl.evaluate import evaluate_episodes, load_run_checkpoint


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``eval`` and ``render`` subcommands."""
    eval_parser = subparsers.add_parser(
        "eval",
        help="evaluate a checkpoint greedily",
        description="Run the greedy policy of a checkpoint; print mean and std per objective, "
        "the utility, and Gymnasium's score where the env reports it (the morl lander does).",
    )
    eval_parser.add_argument("checkpoint", help="checkpoint.pt, or a run folder holding one")
    add_env_module_argument(eval_parser)
    eval_parser.add_argument(
        "--episodes",
        type=int_at_least(1, limits.EVAL_EPISODES),
        default=None,
        help="episodes to play (default: as many as the run's evaluations; with the default "
        "seed, the same ones)",
    )
    add_seed_argument(
        eval_parser,
        "seed of the evaluation episodes (default: the run's seed, its own episodes)",
        default=None,
    )
    add_device_argument(eval_parser)
    eval_parser.add_argument(
        "--weights",
        default=None,
        help="a multi-policy (envelope, gpi_ls) run's policy under these linear weights, e.g. 1,0,1,1 "
        "(default: the run's own scalarizer's)",
    )
    eval_parser.set_defaults(func=_eval_command)

    render_parser = subparsers.add_parser(
        "render",
        help="write an animation of a checkpoint's greedy policy",
        description="Record one greedy episode as a GIF or MP4 (by the --out suffix).",
    )
    render_parser.add_argument("checkpoint", help="checkpoint.pt, or a run folder holding one")
    add_env_module_argument(render_parser)
    render_parser.add_argument("--out", default="lander.gif", help="the animation (.gif or .mp4)")
    add_seed_argument(render_parser, "seed of the episode's reset")
    render_parser.add_argument(
        "--max-steps",
        type=int_at_least(1, limits.FRAMES),
        default=1000,
        help="steps to record at most",
    )
    add_device_argument(render_parser)
    render_parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    render_parser.set_defaults(func=_render_command)


def _eval_command(args: argparse.Namespace) -> int:
    from morl.envs.adapters import import_env_module
    from morl.runs import episode_utility

    try:
        import_env_module(args.env_module)
        learner, config, objectives = load_run_checkpoint(args.checkpoint, args.device)
        seed = config.seed if args.seed is None else args.seed
        episodes = config.eval_episodes if args.episodes is None else args.episodes
        evaluation = evaluate_episodes(
            config.env_id, config.env_kwargs, _policy(learner, args.weights), episodes, seed
        )
    # CheckpointError (a corrupt or unsafe file) is a ValueError with a one-line message.
    except (FileNotFoundError, ValueError, KeyError) as error:
        print(f"morl eval: {error}", file=sys.stderr)
        return 2
    returns = evaluation.returns
    print(f"{config.env_id}, agent {config.agent}, {episodes} episodes, seed {seed}")
    width = max(len(name) for name in (*objectives, "utility", "gymnasium score"))
    for name, mean, std in zip(objectives, returns.mean(0), returns.std(0), strict=True):
        print(f"{name:<{width}}  mean {mean:10.3f}  std {std:9.3f}")
    utilities = np.array([episode_utility(learner.scalarizer, row) for row in returns])
    if not np.isnan(utilities).all():
        print(f"{'utility':<{width}}  mean {utilities.mean():10.3f}  std {utilities.std():9.3f}")
    scores = evaluation.gymnasium_scores
    if scores is not None:
        label = "gymnasium score"
        print(f"{label:<{width}}  mean {scores.mean():10.3f}  std {scores.std():9.3f}")
    return 0


def _policy(learner: Any, weights: str | None) -> Callable[[np.ndarray], Any]:
    """The learner's greedy policy, under ``weights`` (comma-separated) where given."""
    if weights is None:
        return learner.policy()
    if not getattr(learner, "multi_policy", False):
        raise ValueError(
            f"--weights {weights}: only a multi-policy run (envelope, gpi_ls) has a policy per weight; "
            "this one learned its scalarizer's alone"
        )
    try:
        values = [float(part) for part in weights.split(",")]
    except ValueError:
        raise ValueError(f"--weights {weights!r}: expected numbers separated by commas") from None
    return learner.policy(values)


def _render_command(args: argparse.Namespace) -> int:
    from morl.envs.adapters import import_env_module, make_env

    try:
        import_env_module(args.env_module)
        learner, config, objectives = load_run_checkpoint(args.checkpoint, args.device)
        from morl.envs import video

        env = make_env(config.env_id, **{**config.env_kwargs, "render_mode": "rgb_array"})
        try:
            vector_return = video.record_episode(
                env,
                learner.policy(),
                Path(args.out),
                seed=args.seed,
                max_steps=args.max_steps,
                progress=not args.no_progress,
            )
        finally:
            env.close()
    except (FileNotFoundError, ValueError, KeyError, ImportError) as error:
        print(f"morl render: {error}", file=sys.stderr)
        return 2
    returns = ", ".join(
        f"{n} {v:.2f}" for n, v in zip(objectives, np.asarray(vector_return), strict=True)
    )
    print(f"wrote {args.out} (return: {returns})")
    return 0
