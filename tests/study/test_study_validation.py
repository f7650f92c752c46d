"""Broken study files: every message, word for word, and nothing written to disk."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from morl.agents import DDPGConfig, OnPolicyConfig, preset_names
from morl.agents.dqn.config import DQNConfig
from morl.cli import main
from morl.messages import suggest
from morl.study.errors import StudyValidationError, line_of
from morl.study.validate import load_study_text

VALID = """\
name: checked
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
    overrides: {learning_rate: 0.0005}
scalarizers:
  - name: gymnasium
  - name: linear
    params:
      weights: [1, 0, 1, 1]
  - name: linear
    sweep:
      axis: {base: [5, 0, 1, 1], axis: leg_first, values: [0, 50]}
seeds: [0, 1]
steps: 2000
evaluation: {every: 1000, episodes: 2}
pareto:
  objectives: [landing, leg_first]
  reference: [-200, -2]
"""


def _check(tmp_path: Path, capsys, text: str) -> str:
    """Run `morl study` on ``text``; return stderr after checking it failed and wrote nothing."""
    output = tmp_path / "results"
    study = tmp_path / "study.yaml"
    study.write_text(text.replace("{output}", str(output)))
    assert main(["study", str(study), "--no-progress"]) == 2
    assert not output.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.yaml"]
    captured = capsys.readouterr()
    assert captured.out == ""
    return captured.err.replace(str(study), "study.yaml")


def test_valid_file_loads_and_resolves(tmp_path):
    loaded = load_study_text(VALID.replace("{output}", str(tmp_path / "results")))
    assert loaded.pareto_objectives == ("landing", "leg_first")
    assert loaded.weights == (None, None, ((5.0, 0.0, 1.0, 1.0), (5.0, 50.0, 1.0, 1.0)))
    assert loaded.envs[0].objectives == ("landing", "leg_first", "shaping", "fuel")
    assert loaded.envs[0].reward_threshold == 200.0
    resolved = loaded.resolved()
    # num_envs is left to each preset (1 for the DQN family) unless the file sets it.
    assert resolved.get("num_envs") is None and resolved["device"] == "cpu"
    assert resolved["pareto"]["objectives"] == ["landing", "leg_first"]
    assert resolved["scalarizers"][2]["sweep"] == {
        "axis": {"base": [5.0, 0.0, 1.0, 1.0], "axis": "leg_first", "values": [0.0, 50.0]}
    }
    assert not (tmp_path / "results").exists()


def test_unknown_key_suggests_the_closest(tmp_path, capsys):
    text = VALID.replace("seeds: [0, 1]", "seed: [0, 1]").replace(
        "  - preset: dqn\n", "  - presett: dqn\n"
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 2 errors in the study file
        study.yaml:6: agents[0].presett: unknown key 'presett'; did you mean 'preset'? (allowed: episodes, hyperparams, label, overrides, preset, scalarizers, steps)
        study.yaml:16: seed: unknown key 'seed'; did you mean 'seeds'? (allowed: agents, device, envs, evaluation, name, num_envs, output, pareto, scalarizers, search, seeds, steps)
        """)


def test_wrong_type(tmp_path, capsys):
    text = VALID.replace("steps: 2000", "steps: 2k").replace("episodes: 2}", "episodes: true}")
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 2 errors in the study file
        study.yaml:17: steps: expected an integer, got '2k' (a string)
        study.yaml:18: evaluation.episodes: expected an integer, got True (a boolean)
        """)


def test_bad_weights(tmp_path, capsys):
    text = VALID.replace("weights: [1, 0, 1, 1]", "weights: [1, -1, 1, 1]").replace(
        "base: [5, 0, 1, 1]", "base: [5, 0, 1]"
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 2 errors in the study file
        study.yaml:12: scalarizers[1].params.weights: weight 1 is -1; weights must be finite and non-negative
        study.yaml:15: scalarizers[2].sweep.axis.base: 3 weights given, but the envs have 4 objectives (landing, leg_first, shaping, fuel)
        """)


def test_weights_of_the_wrong_length_and_zero_sum(tmp_path, capsys):
    text = VALID.replace("weights: [1, 0, 1, 1]", "weights: [1, 0, 1]").replace(
        "  - name: gymnasium\n", "  - name: linear\n    params: {weights: [0, 0, 0, 0]}\n"
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 2 errors in the study file
        study.yaml:10: scalarizers[0].params.weights: the weights sum to 0; at least one must be positive
        study.yaml:13: scalarizers[1].params.weights: 3 weights given, but morl/MOLunarLander-v0 has 4 objectives (landing, leg_first, shaping, fuel)
        """)


def test_missing_reference_point(tmp_path, capsys):
    text = VALID.replace("  reference: [-200, -2]\n", "")
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:19: pareto.reference: required key 'reference' is missing: the hypervolume reference point, one number per Pareto objective
        """)


