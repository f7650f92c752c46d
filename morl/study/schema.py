"""The study file's schema (pydantic v2), and the translation of pydantic errors into plain words.

A study file is YAML::

    name: quickstart
    envs: [{id: morl/MOLunarLander-v0}]
    agents: [{preset: dqn, overrides: {lr: 0.0005}}]
    scalarizers:
      - name: gymnasium
      - name: linear
        sweep: {simplex: {partitions: 2}}      # or dirichlet, axis, list
    seeds: [0, 1, 2]
    steps: 50000
    evaluation: {every: 5000, episodes: 10}
    pareto: {objectives: [landing, leg_first], reference: [-150, -2]}

The grid is envs x agents x scalarizers (each sweep point counts as one) x seeds. Tables and
plots name envs by id, agents by preset and scalarizers by name (with their weights); a ``label``
on an entry replaces that, and entries that would share a name get their parameters added.
"""

from __future__ import annotations

import math
import types
import typing
from collections import Counter
from typing import Annotated, Any, Union

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from morl.limits import MAX_SEED
from morl.messages import allowed_list, suggest, unknown_name
from morl.study.errors import Location, StudyIssue


class _Strict(BaseModel):
    # strict: YAML already gives real types, so "10" or `true` where a number belongs is a mistake.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _problem(text: str) -> PydanticCustomError:
    # Custom messages are formatted here: pydantic only substitutes plain {names}.
    return PydanticCustomError("study", "{problem}", {"problem": text})


def _one_of(value: str, allowed: tuple[str, ...], what: str) -> str:
    if value not in allowed:
        raise _problem(unknown_name(what, value, allowed))
    return value


class EnvSpec(_Strict):
    """One environment of the grid."""

    id: str = Field(description="a registered gymnasium env id, e.g. morl/MOLunarLander-v0")
    kwargs: dict[str, Any] = Field(default_factory=dict, description="keyword arguments of make")
    label: str | None = Field(default=None, description="the name shown in tables and plots")


class AgentSpec(_Strict):
    """One agent preset of the grid, with hyperparameter overrides by name."""

    preset: str = Field(description="an agent preset name, e.g. dqn")
    hyperparams: str = Field(
        default="preset",
        description="preset (the preset's defaults) or tuned (morl.hyperparams' settings for "
        "each env; overrides go on top)",
    )
    overrides: dict[str, Any] = Field(default_factory=dict, description="hyperparameters by name")
    label: str | None = Field(default=None, description="the name shown in tables and plots")
    steps: Annotated[int, Field(gt=0)] | None = Field(
        default=None, description="environment steps of this agent's runs; the study's if left out"
    )
    episodes: Annotated[int, Field(gt=0)] | None = Field(
        default=None,
        description="end each run after this many training episodes (over all its envs), if "
        "that comes before its steps, which stay its upper bound; none if left out",
    )
    scalarizers: Annotated[list[str], Field(min_length=1)] | None = Field(
        default=None,
        description="the scalarizer entries (by label, or name where unlabelled) this agent "
        "trains with; all of them when left out. A multi-policy agent (envelope, gpi_ls) learns every "
        "linear weight in one run, so it needs one entry, not a sweep",
    )

    @field_validator("hyperparams")
    @classmethod
    def _known_hyperparams(cls, value: str) -> str:
        return _one_of(value, ("preset", "tuned"), "hyperparams choice")


class SimplexSweep(_Strict):
    """Evenly spread weights on the simplex (pymoo's reference directions)."""

    partitions: Annotated[int, Field(gt=0)] = Field(description="divisions of each axis")


class DirichletSweep(_Strict):
    """``n`` random weight vectors from a seeded Dirichlet distribution."""

    n: Annotated[int, Field(gt=0)] = Field(description="how many weight vectors")
    seed: int = 0
    alpha: Annotated[float, Field(gt=0)] = 1.0


class AxisSweep(_Strict):
    """One weight component takes each of ``values``; the others stay at ``base``."""

    base: list[float] = Field(description="the weights that stay fixed, one per objective")
    axis: int | str = Field(description="the objective that varies, by index or name")
    values: Annotated[list[float], Field(min_length=1)] = Field(description="its values")


