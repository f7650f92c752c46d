"""Training runs: ``TrainConfig`` in, ``RunResult`` out, and the ``morl train`` command."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import os
import signal
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from morl.io import atomic_write_bytes, atomic_write_json, atomic_write_text


@dataclass(frozen=True)
class TrainConfig:
    """One training run: environment, agent preset, scalarizer, seed and schedule."""

    env_id: str
    agent: str = "dqn"
    # Scalarizer config ({"name", "params"}); None means linear weights of ones over the objectives.
    scalarizer: dict | None = None
    seed: int = 0
    steps: int = 100_000
    env_kwargs: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)  # agent hyperparameters by name
    eval_every: int = 10_000  # environment steps between greedy evaluations; 0 = only the final
    eval_episodes: int = 10
    num_envs: int = 1
    device: str = "cpu"

    def __post_init__(self) -> None:
        problems = []
        if not isinstance(self.env_id, str) or not self.env_id:
            problems.append(f"env_id={self.env_id!r} (expected a gymnasium id)")
        if self.steps < 1:
            problems.append(f"steps={self.steps} (expected >= 1)")
        if self.eval_every < 0:
            problems.append(f"eval_every={self.eval_every} (expected >= 0)")
        if self.eval_episodes < 1:
            problems.append(f"eval_episodes={self.eval_episodes} (expected >= 1)")
        if self.num_envs < 1:
            problems.append(f"num_envs={self.num_envs} (expected >= 1)")
        if self.device not in ("cpu", "cuda") and not str(self.device).startswith("cuda:"):
            problems.append(f"device={self.device!r} (expected 'cpu', 'cuda' or 'cuda:N')")
        if problems:
            raise ValueError("invalid TrainConfig: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of every field."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """Inverse of ``to_dict``; unknown keys are an error that lists the valid ones."""
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ValueError(f"unknown TrainConfig field(s) {unknown}; valid: {', '.join(names)}")
        return cls(**data)


@dataclass
class RunResult:
    """What a run returns: its logs, final evaluation and checkpoint (written by ``save``)."""

    config: TrainConfig
    objectives: tuple[str, ...]
    episodes: list[dict]
    evaluations: list[dict]
    final_evaluation: dict
    checkpoint: bytes
    wall_seconds: float
    # Every agent hyperparameter as the run used it (preset defaults with the overrides applied).
    agent_hyperparameters: dict = field(default_factory=dict)

    def save(self, directory: str | os.PathLike[str]) -> None:
        """Write config.json (``TrainConfig.to_dict``), episodes.csv, evaluations.csv,
        final_evaluation.json, checkpoint.pt and run.json (objectives, wall seconds and the
        resolved agent hyperparameters)."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "config.json", self.config.to_dict())
        _write_logs(out, self.objectives, self.episodes, self.evaluations)
        atomic_write_json(out / "final_evaluation.json", self.final_evaluation)
        atomic_write_bytes(out / "checkpoint.pt", self.checkpoint)
        atomic_write_json(
            out / "run.json",
            {
                "objectives": list(self.objectives),
                "wall_seconds": self.wall_seconds,
                "agent_hyperparameters": self.agent_hyperparameters,
            },
        )

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> RunResult:
        """Read back what ``save`` wrote (CSV numbers come back as int or float)."""
        folder = Path(directory)
        run = json.loads((folder / "run.json").read_text())
        return cls(
            config=TrainConfig.from_dict(json.loads((folder / "config.json").read_text())),
            objectives=tuple(run["objectives"]),
            episodes=_read_csv(folder / "episodes.csv"),
            evaluations=_read_csv(folder / "evaluations.csv"),
            final_evaluation=json.loads((folder / "final_evaluation.json").read_text()),
            checkpoint=(folder / "checkpoint.pt").read_bytes(),
            wall_seconds=float(run["wall_seconds"]),
            agent_hyperparameters=dict(run.get("agent_hyperparameters", {})),
        )


def _read_csv(path: Path) -> list[dict]:
    rows = []
    with path.open(newline="") as handle:
        for row in csv.DictReader(handle):
            rows.append({k: int(v) if k in _INT_COLUMNS else float(v) for k, v in row.items()})
    return rows


_INT_COLUMNS = ("step", "episode", "length")


def _columns(objectives: tuple[str, ...], evaluation: bool) -> list[str]:
    head = (
        ["step", "episode", "utility"] if evaluation else ["step", "episode", "length", "utility"]
    )
    return head + [f"return_{name}" for name in objectives]


