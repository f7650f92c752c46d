"""Every algorithm behind one flat namespace of preset names, as scalarizers are by name.

An ``Algorithm`` is a config dataclass, its named presets, the agent class and what it supports
(action spaces, and whether it needs a linear scalarizer). ``make_config`` resolves a preset
with overrides; ``make_agent`` builds the agent for an env's spaces, a scalarizer, a seed and a
device; ``algorithm_of`` says which algorithm a preset (or a checkpoint) belongs to.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from gymnasium import spaces

from morl.agents.actor_critic import config as on_policy_config
from morl.agents.actor_critic import population as on_policy_population
from morl.agents.actor_critic.config import OnPolicyConfig
from morl.agents.actor_critic.learner import OnPolicyLearner
from morl.agents.ddpg import config as ddpg_config
from morl.agents.ddpg import population as ddpg_population
from morl.agents.ddpg.config import DDPGConfig
from morl.agents.ddpg.learner import DDPGLearner
from morl.agents.dqn import population as dqn_population
from morl.agents.dqn import presets
from morl.agents.dqn.config import DQNConfig
from morl.agents.dqn.envelope import EnvelopeLearner
from morl.agents.dqn.gpi_ls import GPILSLearner
from morl.agents.dqn.learner import DQNLearner
from morl.agents.hyperparameters import Hyperparameters
from morl.agents.protocol import RunSettings


class UnknownPresetError(KeyError):
    """A preset name that does not exist; the message lists the presets."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class Algorithm:
    """One learner core, its presets, and what it can train on."""

    name: str
    description: str
    config_class: type[Hyperparameters]
    presets: Callable[[], Mapping[str, Mapping[str, Any]]]  # read at call time (tests patch it)
    descriptions: Callable[[], Mapping[str, str]]
    agent_class: type  # an Agent, with from_state_dict(state, device=, continue_episodes=)
    state_keys: tuple[str, ...]  # what a checkpoint's state must hold
    build: Callable[..., Any]  # (config, action_space, RunSettings) -> Agent
    # The class a config builds, where one algorithm has several (Envelope within the DQN core).
    class_for: Callable[[Any], type] | None = None
    # The family's population (K learners stepped as one) and why a config cannot train in
    # one, (config, device) -> reason or None; None where the family has no population.
    population_class: type | None = None
    population_problem: Callable[[Any, str], str | None] | None = None
    # Whether ``--population auto`` forms the family's populations: only where they were
    # measured to pay (benchmarks/RESULTS.md, "Population training"); an explicit size
    # forms them for any family that has one.
    auto_population: bool = False

    def agent_class_for(self, config: Any) -> type:
        """The agent class that ``config`` builds (``agent_class`` unless a variant has its own)."""
        return self.agent_class if self.class_for is None else self.class_for(config)

    @property
    def action_spaces(self) -> tuple[type, ...]:
        """The action-space types its agent can act in."""
        return self.agent_class.supports.action_spaces

    def supports(self, action_space: spaces.Space) -> bool:
        """Whether this algorithm can act in ``action_space``."""
        if not isinstance(action_space, self.action_spaces):
            return False
        return not isinstance(action_space, spaces.Box) or len(action_space.shape) == 1

    def spaces_in_words(self) -> str:
        """The action spaces it supports, e.g. ``Discrete or Box (1-D)``."""
        return " or ".join(
            "Box (1-D)" if kind is spaces.Box else kind.__name__ for kind in self.action_spaces
        )


def _read_at_call_time(module: Any, name: str) -> Callable[[], Any]:
    # A module attribute looked up on each call, so that a patched preset table is seen.
    return lambda: getattr(module, name)


# Run settings a preset may recommend beside its hyperparameters (e.g. A2C's 16 envs).
RUN_SETTINGS = ("num_envs",)


def _dqn_class(config: DQNConfig) -> type:
    if config.gpi_ls:
        return GPILSLearner
    return EnvelopeLearner if config.envelope else DQNLearner


def _build_dqn(config, action_space, run):
    return _dqn_class(config)(config, int(action_space.n), run)


def _build_on_policy(config, action_space, run):
    return OnPolicyLearner(config, action_space, run)


def _build_ddpg(config, action_space, run):
    return DDPGLearner(config, action_space, run)


ALGORITHMS: dict[str, Algorithm] = {
    "dqn_family": Algorithm(
        name="dqn_family",
        description="off-policy DQN family: replay, target network, double, dueling, PER, n-step",
        config_class=DQNConfig,
        presets=_read_at_call_time(presets, "PRESETS"),
        descriptions=_read_at_call_time(presets, "PRESET_DESCRIPTIONS"),
        agent_class=DQNLearner,
        state_keys=("config", "obs_shape", "num_actions", "reward_dim", "scalarizer", "online"),
        build=_build_dqn,
        class_for=_dqn_class,
        population_class=dqn_population.PopulationLearner,
        population_problem=dqn_population.population_problem,
        auto_population=True,
    ),
    "actor_critic": Algorithm(
        name="actor_critic",
        description="on-policy actor-critic: A2C, PPO, one-step / n-step / full-return",
        config_class=OnPolicyConfig,
        presets=_read_at_call_time(on_policy_config, "ON_POLICY_PRESETS"),
        descriptions=_read_at_call_time(on_policy_config, "ON_POLICY_DESCRIPTIONS"),
        agent_class=OnPolicyLearner,
        state_keys=("config", "obs_shape", "action_space", "reward_dim", "scalarizer", "network"),
        build=_build_on_policy,
        population_class=on_policy_population.OnPolicyPopulation,
        population_problem=on_policy_population.population_problem,
        auto_population=True,
    ),
    "ddpg_family": Algorithm(
        name="ddpg_family",
        description="off-policy deterministic actor-critic: DDPG, with TD3's twin critics, "
        "target smoothing and delayed actor updates as options",
        config_class=DDPGConfig,
        presets=_read_at_call_time(ddpg_config, "DDPG_PRESETS"),
        descriptions=_read_at_call_time(ddpg_config, "DDPG_DESCRIPTIONS"),
        agent_class=DDPGLearner,
        state_keys=("config", "obs_shape", "action_space", "reward_dim", "scalarizer", "actor"),
        build=_build_ddpg,
        population_class=ddpg_population.DDPGPopulation,
        population_problem=ddpg_population.population_problem,
        # A population of 8 td3_lander runs (128-128, batch 128) was 0.93x their solo runs:
        # the gradient steps are large matmuls, which stacking does not speed up.
        auto_population=False,
    ),
}