def test_reference_point_of_the_wrong_length(tmp_path, capsys):
    text = VALID.replace("reference: [-200, -2]", "reference: [-200]")
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:21: pareto.reference: 1 value given, but there are 2 Pareto objectives (landing, leg_first)
        """)


def test_unknown_names_suggest_the_closest(tmp_path, capsys):
    text = (
        VALID.replace("id: morl/MOLunarLander-v0", "id: CartPol-v1")
        .replace("preset: dqn", "preset: pdqm")
        .replace("learning_rate:", "learning_rat:")
        .replace("name: gymnasium", "name: thesys")
    )
    presets = ", ".join(sorted(preset_names()))
    # The preset is unknown, so an override may name a hyperparameter of any algorithm.
    every_hyperparameter = sorted(
        {*DQNConfig.names(), *OnPolicyConfig.names(), *DDPGConfig.names()}
    )
    err = _check(tmp_path, capsys, text)
    assert err.splitlines()[:4] == [
        "study.yaml: 4 errors in the study file",
        "study.yaml:4: envs[0].id: unknown env 'CartPol-v1'; did you mean 'CartPole-v1'? "
        "(allowed: any registered gymnasium id, e.g. morl/MOLunarLander-v0, "
        "morl/MOLunarLanderContinuous-v0, morl/MountainCarDiscretised-v0, CartPole-v1)",
        f"study.yaml:6: agents[0].preset: unknown agent preset 'pdqm'; did you mean 'pdqn'? "
        f"(allowed: {presets})",
        "study.yaml:7: agents[0].overrides.learning_rat: unknown hyperparameter 'learning_rat'; "
        f"did you mean 'learning_rate'? (allowed: {', '.join(every_hyperparameter)})",
    ]
    assert err.splitlines()[4].startswith(
        "study.yaml:9: scalarizers[0].name: unknown scalarizer 'thesys'; did you mean 'thesis'? "
        "(allowed: chebyshev, gymnasium, lexicographic, linear, thesis"
    )


def test_invalid_yaml_names_its_line(tmp_path, capsys):
    text = VALID.replace("seeds: [0, 1]", "seeds: [0, 1")
    err = _check(tmp_path, capsys, text)
    assert err.startswith("study.yaml: 1 error in the study file\nstudy.yaml:17: not valid YAML:")


def test_a_duplicate_key_is_rejected_naming_both_lines(tmp_path, capsys):
    # YAML loaders keep the last value; the study must not run with either silently.
    text = VALID.replace("steps: 2000\n", "steps: 2000\nsteps: 5000\n").replace(
        "    overrides: {learning_rate: 0.0005}",
        "    overrides: {learning_rate: 0.0005, learning_rate: 0.001}",
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 2 errors in the study file
        study.yaml:7: agents[0].overrides.learning_rate: duplicate key 'learning_rate' twice on line 7; a key may appear once in each mapping: keep one of them
        study.yaml:18: steps: duplicate key 'steps' on lines 17 and 18; a key may appear once in each mapping: keep one of them
        """)


def test_sweep_needs_exactly_one_generator(tmp_path, capsys):
    text = VALID.replace(
        "      axis: {base: [5, 0, 1, 1], axis: leg_first, values: [0, 50]}",
        "      simplex: {partitions: 2}\n      list: [[1, 0, 0, 0]]",
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:14: scalarizers[2].sweep: a sweep needs exactly one of simplex, dirichlet, axis, list (found: simplex, list)
        """)


def test_line_of_maps_paths_to_lines():
    from morl.study.errors import compose_yaml

    root = compose_yaml("a: 1\nb:\n  - x: 2\n  - y:\n      z: 3\n")
    assert line_of(root, ("a",)) == 1
    assert line_of(root, ("b", 1, "y", "z")) == 5
    assert line_of(root, ("b", 0, "missing")) == 3
    assert suggest("presett", ["preset", "overrides"]) == "; did you mean 'preset'?"
    assert suggest("zzz", ["preset"]) == ""


@pytest.mark.parametrize("flag", ["--dry-run", ""])
def test_nothing_is_written_for_an_invalid_file_even_with_flags(tmp_path, capsys, flag):
    study = tmp_path / "study.yaml"
    study.write_text(
        VALID.replace("{output}", str(tmp_path / "results")).replace("steps: 2000", "steps: 0")
    )
    assert main(["study", str(study), *([flag] if flag else [])]) == 2
    assert not (tmp_path / "results").exists()
    assert "steps: must be greater than 0, got 0 (an integer)" in capsys.readouterr().err


def test_an_env_the_agents_cannot_act_in(tmp_path, capsys):
    text = VALID.replace("id: morl/MOLunarLander-v0", "id: morl/MOLunarLanderContinuous-v0")
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:6: agents[0].preset: morl/MOLunarLanderContinuous-v0: agent 'dqn' (dqn_family) needs a Discrete action space, not Box(-1.0, 1.0, (2,), float32); presets that can: a2c, ac_one_step, ac_n_step, ac_full_return, ppo, ddpg, ddpg_lillicrap, td3, ddpg_zoo_lander, td3_zoo_lander, td3_lander, td3_lander_nstep, ddpg_lander_nstep
        """)