class WeightSweep(_Strict):
    """Exactly one way of generating the ``weights`` parameter of a scalarizer."""

    simplex: SimplexSweep | None = None
    dirichlet: DirichletSweep | None = None
    axis: AxisSweep | None = None
    explicit: list[list[float]] | None = Field(default=None, alias="list", min_length=1)

    model_config = ConfigDict(populate_by_name=True)

    @model_validator(mode="after")
    def _exactly_one(self) -> WeightSweep:
        given = [name for name in SWEEP_KINDS if getattr(self, _SWEEP_FIELDS[name]) is not None]
        if len(given) != 1:
            found = ", ".join(given) if given else "none"
            raise PydanticCustomError(
                "study",
                "a sweep needs exactly one of {allowed} (found: {found})",
                {"allowed": ", ".join(SWEEP_KINDS), "found": found},
            )
        return self

    @property
    def kind(self) -> str:
        """Which generator this sweep uses: simplex, dirichlet, axis or list."""
        return next(k for k in SWEEP_KINDS if getattr(self, _SWEEP_FIELDS[k]) is not None)


SWEEP_KINDS = ("simplex", "dirichlet", "axis", "list")
_SWEEP_FIELDS = {"simplex": "simplex", "dirichlet": "dirichlet", "axis": "axis", "list": "explicit"}


class ScalarizerSpec(_Strict):
    """A scalarizer by name and parameters; a sweep makes one scalarizer per weight vector."""

    name: str = Field(description="a registered scalarizer name, e.g. linear or thesis")
    params: dict[str, Any] = Field(default_factory=dict, description="its parameters")
    sweep: WeightSweep | None = Field(default=None, description="generates the weights parameter")
    label: str | None = Field(default=None, description="the name shown in tables and plots")

    @model_validator(mode="before")
    @classmethod
    def _spec_string(cls, data: Any) -> Any:
        # ``name: "linear:[1,0,1,1]"`` is the command line's spec grammar; it means
        # ``name: linear`` with ``params: {weights: [1,0,1,1]}``.
        if not isinstance(data, dict) or not isinstance(data.get("name"), str):
            return data
        if ":" not in data["name"]:
            return data
        from morl import scalarizers

        try:
            name, params = scalarizers.parse_spec(data["name"])
            config = {"name": name, "params": params}
        except (ValueError, TypeError, KeyError) as error:
            raise PydanticCustomError("study", "{problem}", {"problem": str(error)}) from None
        given = dict(data.get("params") or {})
        twice = sorted(set(given) & set(config["params"]))
        if twice:
            raise PydanticCustomError(
                "study",
                "{names} given both in the name's spec and in params; give each once",
                {"names": ", ".join(twice)},
            )
        return {**data, "name": config["name"], "params": {**config["params"], **given}}

    @model_validator(mode="after")
    def _sweep_owns_weights(self) -> ScalarizerSpec:
        if self.sweep is not None and "weights" in self.params:
            raise PydanticCustomError(
                "study", "give either params.weights or a sweep, not both", {}
            )
        return self


class EvaluationSpec(_Strict):
    """The greedy-evaluation schedule of every run."""

    every: Annotated[int, Field(ge=0)] = Field(
        default=10_000, description="env steps between evaluations; 0 evaluates only at the end"
    )
    episodes: Annotated[int, Field(gt=0)] = Field(default=10, description="episodes per evaluation")


class ParetoSpec(_Strict):
    """The objectives of the Pareto analysis and the hypervolume reference point."""

    objectives: Annotated[list[str], Field(min_length=1)] | None = Field(
        default=None, description="objective names; all of the env's objectives when left out"
    )
    reference: list[float] = Field(
        description="the hypervolume reference point, one number per Pareto objective"
    )
    utility_partitions: Annotated[int, Field(gt=0)] = Field(
        default=10, description="simplex-grid divisions of the weights for expected utility"
    )
    normalise: bool = Field(
        default=False,
        description="compute the indicators on returns scaled to [0, 1] per objective, by the "
        "env's documented bounds unless bounds are given",
    )
    bounds: list[Annotated[list[float], Field(min_length=2, max_length=2)]] | None = Field(
        default=None, description="[low, high] of each Pareto objective's episode return"
    )
    policy_weights: Annotated[int, Field(gt=0)] = Field(
        default=20,
        description="equally spaced weights a multi-policy run (envelope, gpi_ls) is evaluated under; "
        "each weight's policy is one point of the analysis",
    )
    policy_episodes: Annotated[int, Field(gt=0)] = Field(
        default=5, description="evaluation episodes per weight of a multi-policy run"
    )
    known_front: bool = Field(
        default=False,
        description="require every env to have a known optimal front, so that IGD, maximum "
        "utility loss and the hypervolume fraction are computed for all of them (they are for "
        "any env that has one either way); a study with an env that has none is refused",
    )

    @field_validator("reference")
    @classmethod
    def _finite(cls, value: list[float]) -> list[float]:
        for index, number in enumerate(value):
            if not math.isfinite(number):
                raise PydanticCustomError(
                    "study",
                    "value {index} is {number}; the reference point must be finite",
                    {"index": index, "number": number},
                )
        return value


