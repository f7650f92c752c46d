"""The ``morl train`` command: options in, a run folder out (see ``morl.train``)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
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
from morl.envs.adapters import import_env_module, make_env
from morl.io import folder_problem
from morl.runs import DEFAULT_METRICS_EVERY, RunExistsError, TrainConfig, check_reward_scale
from morl.train import MissingExtraError, TrainingInterrupted, train

RUNS_FOLDER = "runs"  # where `morl train` without --out puts a new run folder

REPLAY_NOTE = (
    "A DQN-family, DDPG or TD3 run's checkpoints include the replay buffer, so that --resume "
    "continues "
    "learning from the same memory as an uninterrupted run would (at the cost of disk: about "
    "(2 x observation + reward + 16) bytes per stored transition); the episodes in progress "
    "are not saved, and a resumed run starts from freshly reset envs, with the replay capacity "
    "and prioritized-replay beta schedule of its first start; an actor-critic run drops its "
    "partial rollout."
)


def _parse_assignments(items: list[str] | None, flag: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} {item!r}: expected key=value")
        out[key.strip()] = value
    return out


def _parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    parsed = {}
    for key, value in _parse_assignments(items, "--env-set").items():
        try:
            parsed[key] = json.loads(value)
        except json.JSONDecodeError:
            parsed[key] = value
    return parsed


def new_run_folder(config: TrainConfig, parent: str | os.PathLike[str] = RUNS_FOLDER) -> Path:
    """A folder name under ``parent`` that no run uses yet: ``ENV-AGENT-seedN-YYYYmmdd-HHMMSS``
    (``-2``, ``-3``... appended when two runs start in the same second). Nothing is created."""
    import re

    env = re.sub(r"[^A-Za-z0-9._-]+", "_", config.env_id)
    stem = f"{env}-{config.agent}-seed{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder, count = Path(parent) / stem, 1
    while folder.exists():
        count += 1
        folder = Path(parent) / f"{stem}-{count}"
    return folder


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``train`` subcommand."""
    from morl.agents import preset_names

    parser = subparsers.add_parser(
        "train",
        help="train an agent (DQN family, A2C, PPO, ...)",
        description="Train one agent; writes its config, logs (episodes, evaluations, "
        "per-update metrics), run records and checkpoints to --out. A folder that holds an "
        "earlier run is refused unless --resume or --overwrite is given. " + REPLAY_NOTE,
    )
    parser.add_argument("--env", required=True, help="gymnasium id, e.g. morl/MOLunarLander-v0")
    add_env_module_argument(parser)
    parser.add_argument(
        "--agent",
        default="dqn",
        help="agent preset, of any algorithm: " + ", ".join(preset_names()) + " (see morl list "
        "agents)",
    )
    parser.add_argument(
        "--scalarizer",
        default=None,
        help="NAME or NAME:key=value;... e.g. gymnasium, linear:[1,0,1,1] (default: weights of "
        "ones; see morl list scalarizers)",
    )
    parser.add_argument(
        "--steps",
        type=int_at_least(1, limits.STEPS),
        default=100_000,
        help="environment steps to train for",
    )
    add_seed_argument(parser, "the run's seed")
    parser.add_argument(
        "--out",
        default=None,
        help=f"run folder (default: a new folder {RUNS_FOLDER}/ENV-AGENT-seedN-TIME)",
    )
    existing = parser.add_mutually_exclusive_group()
    existing.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its checkpoint up to --steps, appending to its "
        "logs; every other option must be as the run was started",
    )
    existing.add_argument(
        "--overwrite", action="store_true", help="replace the run in --out (its files go)"
    )
    parser.add_argument(
        "--hyperparams",
        choices=("preset", "tuned"),
        default="preset",
        help="the agent's settings: its preset's defaults (the thesis's, for the DQN family), "
        "or the tuned ones for this env shipped in morl.hyperparams (see their sources there); "
        "--set overrides either",
    )
    parser.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="agent hyperparameter override"
    )
    parser.add_argument(
        "--env-set", action="append", metavar="KEY=VALUE", help="keyword argument of the env"
    )
    parser.add_argument(
        "--eval-every",
        type=int_at_least(0),
        default=10_000,
        help="steps between greedy evaluations; 0: only the final one",
    )
    parser.add_argument(
        "--eval-episodes",
        type=int_at_least(1, limits.EVAL_EPISODES),
        default=10,
        help="episodes per evaluation",
    )
    parser.add_argument(
        "--num-envs",
        type=int_at_least(1, limits.NUM_ENVS),
        default=None,
        help="environments stepped together (default: the preset's, e.g. 1 for dqn, 16 for a2c)",
    )
    add_device_argument(parser)
    parser.add_argument(
        "--checkpoint-every",
        type=int_at_least(1),
        default=None,
        help="steps between checkpoints (default: at each evaluation, or every tenth of the run)",
    )
    parser.add_argument(
        "--metrics-every",
        type=int_at_least(1),
        default=DEFAULT_METRICS_EVERY,
        help="updates per row of metrics.csv (gradient steps for the DQN family, rollouts "
        "for the actor-critic agents)",
    )
    parser.add_argument(
        "--tensorboard",
        action="store_true",
        help="also write TensorBoard events to OUT/tensorboard (needs the tensorboard extra)",
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(func=_train_command)


def _train_config(args: argparse.Namespace) -> TrainConfig:
    """The run's config from the command's arguments, with each argument checked (a
    ValueError names the flag and what is allowed)."""
    from morl import scalarizers
    from morl.hyperparams import overrides_for

    import_env_module(args.env_module)
    if args.resume and args.out is None:
        raise ValueError("--resume needs --out DIR, the folder of the run to continue")
    if args.overwrite and args.out is None:
        raise ValueError("--overwrite needs --out DIR, the folder of the run to replace")
    chosen = None if args.scalarizer is None else scalarizers.parse(args.scalarizer)
    spec = None if chosen is None else chosen.to_config()
    env_kwargs = _parse_env_kwargs(args.env_set)
    from morl.env_batch import check_env_kwargs

    check_env_kwargs(args.env, env_kwargs, where="--env-set")
    if chosen is not None and chosen.is_linear:
        # Weights such as 1e308 would train to a non-finite loss and a half-written run.
        probe = make_env(args.env, **env_kwargs)
        try:
            check_reward_scale(
                np.asarray(chosen.weights, dtype=np.float64),
                probe.get_wrapper_attr("reward_space"),
            )
        finally:
            probe.close()
    config = TrainConfig(
        env_id=args.env,
        agent=args.agent,
        scalarizer=spec,
        seed=args.seed,
        steps=args.steps,
        env_kwargs=env_kwargs,
        overrides=overrides_for(
            args.hyperparams, args.agent, args.env, _parse_assignments(args.set, "--set")
        ),
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        num_envs=args.num_envs,
        device=args.device,
    )
    return config


def _final_summary(result: Any) -> str:
    """The final evaluation in one line: each objective's mean and spread, the utility, and
    the Gymnasium score where the env reports one."""
    final = result.final_evaluation
    summary = ", ".join(
        f"{name} {mean:.2f} ± {std:.2f}"
        for name, mean, std in zip(final["objectives"], final["mean"], final["std"], strict=True)
    )
    utility = final["utility_mean"]
    utility_text = (
        "" if math.isnan(utility) else f"; utility {utility:.2f} ± {final['utility_std']:.2f}"
    )
    score_text = ""
    if "gymnasium_score_mean" in final:
        score_text = (
            f"; Gymnasium score {final['gymnasium_score_mean']:.2f} ± "
            f"{final['gymnasium_score_std']:.2f}"
        )
    episodes = result.config.eval_episodes
    return f"final evaluation ({episodes} episodes): {summary}{utility_text}{score_text}"


def _train_command(args: argparse.Namespace) -> int:
    from morl.agents import NonFiniteLossError, UnknownHyperparameterError, UnknownPresetError

    out: Path | None = None

    def announce(config: TrainConfig, step: int) -> None:
        doing = f"resuming at step {step} of {config.steps}" if step else "training"
        print(f"morl train: {doing}; run folder {out}", file=sys.stderr, flush=True)

    try:
        config = _train_config(args)
        out = Path(args.out) if args.out is not None else new_run_folder(config)
        problem = folder_problem(out)
        if problem is not None:
            flag = f"--out {out}" if args.out is not None else f"the run folder {out}"
            raise ValueError(f"{flag}: {problem} (allowed: a folder this user can write)")
        result = train(
            config,
            progress=not args.no_progress,
            out_dir=out,
            checkpoint_every=args.checkpoint_every,
            existing="resume" if args.resume else "overwrite" if args.overwrite else "refuse",
            metrics_every=args.metrics_every,
            tensorboard=args.tensorboard,
            command=getattr(args, "command_line", None),
            on_start=announce,
        )
    except NonFiniteLossError as error:
        kept = out / "checkpoint.pt" if out is not None else None
        note = f"; last good checkpoint: {kept}" if kept is not None and kept.exists() else ""
        print(f"morl train: {error}{note}", file=sys.stderr)
        return 1
    except TrainingInterrupted:
        print(
            f"morl train: interrupted (checkpoint and logs saved in {out}; continue with "
            f"--out {out} --resume)",
            file=sys.stderr,
        )
        return 130
    except KeyboardInterrupt:
        kept = out / "checkpoint.pt" if out is not None else None
        note = f"; last periodic checkpoint: {kept}" if kept is not None and kept.exists() else ""
        print(f"morl train: interrupted at once, nothing more saved{note}", file=sys.stderr)
        return 130
    except RunExistsError as error:
        print(
            f"morl train: --out {error.folder} already holds a run ({', '.join(error.files)}); "
            "allowed: --resume to continue it up to --steps, --overwrite to replace it, or "
            "another --out",
            file=sys.stderr,
        )
        return 2
    except (ValueError, MissingExtraError, UnknownHyperparameterError, UnknownPresetError) as error:
        print(f"morl train: {error}", file=sys.stderr)
        return 2
    print(_final_summary(result))
    print(f"wrote {out}")
    return 0