def _write_logs(
    out: Path, objectives: tuple[str, ...], episodes: list[dict], evaluations: list[dict]
) -> None:
    """Write episodes.csv and evaluations.csv (atomically) into ``out``."""
    atomic_write_text(out / "episodes.csv", _csv_text(episodes, _columns(objectives, False)))
    atomic_write_text(out / "evaluations.csv", _csv_text(evaluations, _columns(objectives, True)))


def _csv_text(rows: list[dict], columns: list[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def resolve_scalarizer(spec: dict | None, reward_dim: int, objectives: tuple[str, ...]):
    """The scalarizer of a run, checked against the environment's objectives."""
    from morl import scalarizers

    if spec is None:
        scalarizer = scalarizers.get("linear", weights=[1.0] * reward_dim)
    else:
        scalarizer = scalarizers.from_config(spec)
    scalarizer.check_compatible(reward_dim, objectives, where="environment")
    return scalarizer


def _utility(scalarizer, returns: np.ndarray) -> float:
    if not getattr(scalarizer, "has_utility", True):
        return float("nan")
    return float(scalarizer.utility(returns))


class _Envs:
    """Training environments seen as a batch of ``n``; episodes end and restart within a step.

    After ``step``, ``next_obs`` holds each transition's next state (the true last observation
    where an episode ended); ``advance`` then moves ``obs`` to the observations to act on next.
    """

    def __init__(self, env_id: str, env_kwargs: dict, num_envs: int, seed: int) -> None:
        from morl.envs.adapters import make_env, make_vector_env
        from morl.seeding import TRAINING, derive_seeds

        self.n = num_envs
        # One seed per env, unrelated to other runs' and to the evaluation episodes' seeds.
        env_seeds = derive_seeds(seed, TRAINING, num_envs)
        if num_envs == 1:
            self.env = make_env(env_id, **env_kwargs)
            self.vector = None
            probe = self.env
            first_obs, _ = self.env.reset(seed=env_seeds[0])
        else:
            self.vector = make_vector_env(env_id, num_envs, **env_kwargs)
            self.env = None
            probe = self.vector.envs[0]
            first_obs, _ = self.vector.reset(seed=env_seeds)
        self.action_space = probe.action_space
        self.observation_space = probe.observation_space
        self.reward_dim = probe.reward_dim
        self.objectives = tuple(probe.objectives)
        shape = self.observation_space.shape
        self.obs = np.zeros((num_envs, *shape), dtype=np.float32)
        self.obs[:] = first_obs
        self.next_obs = np.zeros_like(self.obs)
        self.rewards = np.zeros((num_envs, self.reward_dim), dtype=np.float32)
        self.terminated = np.zeros(num_envs, dtype=bool)
        self.truncated = np.zeros(num_envs, dtype=bool)

    def step(self, actions: np.ndarray) -> None:
        """Advance every env; fills next_obs, rewards, terminated, truncated (obs is not yet moved)."""
        if self.env is not None:
            obs, reward, terminated, truncated, _ = self.env.step(int(actions[0]))
            self.next_obs[0] = obs
            self.rewards[0] = reward
            self.terminated[0] = terminated
            self.truncated[0] = truncated
            self._after = obs
            return
        obs, rewards, terminated, truncated, info = self.vector.step(actions)
        self.next_obs[:] = obs
        final_mask = info.get("_final_obs")
        if final_mask is not None:
            for i in np.flatnonzero(final_mask):
                self.next_obs[i] = info["final_obs"][i]
        self.rewards[:] = rewards
        self.terminated[:] = terminated
        self.truncated[:] = truncated
        self._after = obs

    def advance(self) -> None:
        """Move to the observations to act on next (resetting the single env where it ended)."""
        if self.env is not None:
            if self.terminated[0] or self.truncated[0]:
                obs, _ = self.env.reset()
                self.obs[0] = obs
            else:
                self.obs[0] = self._after
            return
        self.obs[:] = self._after

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
        if self.vector is not None:
            self.vector.close()


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run between two steps, after its checkpoint and logs were written."""


class _InterruptAtStepBoundary:
    """Turns the first Ctrl-C into a flag that the loop checks between steps.

    The checkpoint written on Ctrl-C is then of a consistent learner (never half way through
    a step). A second Ctrl-C interrupts at once, writing nothing more. A Ctrl-C during the last
    step or the final evaluation lets the run finish, since it is complete by then. Where
    SIGINT is ignored (study workers), handled outside Python, or cannot be caught (not the
    main thread), nothing changes.
    """

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        self._installed = False

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> _InterruptAtStepBoundary:
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            # None: a handler installed outside Python, which could not be put back afterwards.
            if previous is not signal.SIG_IGN and previous is not None:
                self._previous = previous
                signal.signal(signal.SIGINT, self._handle)
                self._installed = True
        return self

    def __exit__(self, *exc_info: Any) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


def train(
    config: TrainConfig,
    *,
    progress: bool = True,
    out_dir: str | os.PathLike[str] | None = None,
    checkpoint_every: int | None = None,
) -> RunResult:
    """Train one agent and evaluate it greedily; deterministic for a seed on the CPU.

    With ``out_dir``, a checkpoint is written there every ``checkpoint_every`` steps (default:
    at each evaluation, or every tenth of the run) and on Ctrl-C; a NaN/inf loss raises
    ``NonFiniteLossError`` and leaves the last good checkpoint in place.
    """
    from gymnasium.spaces import Discrete
    from tqdm import tqdm

    from morl.agents import OffPolicyLearner, make_config
    from morl.agents.checkpoint import checkpoint_bytes
    from morl.evaluate import evaluate_policy

    start_time = time.perf_counter()
    agent_config = make_config(config.agent, config.overrides)
    envs = _Envs(config.env_id, config.env_kwargs, config.num_envs, config.seed)
    try:
        if not isinstance(envs.action_space, Discrete):
            raise ValueError(
                f"{config.env_id} has action space {envs.action_space}; DQN agents need Discrete"
            )
        objectives = envs.objectives
        scalarizer = resolve_scalarizer(config.scalarizer, envs.reward_dim, objectives)
        learner = OffPolicyLearner(
            agent_config,
            envs.observation_space.shape,
            int(envs.action_space.n),
            envs.reward_dim,
            scalarizer,
            total_steps=config.steps,
            num_envs=config.num_envs,
            seed=config.seed,
            device=config.device,
        )
    except BaseException:
        envs.close()
        raise
    metadata = {"train_config": config.to_dict(), "objectives": list(objectives)}
    out_path = Path(out_dir) if out_dir is not None else None
    if checkpoint_every is None:
        checkpoint_every = config.eval_every or max(1, config.steps // 10)

    episodes: list[dict] = []
    evaluations: list[dict] = []
    returns = np.zeros((config.num_envs, envs.reward_dim), dtype=np.float64)
    lengths = np.zeros(config.num_envs, dtype=np.int64)
    recent_utility: deque[float] = deque(maxlen=20)
    last_eval: tuple[int, np.ndarray] | None = None

    def run_evaluation() -> np.ndarray:
        nonlocal last_eval
        vector_returns = evaluate_policy(
            config.env_id, config.env_kwargs, learner.policy(), config.eval_episodes, config.seed
        )
        for k, row in enumerate(vector_returns):
            record = {"step": learner.steps, "episode": k, "utility": _utility(scalarizer, row)}
            record.update({f"return_{n}": float(v) for n, v in zip(objectives, row, strict=True)})
            evaluations.append(record)
        last_eval = (learner.steps, vector_returns)
        return vector_returns

    def write_checkpoint() -> None:
        if out_path is not None:
            atomic_write_bytes(out_path / "checkpoint.pt", checkpoint_bytes(learner, metadata))

    bar = tqdm(
        total=config.steps, unit="step", disable=not progress, dynamic_ncols=True, mininterval=0.5
    )
    shown = 0
    bar_time = time.perf_counter()
    try:
        with _InterruptAtStepBoundary() as interrupt:
            while learner.steps < config.steps:
                if interrupt.requested:
                    # Between two steps: the learner, replay and logs agree with each other.
                    write_checkpoint()
                    if out_path is not None:  # the logs so far, beside the checkpoint
                        _write_logs(out_path, objectives, episodes, evaluations)
                    raise TrainingInterrupted
                before = learner.steps
                actions = learner.act(envs.obs)
                envs.step(actions)
                learner.observe(
                    envs.obs, actions, envs.rewards, envs.next_obs, envs.terminated, envs.truncated
                )
                returns += envs.rewards
                lengths += 1
                done = envs.terminated | envs.truncated
                if done.any():
                    for i in np.flatnonzero(done):
                        utility = _utility(scalarizer, returns[i])
                        record = {
                            "step": learner.steps,
                            "episode": len(episodes),
                            "length": int(lengths[i]),
                            "utility": utility,
                        }
                        record.update(
                            {
                                f"return_{n}": float(v)
                                for n, v in zip(objectives, returns[i], strict=True)
                            }
                        )
                        episodes.append(record)
                        recent_utility.append(utility)
                        returns[i] = 0.0
                        lengths[i] = 0
                envs.advance()
                after = learner.steps
                if config.eval_every and after // config.eval_every != before // config.eval_every:
                    run_evaluation()
                if out_path is not None and after // checkpoint_every != before // checkpoint_every:
                    write_checkpoint()
                if progress and after - shown >= 1000:
                    now = time.perf_counter()
                    bar.update(after - shown)
                    bar.set_postfix(
                        episodes=len(episodes),
                        ret=f"{np.mean(recent_utility):.1f}" if recent_utility else "-",
                        eps=f"{learner.epsilon:.3f}",
                        sps=f"{(after - shown) / max(now - bar_time, 1e-9):.0f}",
                        refresh=False,
                    )
                    shown, bar_time = after, now
            bar.update(learner.steps - shown)
    finally:
        bar.close()
        envs.close()

    if last_eval is not None and last_eval[0] == learner.steps:
        final_returns = last_eval[1]
    else:
        final_returns = run_evaluation()
    utilities = np.array([_utility(scalarizer, row) for row in final_returns])
    final_evaluation = {
        "objectives": list(objectives),
        "step": learner.steps,
        "mean": final_returns.mean(axis=0).tolist(),
        "std": final_returns.std(axis=0).tolist(),
        "utility_mean": float(utilities.mean()),
        "utility_std": float(utilities.std()),
        "returns": final_returns.tolist(),
    }
    result = RunResult(
        config=config,
        objectives=objectives,
        episodes=episodes,
        evaluations=evaluations,
        final_evaluation=final_evaluation,
        checkpoint=checkpoint_bytes(learner, metadata),
        wall_seconds=time.perf_counter() - start_time,
        agent_hyperparameters=agent_config.to_dict(),
    )
    if out_path is not None:
        result.save(out_path)
    return result


# ------------------------------------------------------------------------------------ the CLI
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


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``train`` subcommand."""
    parser = subparsers.add_parser(
        "train",
        help="train a DQN-family agent",
        description="Train one agent; writes logs, evaluations and checkpoints to --out.",
    )
    parser.add_argument("--env", required=True, help="gymnasium id, e.g. morl/MOLunarLander-v0")
    parser.add_argument(
        "--agent",
        default="dqn",
        help="preset: basic_dqn, dqn, double_dqn, dueling_dqn, pdqn, n_step_dqn",
    )
    parser.add_argument(
        "--scalarizer",
        default=None,
        help="NAME or NAME:key=value;... e.g. gymnasium, linear:[1,0,1,1] (default: ones)",
    )
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="output folder (logs, checkpoints)")
    parser.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="agent hyperparameter override"
    )
    parser.add_argument(
        "--env-set", action="append", metavar="KEY=VALUE", help="keyword argument of the env"
    )
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--num-envs", type=int, default=1)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--checkpoint-every", type=int, default=None)
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(func=_train_command)