PARAMETER_TYPES = ("float", "int", "categorical")
SAMPLERS = ("tpe", "random")
PRUNERS = ("median", "successive_halving")
DIRECTIONS = ("maximize", "minimize")
NAMED_METRICS = ("utility", "episodes_to_solve")


class SearchParameter(_Strict):
    """One searched hyperparameter: a float (on a log scale if asked), an int, or a choice."""

    type: str = Field(description="float, int or categorical")
    low: float | None = Field(default=None, description="the smallest value (float and int)")
    high: float | None = Field(default=None, description="the largest value (float and int)")
    log: bool = Field(default=False, description="sample on a log scale (float and int)")
    step: float | None = Field(default=None, description="a grid step (float and int)")
    choices: Annotated[list[Any], Field(min_length=1)] | None = Field(
        default=None, description="the values to choose from (categorical)"
    )

    @field_validator("type")
    @classmethod
    def _known_type(cls, value: str) -> str:
        return _one_of(value, PARAMETER_TYPES, "parameter type")

    @model_validator(mode="after")
    def _consistent(self) -> SearchParameter:
        def fail(text: str) -> None:
            raise _problem(text)

        if self.type == "categorical":
            if self.choices is None:
                fail("a categorical parameter needs choices: [...]")
            given = [key for key in ("low", "high", "step") if getattr(self, key) is not None]
            if given or self.log:
                keys = ", ".join(given + (["log"] if self.log else []))
                fail(f"a categorical parameter takes only choices; {keys} belong to float and int")
            return self
        if self.choices is not None:
            fail(f"choices belong to categorical parameters; a {self.type} one takes low and high")
        if self.low is None or self.high is None:
            fail(f"a {self.type} parameter needs both low and high")
        assert self.low is not None and self.high is not None
        if not self.low < self.high:
            fail(f"low ({self.low:g}) must be below high ({self.high:g})")
        if self.log and self.low <= 0:
            fail(f"a log-scale range needs low > 0, got {self.low:g}")
        if self.log and self.step is not None:
            fail("give log or step, not both (Optuna samples a log scale without a grid)")
        if self.step is not None and self.step <= 0:
            fail(f"step must be positive, got {self.step:g}")
        if self.type == "int":
            for key in ("low", "high", "step"):
                value = getattr(self, key)
                if value is not None and float(value) != int(value):
                    fail(f"an int parameter's {key} must be a whole number, got {value:g}")
        return self


class SearchObjective(_Strict):
    """What a trial is scored by: a named metric of its runs, maximised or minimised."""

    metric: str = Field(
        description="utility (the final evaluation's mean), episodes_to_solve, or an "
        "objective of the env by name (its final mean return)"
    )
    direction: str | None = Field(
        default=None,
        description="maximize or minimize (default: minimize for episodes_to_solve, else maximize)",
    )
    threshold: float | None = Field(
        default=None,
        description="episodes_to_solve: the mean score to reach (default: the env's "
        "reward_threshold)",
    )
    window: Annotated[int, Field(gt=0)] = Field(
        default=100, description="episodes_to_solve: episodes in the moving mean"
    )

    @field_validator("direction")
    @classmethod
    def _known_direction(cls, value: str | None) -> str | None:
        return None if value is None else _one_of(value, DIRECTIONS, "direction")

    @property
    def resolved_direction(self) -> str:
        """The direction, its default filled in."""
        if self.direction is not None:
            return self.direction
        return "minimize" if self.metric == "episodes_to_solve" else "maximize"


class SearchPruner(_Strict):
    """Stops bad trials early from their intermediate evaluations (Optuna's pruners)."""

    kind: str = Field(description="median or successive_halving")
    startup_trials: Annotated[int, Field(ge=0)] = Field(
        default=5, description="median: trials that finish before any is pruned"
    )
    warmup_evaluations: Annotated[int, Field(ge=0)] = Field(
        default=1, description="median: evaluations of a trial before it can be pruned"
    )
    min_evaluations: Annotated[int, Field(gt=0)] = Field(
        default=1, description="successive_halving: evaluations of the first rung"
    )
    reduction_factor: Annotated[int, Field(gt=1)] = Field(
        default=3, description="successive_halving: the fraction 1/factor goes on at each rung"
    )

    @field_validator("kind")
    @classmethod
    def _known_kind(cls, value: str) -> str:
        return _one_of(value, PRUNERS, "pruner")


