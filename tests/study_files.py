"""Small study files for the tests that run a study end to end: DQN on CartPole-v1 under its
one reward, which trains in seconds."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


def cartpole_study(
    name: str,
    steps: int,
    *,
    output: Path | str | None = None,
    seeds: Sequence[int] = (0,),
    evaluation_every: int = 500,
    evaluation_episodes: int = 2,
) -> str:
    """The YAML text of a one-agent CartPole study (``output`` left out: the study's default,
    ``results/`` beside the file)."""
    lines = [f"name: {name}"]
    if output is not None:
        lines.append(f"output: {output}")
    lines += [
        "envs:",
        "  - id: CartPole-v1",
        "agents:",
        "  - preset: dqn",
        "scalarizers:",
        "  - name: linear",
        "    params: {weights: [1]}",
        f"seeds: [{', '.join(map(str, seeds))}]",
        f"steps: {steps}",
        f"evaluation: {{every: {evaluation_every}, episodes: {evaluation_episodes}}}",
        "pareto:",
        "  reference: [0]",
    ]
    return "\n".join(lines) + "\n"