def _train_command(args: argparse.Namespace) -> int:
    from morl import scalarizers
    from morl.agents import NonFiniteLossError, UnknownHyperparameterError, UnknownPresetError

    try:
        spec = None if args.scalarizer is None else scalarizers.parse(args.scalarizer).to_config()
        config = TrainConfig(
            env_id=args.env,
            agent=args.agent,
            scalarizer=spec,
            seed=args.seed,
            steps=args.steps,
            env_kwargs=_parse_env_kwargs(args.env_set),
            overrides=_parse_assignments(args.set, "--set"),
            eval_every=args.eval_every,
            eval_episodes=args.eval_episodes,
            num_envs=args.num_envs,
            device=args.device,
        )
        result = train(
            config,
            progress=not args.no_progress,
            out_dir=args.out,
            checkpoint_every=args.checkpoint_every,
        )
    except NonFiniteLossError as error:
        kept = Path(args.out) / "checkpoint.pt" if args.out else None
        note = f"; last good checkpoint: {kept}" if kept is not None and kept.exists() else ""
        print(f"morl train: {error}{note}", file=sys.stderr)
        return 1
    except TrainingInterrupted:
        where = f" (checkpoint and logs saved in {args.out})" if args.out else ""
        print(f"morl train: interrupted{where}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        kept = Path(args.out) / "checkpoint.pt" if args.out else None
        note = f"; last periodic checkpoint: {kept}" if kept is not None and kept.exists() else ""
        print(f"morl train: interrupted at once, nothing more saved{note}", file=sys.stderr)
        return 130
    except (ValueError, UnknownHyperparameterError, UnknownPresetError) as error:
        print(f"morl train: {error}", file=sys.stderr)
        return 2
    final = result.final_evaluation
    summary = ", ".join(
        f"{name} {mean:.2f} ± {std:.2f}"
        for name, mean, std in zip(final["objectives"], final["mean"], final["std"], strict=True)
    )
    utility = final["utility_mean"]
    utility_text = (
        "" if math.isnan(utility) else f"; utility {utility:.2f} ± {final['utility_std']:.2f}"
    )
    print(f"final evaluation ({config.eval_episodes} episodes): {summary}{utility_text}")
    if args.out:
        print(f"wrote {args.out}")
    return 0