class Search(_Strict):
    """A hyperparameter search over the study's one agent: Optuna trials, each trained on
    every seed of the study."""

    parameters: Annotated[dict[str, SearchParameter], Field(min_length=1)] = Field(
        description="the searched hyperparameters by name (hidden_layers and hidden_width "
        "together set hidden_sizes)"
    )
    objective: SearchObjective = Field(description="what a trial is scored by")
    trials: Annotated[int, Field(gt=0)] = Field(description="how many trials in all")
    sampler: str = Field(default="tpe", description="tpe or random")
    sampler_seed: int = Field(default=0, description="the sampler's seed")
    pruner: SearchPruner | None = Field(default=None, description="early stopping of trials")

    @field_validator("sampler")
    @classmethod
    def _known_sampler(cls, value: str) -> str:
        return _one_of(value, SAMPLERS, "sampler")


class Study(_Strict):
    """A whole study: the grid of runs, their budget, and the analysis settings."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")] = Field(
        description="the study's name, also its results folder (letters, digits, _ . -)"
    )
    envs: Annotated[list[EnvSpec], Field(min_length=1)] = Field(description="the environments")
    agents: Annotated[list[AgentSpec], Field(min_length=1)] = Field(description="agent presets")
    scalarizers: Annotated[list[ScalarizerSpec], Field(min_length=1)] = Field(
        description="scalarizers and weight sweeps"
    )
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], Field(min_length=1)] = Field(
        description="one run per seed"
    )
    steps: Annotated[int, Field(gt=0)] = Field(description="env steps per run")
    evaluation: EvaluationSpec = Field(default_factory=EvaluationSpec)
    # None: each agent preset's own number of parallel envs (1 for the DQN family).
    num_envs: Annotated[int, Field(gt=0)] | None = None
    device: Annotated[str, Field(pattern=r"^(cpu|cuda(:[0-9]+)?)$")] = Field(
        default="cpu", description="the torch device of every run: cpu, cuda or cuda:N"
    )
    pareto: ParetoSpec | None = Field(
        default=None,
        description="Pareto objectives and hypervolume reference point (required without search)",
    )
    search: Search | None = Field(default=None, description="a hyperparameter search")
    output: str = Field(default="results", description="folder that holds results/<name>/")

    @field_validator("seeds")
    @classmethod
    def _unique(cls, seeds: list[int]) -> list[int]:
        # Counted once: seeds.count for each seed took quadratic time (18 s for 30,000).
        repeated = sorted(seed for seed, count in Counter(seeds).items() if count > 1)
        if repeated:
            raise PydanticCustomError(
                "study",
                "seeds must be unique; repeated: {repeated}",
                {"repeated": ", ".join(map(str, repeated))},
            )
        return seeds

    @model_validator(mode="after")
    def _pareto_unless_search(self) -> Study:
        if self.pareto is None and self.search is None:
            raise _problem(
                "required key 'pareto' is missing: the Pareto objectives and hypervolume "
                "reference point (only a study with a search block may leave it out)"
            )
        return self


_TYPE_WORDS = {
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "float_type": "a number",
    "float_parsing": "a number",
    "string_type": "a string",
    "bool_type": "true or false",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
}


def describe(value: Any) -> str:
    """A value and its YAML type in words, for "got ..." in messages."""
    words = {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "a mapping",
        type(None): "null",
    }
    kind = words.get(type(value), type(value).__name__)
    if isinstance(value, (dict, list)):
        return kind
    return f"{value!r} ({kind})"


def issues_from_pydantic(error: ValidationError) -> list[StudyIssue]:
    """Turn pydantic's errors into :class:`StudyIssue` objects with plain messages."""
    issues = []
    seen: set[Location] = set()
    for item in error.errors(include_url=False):
        location = _clean_location(item["loc"])
        kind = item["type"]
        if kind in _TYPE_WORDS:
            # A union (e.g. int | str) reports once per member; one message is enough.
            if location in seen:
                continue
            message = f"expected {_expected(location, kind)}, got {describe(item['input'])}"
        elif kind == "extra_forbidden":
            allowed = _fields_at(location[:-1])
            message = (
                f"unknown key {location[-1]!r}{suggest(location[-1], allowed)} "
                f"(allowed: {allowed_list(allowed)})"
            )
        elif kind == "missing":
            description = _description_at(location)
            message = f"required key {location[-1]!r} is missing" + (
                f": {description}" if description else ""
            )
        elif kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
            bound = next(iter(item["ctx"].values()))
            words = {
                "greater_than": "greater than",
                "greater_than_equal": "at least",
                "less_than": "less than",
                "less_than_equal": "at most",
            }[kind]
            message = f"must be {words} {bound}, got {describe(item['input'])}"
        elif kind == "too_short":
            least = item["ctx"]["min_length"]
            message = f"needs at least {least} item{'s' if least != 1 else ''}, got none"
        elif kind == "string_pattern_mismatch":
            message = f"{describe(item['input'])} is not allowed: {_description_at(location)}"
        else:
            message = item["msg"]
            if kind != "study":
                message = message[:1].lower() + message[1:]
        seen.add(location)
        issues.append(StudyIssue(location, message))
    return _without_typo_echoes(issues, error)