def algorithm_of_agent(agent: Any) -> Algorithm:
    """The algorithm whose agent class ``agent`` is an instance of."""
    for algorithm in ALGORITHMS.values():
        if isinstance(agent, algorithm.agent_class):
            return algorithm
    raise ValueError(f"{type(agent).__name__} is the agent of no registered algorithm")


def population_problem(config: Any, device: str = "cpu") -> str | None:
    """Why runs of ``config`` (any family's) on ``device`` cannot train as one population, or
    None when they can."""
    algorithm = next(a for a in ALGORITHMS.values() if isinstance(config, a.config_class))
    if algorithm.population_problem is None:
        families = [a.name for a in ALGORITHMS.values() if a.population_class is not None]
        return (
            f"{algorithm.name} runs do not train in populations (allowed: the "
            f"{', '.join(families)} presets)"
        )
    return algorithm.population_problem(config, device)


def forms_auto_populations(config: Any) -> bool:
    """Whether ``--population auto`` trains runs of ``config``'s family in populations."""
    return next(
        a for a in ALGORITHMS.values() if isinstance(config, a.config_class)
    ).auto_population


def make_population(agents: list[Any]) -> Any:
    """The population of ``agents`` (fresh learners of one family and config): its
    ``act``, ``observe`` and ``greedy_actions`` step them all at once."""
    algorithm = algorithm_of_agent(agents[0])
    if algorithm.population_class is None:
        raise ValueError(population_problem(agents[0].config))
    return algorithm.population_class(agents)


def preset_names() -> tuple[str, ...]:
    """Every preset, in registry order (DQN family first)."""
    return tuple(name for algorithm in ALGORITHMS.values() for name in algorithm.presets())


def available_presets() -> dict[str, str]:
    """Preset names and what each one is."""
    out: dict[str, str] = {}
    for algorithm in ALGORITHMS.values():
        out.update(algorithm.descriptions())
    return out


def algorithm_of(preset: str) -> Algorithm:
    """The algorithm a preset belongs to; an unknown name lists the presets."""
    for algorithm in ALGORITHMS.values():
        if preset in algorithm.presets():
            return algorithm
    raise UnknownPresetError(
        f"unknown agent preset {preset!r}; available: {', '.join(preset_names())}"
    )


def _split(preset: str) -> tuple[Algorithm, dict[str, Any], dict[str, Any]]:
    algorithm = algorithm_of(preset)
    settings = dict(algorithm.presets()[preset])
    run = {key: settings.pop(key) for key in RUN_SETTINGS if key in settings}
    return algorithm, settings, run


def make_config(preset: str = "dqn", overrides: dict[str, Any] | None = None) -> Any:
    """The config of ``preset`` (an ``DQNConfig``, ``OnPolicyConfig``, ...) with ``overrides``
    (hyperparameters by name, strings parsed as on the command line) applied."""
    algorithm, settings, _ = _split(preset)
    settings.update(overrides or {})
    return algorithm.config_class().with_overrides(settings)


def scalarizers_in_words(preset: str) -> str:
    """Which scalarizers ``preset`` trains with, in words (its own agent class's note)."""
    algorithm = algorithm_of(preset)
    return algorithm.agent_class_for(make_config(preset)).supports.note


def recommended_num_envs(preset: str) -> int:
    """How many parallel envs the preset is meant for (1 unless it says otherwise)."""
    _, _, run = _split(preset)
    return int(run.get("num_envs", 1))


def unsupported_action_space(preset: str, action_space: spaces.Space) -> str | None:
    """Why ``preset`` cannot act in ``action_space`` (with what can), or None if it can."""
    algorithm = algorithm_of(preset)
    if algorithm.supports(action_space):
        return None
    others = [
        name
        for other in ALGORITHMS.values()
        if other.supports(action_space)
        for name in other.presets()
    ]
    alternative = f"; presets that can: {', '.join(others)}" if others else ""
    return (
        f"agent {preset!r} ({algorithm.name}) needs a {algorithm.spaces_in_words()} action "
        f"space, not {action_space}{alternative}"
    )


def make_agent(
    preset: str,
    overrides: dict[str, Any] | None,
    observation_space: spaces.Space,
    action_space: spaces.Space,
    reward_dim: int,
    scalarizer: Any,
    *,
    total_steps: int,
    num_envs: int = 1,
    seed: int = 0,
    device: str = "cpu",
) -> Any:
    """Build the agent of ``preset`` for an env's spaces; raise ValueError with what works."""
    problem = unsupported_action_space(preset, action_space)
    if problem is not None:
        raise ValueError(problem)
    algorithm = algorithm_of(preset)
    config = make_config(preset, overrides)
    run = RunSettings(
        obs_shape=observation_space.shape,
        reward_dim=reward_dim,
        scalarizer=scalarizer,
        total_steps=total_steps,
        num_envs=num_envs,
        seed=seed,
        device=device,
    )
    return algorithm.build(config, action_space, run)
