"""Expansion of a study into runs: the grid, the sweeps, and ids that are stable hashes."""

from __future__ import annotations

import json
import re

import pytest
import yaml
from repo_paths import STUDIES

from morl import scalarizers
from morl.cli import main
from morl.study.expand import expand, run_id
from morl.study.validate import load_study, load_study_text
from morl.train import TrainConfig

STUDY = """\
name: grid
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
  - preset: pdqn
    overrides: {batch_size: 32}
scalarizers:
  - name: thesis
  - name: linear
    sweep: {simplex: {partitions: 2}}
  - name: linear
    label: landing-vs-leg
    sweep: {list: [[1, 0, 1, 1], [0.5, 0.5, 1, 1], [1, 0, 1, 1]]}
  - name: chebyshev
    params: {weights: [1, 1, 1, 1], reference: [100, 1, 100, 0]}
seeds: [0, 7]
steps: 3000
evaluation: {every: 0, episodes: 4}
num_envs: 2
pareto:
  reference: [-200, -2, -200, -100]
"""


def _load(tmp_path, text=STUDY):
    return load_study_text(text.replace("{output}", str(tmp_path / "results")))


def test_grid_size_order_and_configs(tmp_path):
    runs = expand(_load(tmp_path))
    # scalarizers: thesis (1) + simplex grid of 4 objectives, 2 partitions (10)
    # + an explicit list with one repeat (2 distinct) + chebyshev (1) = 14; x 2 agents x 2 seeds.
    assert len(runs) == 14 * 2 * 2
    assert len({run.run_id for run in runs}) == len(runs)
    first = runs[0]
    assert (first.agent, first.scalarizer_label, first.seed) == ("dqn", "thesis", 0)
    assert runs[1].seed == 7 and runs[1].scalarizer_label == "thesis"
    assert first.config == {
        "env_id": "morl/MOLunarLander-v0",
        "env_kwargs": {},
        "agent": "dqn",
        "overrides": {},
        "scalarizer": {"name": "thesis", "params": {}},
        "seed": 0,
        "steps": 3000,
        "eval_every": 0,
        "eval_episodes": 4,
        "num_envs": 2,
        "device": "cpu",
    }
    labels = list(dict.fromkeys(run.scalarizer_label for run in runs))
    assert labels[:3] == ["thesis", "linear[0,0,0,1]", "linear[0,0,0.5,0.5]"]
    assert labels[-3:] == [
        "landing-vs-leg[1,0,1,1]",
        "landing-vs-leg[0.5,0.5,1,1]",
        "chebyshev[1,1,1,1]",
    ]
    pdqn = [run for run in runs if run.agent == "pdqn"]
    assert len(pdqn) == 28 and all(run.config["overrides"] == {"batch_size": 32} for run in pdqn)
    for run in runs:
        # Every config is a TrainConfig, and its id is the hash of exactly that config.
        assert TrainConfig.from_dict(run.config).to_dict() == run.config
        assert run.run_id == run_id(run.config)
        assert re.fullmatch(r"[0-9a-f]{12}", run.run_id)


def test_ids_are_stable_and_change_only_with_the_config(tmp_path):
    runs = {(r.agent, r.scalarizer_label, r.seed): r.run_id for r in expand(_load(tmp_path))}
    again = {(r.agent, r.scalarizer_label, r.seed): r.run_id for r in expand(_load(tmp_path))}
    assert runs == again
    # The output folder is not part of a run; the seed list only adds or removes runs.
    moved = _load(tmp_path / "elsewhere", STUDY.replace("seeds: [0, 7]", "seeds: [7, 0, 9]"))
    moved_ids = {(r.agent, r.scalarizer_label, r.seed): r.run_id for r in expand(moved)}
    assert {k: v for k, v in moved_ids.items() if k[2] != 9} == runs
    # A changed budget is a different run everywhere.
    longer = _load(tmp_path, STUDY.replace("steps: 3000", "steps: 3001"))
    assert not set(runs.values()) & {r.run_id for r in expand(longer)}