def _without_typo_echoes(issues: list[StudyIssue], error: ValidationError) -> list[StudyIssue]:
    # A mistyped key ("presett") also leaves its real key missing; the unknown-key message
    # already names it, so the missing-key message would only repeat the same mistake.
    typos = set()
    for item in error.errors(include_url=False):
        if item["type"] == "extra_forbidden":
            location = _clean_location(item["loc"])
            allowed = _fields_at(location[:-1])
            hint = suggest(location[-1], allowed)
            if hint:
                typos.add((*location[:-1], hint.split("'")[1]))
    missing = {
        _clean_location(item["loc"])
        for item in error.errors(include_url=False)
        if item["type"] == "missing"
    }
    return [
        issue for issue in issues if not (issue.location in typos and issue.location in missing)
    ]


def _clean_location(loc: tuple[int | str, ...]) -> Location:
    # Union members appear in pydantic's path as type names ("int", "str"); they are not fields.
    return tuple(part for part in loc if isinstance(part, int) or not _is_type_tag(part))


def _is_type_tag(part: str) -> bool:
    return part in {"int", "str", "float", "bool", "list[float]", "list[str]"} or part.startswith(
        ("function-", "constrained-", "list[")
    )


def _expected(location: Location, kind: str) -> str:
    annotation = _annotation_at(location)
    if annotation is not None:
        members = [
            _TYPE_WORDS.get(_TYPE_NAMES.get(arg, ""), None) for arg in _union_members(annotation)
        ]
        members = [word for word in members if word]
        if len(members) > 1:
            return " or ".join(dict.fromkeys(members))
    return _TYPE_WORDS[kind]


_TYPE_NAMES = {int: "int_type", float: "float_type", str: "string_type", bool: "bool_type"}


def _union_members(annotation: Any) -> tuple[Any, ...]:
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _union_members(typing.get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return tuple(arg for arg in typing.get_args(annotation) if arg is not type(None))
    return (annotation,)


def _annotation_at(location: Location) -> Any:
    annotation: Any = Study
    for part in location:
        annotation = _step(annotation, part)
        if annotation is None:
            return None
    return annotation


def _step(annotation: Any, part: str | int) -> Any:
    for member in _union_members(annotation):
        origin = typing.get_origin(member)
        if isinstance(part, int) and origin is list:
            return typing.get_args(member)[0]
        if isinstance(member, type) and issubclass(member, BaseModel) and isinstance(part, str):
            for name, field in member.model_fields.items():
                if part in (name, field.alias):
                    return field.annotation
    return None


def _model_at(location: Location) -> type[BaseModel] | None:
    annotation = _annotation_at(location)
    if annotation is None:
        return None
    for member in _union_members(annotation):
        if typing.get_origin(member) is list:
            continue
        if isinstance(member, type) and issubclass(member, BaseModel):
            return member
    return None


def _fields_at(location: Location) -> list[str]:
    model = _model_at(location)
    if model is None:
        return []
    return [field.alias or name for name, field in model.model_fields.items()]


def _description_at(location: Location) -> str | None:
    model = _model_at(location[:-1])
    if model is None:
        return None
    for name, field in model.model_fields.items():
        if location[-1] in (name, field.alias):
            return field.description
    return None