def test_a_continuous_agent_on_a_discrete_env_is_one_line_before_anything_runs(tmp_path, capsys):
    text = VALID.replace(
        "  - preset: dqn\n    overrides: {learning_rate: 0.0005}", "  - preset: td3"
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:6: agents[0].preset: morl/MOLunarLander-v0: agent 'td3' (ddpg_family) needs a Box (1-D) action space, not Discrete(4); presets that can: basic_dqn, dqn, pdqn, per_dqn, double_dqn, dueling_dqn, n_step_dqn, envelope, gpi_ls, a2c, ac_one_step, ac_n_step, ac_full_return, ppo
        """)


def test_an_actor_critic_preset_takes_its_own_hyperparameters_and_a_box_env():
    text = (
        VALID.replace("id: morl/MOLunarLander-v0", "id: morl/MOLunarLanderContinuous-v0")
        .replace(
            "  - preset: dqn\n    overrides: {learning_rate: 0.0005}",
            "  - preset: ppo\n    overrides: {clip_range: 0.1}",
        )
        .replace("{output}", "results")
    )
    loaded = load_study_text(text)
    assert loaded.study.agents[0].preset == "ppo"


def test_mo_gymnasium_ids_are_accepted():
    text = (
        VALID.replace("id: morl/MOLunarLander-v0", "id: mo-lunar-lander-v3")
        # The gymnasium preset names morl's objectives, which MO-Gymnasium's lander has not.
        .replace("  - name: gymnasium\n", "")
        .replace("axis: leg_first", "axis: shaping")
        .replace("objectives: [landing, leg_first]", "objectives: [landed, shaping]")
        .replace("{output}", "results")
    )
    # In a fresh interpreter: other test modules import mo_gymnasium, which registers its ids.
    probe = (
        "import sys, gymnasium\n"
        "from morl.study.validate import load_study_text\n"
        "assert 'mo-lunar-lander-v3' not in gymnasium.registry\n"
        "print(load_study_text(sys.stdin.read()).envs[0].objectives)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], input=text, capture_output=True, text=True, check=True
    )
    assert done.stdout.strip() == "('landed', 'shaping', 'main_fuel', 'side_fuel')"


def test_env_kwargs_and_objective_names_in_params_suggest_the_closest(tmp_path, capsys):
    text = VALID.replace(
        "  - id: morl/MOLunarLander-v0\n",
        "  - id: morl/MOLunarLander-v0\n    kwargs: {gravty: -5}\n",
    ).replace(
        "  - name: gymnasium\n",
        "  - name: lexicographic\n    params: {order: [landing, leg_frist, shaping, fuel]}\n",
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:5: envs[0].kwargs.gravty: unknown env keyword argument 'gravty'; did you mean 'gravity'? (allowed: action_repeat, continuous, disable_env_checker, enable_wind, gravity, max_episode_steps, observe_rest, one_hot_observation, render_mode, reward_layout, terminal_shaping_and_fuel, turbulence_power, wind_power)
        """)
    # A value the env refuses is reported at its line, with the env's own reason.
    assert _check(tmp_path, capsys, text.replace("gravty: -5", "action_repeat: 0")).startswith(
        textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:5: envs[0].kwargs: cannot make morl/MOLunarLander-v0 with these kwargs: action_repeat=0 is invalid; it must be an integer >= 1""")
    )
    # With the env right, the scalarizer's own check names the mistyped objective.
    assert _check(tmp_path, capsys, text.replace("gravty", "gravity")) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:11: scalarizers[0].params: order: 'leg_frist' is not an objective (did you mean 'leg_first'?); allowed: landing, leg_first, shaping, fuel
        """)