def test_dry_run_prints_the_table_and_writes_nothing(tmp_path, capsys):
    study = tmp_path / "grid.yaml"
    study.write_text(STUDY.replace("{output}", str(tmp_path / "results")))
    assert main(["study", str(study), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == [
        "#",
        "run",
        "id",
        "env",
        "agent",
        "scalarizer",
        "seed",
        "steps",
        "status",
    ]
    assert out[2].split()[2:] == [
        "morl/MOLunarLander-v0",
        "dqn",
        "thesis",
        "0",
        "3000",
        "to",
        "run",
    ]
    assert len(out) == 2 + 56 + 2 and out[-1] == "56 runs; nothing was run (--dry-run)"
    assert out[-2].startswith("--population auto: ") and "populations of" in out[-2]
    assert not (tmp_path / "results").exists()


def test_the_resolved_copy_expands_to_the_same_runs(tmp_path):
    loaded = _load(tmp_path)
    again = load_study_text(yaml.safe_dump(loaded.resolved(), sort_keys=False))
    assert again.resolved() == loaded.resolved()
    assert [r.run_id for r in expand(again)] == [r.run_id for r in expand(loaded)]


NAMED = """\
name: named
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
scalarizers:
  - name: lexicographic
    params: {order: [landing, leg_first, shaping, fuel], thresholds: {landing: 50}}
  - name: lexicographic
    params: {order: [1, 0, 2, 3]}
  - name: linear
    params: {weights: [1, 0, 1, 1]}
seeds: [0]
steps: 1000
pareto:
  reference: [-200, -2, -200, -100]
"""


def test_objective_names_in_params_resolve_against_the_env(tmp_path):
    runs = expand(_load(tmp_path, NAMED))
    named, by_index, linear = (run.config["scalarizer"]["params"] for run in runs)
    lander = ["landing", "leg_first", "shaping", "fuel"]
    assert named == {
        "order": lander,
        "thresholds": {"landing": 50},
        "objectives": lander,
    }
    # Params that name no objective stay as written, so their run ids do not change.
    assert by_index == {"order": [1, 0, 2, 3]}
    assert linear == {"weights": [1, 0, 1, 1]}
    again = load_study_text(yaml.safe_dump(_load(tmp_path, NAMED).resolved(), sort_keys=False))
    assert [r.run_id for r in expand(again)] == [r.run_id for r in runs]


def test_different_scalarizers_never_share_a_label(tmp_path):
    labels = [run.scalarizer_label for run in expand(_load(tmp_path, NAMED))]
    assert labels == [
        "lexicographic{order=[landing,leg_first,shaping,fuel];thresholds={landing:50}}",
        "lexicographic{order=[1,0,2,3]}",
        "linear[1,0,1,1]",
    ]


def test_the_shipped_study_files_are_valid_and_weights_is_the_thesis_grid():
    quickstart = expand(load_study(STUDIES / "quickstart.yaml"))
    assert quickstart and len({run.run_id for run in quickstart}) == len(quickstart)
    runs = expand(load_study(STUDIES / "weights.yaml"))
    assert {run.agent for run in runs} == {"basic_dqn", "dqn", "pdqn"}
    assert {run.seed for run in runs} == {0, 1, 2}
    assert {run.config["steps"] for run in runs} == {150_000}
    configs = {_json_key(run.config["scalarizer"]) for run in runs}
    assert _json_key({"name": "gymnasium", "params": {}}) in configs
    assert _json_key({"name": "thesis", "params": {}}) in configs
    sweep = [
        run.config["scalarizer"]["params"]["weights"]
        for run in runs
        if run.config["scalarizer"]["name"] == "linear" and run.agent == "dqn" and run.seed == 0
    ]
    # The sweep moves weight between landing and leg_first; shaping and fuel stay fixed.
    assert len(sweep) >= 3
    assert {tuple(w[2:]) for w in sweep} == {(1.0, 1.0)}
    assert len({w[0] for w in sweep}) == len(sweep) and len({w[1] for w in sweep}) == len(sweep)
    assert min(w[0] for w in sweep) == 0.0 and min(w[1] for w in sweep) == 0.0
    # Every agent sees every scalarizer with every seed.
    assert len(runs) == 3 * len(configs) * 3


@pytest.mark.parametrize("name", sorted(path.name for path in STUDIES.glob("*.yaml")))
def test_every_shipped_study_file_validates_and_expands_to_distinct_runs(name):
    runs = expand(load_study(STUDIES / name))
    assert runs, f"studies/{name} expands to no runs"
    assert len({run.run_id for run in runs}) == len(runs)


def test_the_scalarizers_study_gives_each_kind_of_preference_three_seeds():
    runs = expand(load_study(STUDIES / "scalarizers.yaml"))
    seeds_by_kind: dict[str, set[int]] = {}
    for run in runs:
        scalarizer = scalarizers.from_config(run.config["scalarizer"])
        kind = "linear" if scalarizer.is_linear else scalarizer.name
        seeds_by_kind.setdefault(kind, set()).add(run.seed)
    assert seeds_by_kind == {kind: {0, 1, 2} for kind in ("linear", "chebyshev", "lexicographic")}


def _json_key(config: dict) -> str:
    return json.dumps(config, sort_keys=True)


def test_entries_that_share_an_env_id_or_a_preset_get_labels_that_tell_them_apart(tmp_path):
    text = """\
name: labels
output: {output}
envs:
  - id: morl/MOLunarLander-v0
  - id: morl/MOLunarLander-v0
    kwargs: {enable_wind: true}
  - id: morl/MOLunarLander-v0
    kwargs: {gravity: -5.0}
    label: moon
agents:
  - preset: dqn
  - preset: dqn
    overrides: {learning_rate: 0.001}
  - preset: pdqn
scalarizers:
  - name: gymnasium
seeds: [0]
steps: 1000
pareto:
  reference: [-200, -2, -200, -100]
"""
    runs = expand(_load(tmp_path, text))
    assert [(run.env_label, run.agent) for run in runs] == [
        (env, agent)
        for env in ("morl/MOLunarLander-v0", "morl/MOLunarLander-v0{enable_wind=True}", "moon")
        for agent in ("dqn", "dqn{learning_rate=0.001}", "pdqn")
    ]
    assert {run.config["agent"] for run in runs} == {"dqn", "pdqn"}
    assert len({run.run_id for run in runs}) == 9