def test_a_pareto_objective_listed_twice(tmp_path, capsys):
    text = VALID.replace("objectives: [landing, leg_first]", "objectives: [landing, landing]")
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:20: pareto.objectives[1]: 'landing' is listed twice; each Pareto objective may appear once
        """)


def test_an_agent_that_cannot_train_with_a_scalarizer(tmp_path, capsys):
    """Scalar mode with a Chebyshev scalarizer would fail every such run once it started."""
    text = VALID.replace(
        "overrides: {learning_rate: 0.0005}", "overrides: {vector_mode: false}"
    ).replace(
        "  - name: gymnasium\n",
        "  - name: gymnasium\n  - name: chebyshev\n"
        "    params: {weights: [1, 1, 1, 1], reference: [100, 1, 300, 0]}\n",
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:7: agents[0].overrides: agent 'dqn' cannot train with scalarizers[1]: scalar mode (vector_mode=false) needs a linear scalarizer; 'chebyshev' is not linear: use vector_mode=true
        """)


def test_an_agent_that_cannot_train_on_the_runs_envs(tmp_path, capsys):
    """PPO's rollout (128 steps x its 4 envs) cannot be split into 5000 minibatches; every
    run would fail once it started."""
    text = VALID.replace(
        "  - preset: dqn\n    overrides: {learning_rate: 0.0005}",
        "  - preset: ppo\n    overrides: {minibatches: 5000}",
    )
    assert _check(tmp_path, capsys, text) == textwrap.dedent("""\
        study.yaml: 1 error in the study file
        study.yaml:7: agents[0].overrides: agent 'ppo': minibatches=5000 is more than the 512 samples of a rollout (n_steps=128 x num_envs=4); allowed: 1 to 512
        """)


def test_a_scalarizer_given_as_a_spec_string_means_its_name_and_params(tmp_path, capsys):
    text = VALID.replace(
        "  - name: linear\n    params:\n      weights: [1, 0, 1, 1]\n",
        '  - name: "linear:[1,0,1,1]"\n',
    )
    loaded = load_study_text(text.replace("{output}", str(tmp_path / "results")))
    assert loaded.study.scalarizers[1].name == "linear"
    assert loaded.study.scalarizers[1].params == {"weights": [1.0, 0.0, 1.0, 1.0]}
    bad = VALID.replace("  - name: gymnasium\n", '  - name: "linear:[1,0,1"\n')
    err = _check(tmp_path, capsys, bad)
    assert "scalarizers[0].name" in err.splitlines()[1] or "scalarizers[0]" in err


def _needs_a_missing_dependency(**kwargs):
    import gymnasium

    raise gymnasium.error.DependencyNotInstalled(
        "Widget is not installed, run `pip install widget`"
    )


def test_an_env_whose_dependency_is_missing_is_a_located_study_error(tmp_path, capsys):
    import gymnasium

    env_id = "morl-test/NeedsWidget-v0"
    if env_id not in gymnasium.registry:
        gymnasium.register(env_id, entry_point=_needs_a_missing_dependency)
    text = VALID.replace("morl/MOLunarLander-v0", env_id)
    err = _check(tmp_path, capsys, text)
    assert "Traceback" not in err
    assert err.splitlines()[1].startswith("study.yaml:4: envs[0].id: cannot make environment")
    assert "Widget is not installed, run `pip install widget`" in err


def test_a_named_preset_must_name_the_envs_objectives_in_order(tmp_path):
    # The gymnasium preset's weights (1, 0, 1, 1) are for (landing, leg_first, shaping, fuel);
    # on MO-Gymnasium's layout of the lander (as many objectives, other ones) they mean nothing.
    text = """\
name: layout
envs:
  - id: morl/MOLunarLander-v0
    kwargs: {{reward_layout: mo-gymnasium}}
agents:
  - preset: dqn
scalarizers:
  - name: {scalarizer}
seeds: [0]
steps: 1000
pareto:
  objectives: [landing, shaping]
  reference: [-150, -500]
"""
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(text.format(scalarizer="gymnasium"), tmp_path / "layout.yaml")
    message = str(caught.value)
    assert "scalarizers[0]" in message
    assert "['landing', 'shaping', 'main_fuel', 'side_fuel']" in message
    assert "the names and their order must match" in message
    linear = "linear\n    params: {weights: [1, 1, 0.3, 0.03]}"
    loaded = load_study_text(text.format(scalarizer=linear), tmp_path / "layout.yaml")
    assert loaded.envs[0].objectives == ("landing", "shaping", "main_fuel", "side_fuel")
