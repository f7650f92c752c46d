"""Run ids hash the resolved settings of a run, not the names that stand for them."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from types import MappingProxyType

import morl.agents.dqn.presets as agent_presets
import morl.scalarizers.presets as scalarizer_presets
from morl.study.expand import RESULTS_FORMAT, expand, run_id, run_identity
from morl.study.validate import load_study_text

STUDY = """\
name: ids
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
  - preset: pdqn
scalarizers:
  - name: thesis
  - name: linear
    params: {{weights: [1, 0, 1, 1]}}
seeds: [0, 1]
steps: 2000
pareto:
  reference: [-200, -2, -200, -100]
"""

CONFIG = {
    "env_id": "CartPole-v1",
    "env_kwargs": {},
    "agent": "dqn",
    "overrides": {"batch_size": 32},
    "scalarizer": {"name": "linear", "params": {"weights": [1.0]}},
    "seed": 3,
    "steps": 1000,
    "eval_every": 0,
    "eval_episodes": 2,
    "num_envs": 1,
    "device": "cpu",
}


def _ids(tmp_path) -> dict[tuple[str, str, int], str]:
    loaded = load_study_text(STUDY.format(output=tmp_path / "results"))
    return {(r.agent, r.scalarizer_label, r.seed): r.run_id for r in expand(loaded)}


def _with(config: dict, **changes) -> dict:
    return {**config, **changes}


def test_a_changed_preset_default_changes_the_ids_of_that_preset_only(tmp_path, monkeypatch):
    before = _ids(tmp_path)
    changed = {**agent_presets.PRESETS, "dqn": MappingProxyType({"learning_rate": 5e-4})}
    monkeypatch.setattr(agent_presets, "PRESETS", MappingProxyType(changed))
    after = _ids(tmp_path)
    assert before.keys() == after.keys()
    for key, old in before.items():
        assert (after[key] != old) == (key[0] == "dqn"), key


def test_a_changed_scalarizer_preset_changes_its_ids(tmp_path, monkeypatch):
    before = _ids(tmp_path)
    monkeypatch.setattr(scalarizer_presets, "THESIS_WEIGHTS", (5.0, 25.0, 1.0, 1.0))
    after = _ids(tmp_path)
    for key, old in before.items():
        assert (after[key] != old) == (key[1] == "thesis"), key


def test_execution_only_settings_do_not_change_the_id():
    base = run_id(CONFIG)
    assert run_id(_with(CONFIG, device="cuda")) == base
    for name, value in (("backend", "torch"), ("torch_threads", 4)):
        assert run_id(_with(CONFIG, overrides={**CONFIG["overrides"], name: value})) == base
    # What changes results changes the id; an override written as a CLI string resolves alike.
    assert run_id(_with(CONFIG, overrides={"batch_size": 64})) != base
    assert run_id(_with(CONFIG, overrides={"batch_size": "32"})) == base
    # Writing out a default keeps a separate study entry apart (it has its own label).
    default = {"batch_size": 32, "learning_rate": 1e-3}
    assert run_id(_with(CONFIG, overrides=default)) != base


def test_the_id_hashes_the_resolved_identity_with_the_results_format():
    identity = run_identity(CONFIG)
    assert identity["results_format"] == RESULTS_FORMAT == 2
    assert identity["hyperparameters"]["batch_size"] == 32
    assert identity["hyperparameters"]["learning_rate"] == 1e-3  # a preset default, resolved
    assert not {"backend", "torch_threads"} & set(identity["hyperparameters"])
    assert "device" not in identity
    canonical = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False)
    assert run_id(CONFIG) == hashlib.sha256(canonical.encode()).hexdigest()[:12]


def test_ids_are_the_same_in_other_processes():
    code = (
        "import json, sys; from morl.study.expand import run_id; "
        "print(run_id(json.loads(sys.argv[1])))"
    )
    # Another string-hash seed than this process's: nothing in the id may depend on it.
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    other = subprocess.run(
        [sys.executable, "-c", code, json.dumps(CONFIG)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=120,
    )
    assert other.stdout.strip() == run_id(CONFIG)


def test_a_changed_env_default_changes_the_id(monkeypatch):
    from morl.envs.lunar_lander import MOLunarLander

    lander = _with(CONFIG, env_id="morl/MOLunarLander-v0", scalarizer=None)
    before = run_id(lander)
    assert run_identity(lander)["env_settings"]["terminal_shaping_and_fuel"] is False
    # As if a release changed the last step's reward convention by default.
    names = MOLunarLander.__init__.__code__.co_varnames[
        1 : MOLunarLander.__init__.__code__.co_argcount
    ]
    defaults = list(MOLunarLander.__init__.__defaults__)
    defaults[names.index("terminal_shaping_and_fuel") - len(names)] = True
    monkeypatch.setattr(MOLunarLander.__init__, "__defaults__", tuple(defaults))
    assert run_identity(lander)["env_settings"]["terminal_shaping_and_fuel"] is True
    assert run_id(lander) != before


def _train_config(agent: str, env_id: str) -> dict:
    return {
        "env_id": env_id,
        "env_kwargs": {},
        "agent": agent,
        "overrides": {},
        "scalarizer": {"name": "linear", "params": {"weights": [1.0]}},
        "seed": 0,
        "steps": 1000,
        "eval_every": 0,
        "eval_episodes": 1,
        "num_envs": 1,
        "device": "cpu",
    }


def test_options_added_later_leave_the_ids_of_earlier_runs_alone():
    from morl.agents import make_config
    from morl.study.expand import LATER_OPTIONS, run_identity

    config = _train_config("dqn", "CartPole-v1")
    hyperparameters = run_identity(config)["hyperparameters"]
    defaults = make_config("dqn").to_dict()
    assert all(defaults[name] == value for name, value in LATER_OPTIONS.items())
    assert not set(LATER_OPTIONS) & set(hyperparameters)
    changed = run_identity({**config, "overrides": {"epsilon_decay": 0.9}})["hyperparameters"]
    assert changed["epsilon_decay"] == 0.9


def test_an_env_option_added_later_leaves_the_ids_of_earlier_runs_alone():
    from morl.study.expand import LATER_ENV_OPTIONS, run_id, run_identity

    lander = {
        **_train_config("double_dqn", "morl/MOLunarLander-v0"),
        "scalarizer": {"name": "gymnasium", "params": {}},
    }
    # The id this run had before the lander's observe_rest option existed (and before the
    # thesis presets took the thesis's exploration, which changed dqn's ids on purpose).
    assert run_id(lander) == "9f2bb1b9d431"
    assert not set(LATER_ENV_OPTIONS) & set(run_identity(lander)["env_settings"])
    observed = {**lander, "env_kwargs": {"observe_rest": True}}
    assert run_identity(observed)["env_settings"]["observe_rest"] is True
    assert run_id(observed) != run_id(lander)
    # make_env's action_repeat, which the lander's constructor does not take, is hashed too.
    held = {**lander, "env_kwargs": {"action_repeat": 4}}
    assert run_identity(held)["env_settings"]["action_repeat"] == 4
    assert run_id(held) != run_id(lander)
    # MO-Gymnasium's reward layout, added later still: hashed where it is not the default.
    assert "reward_layout" in LATER_ENV_OPTIONS
    mo_layout = {**lander, "env_kwargs": {"reward_layout": "mo-gymnasium"}}
    assert run_identity(mo_layout)["env_settings"]["reward_layout"] == "mo-gymnasium"
    assert run_id(mo_layout) != run_id(lander)


def test_an_algorithms_later_option_leaves_its_earlier_ids_alone_and_no_other_algorithms():
    from morl.study.expand import run_id, run_identity

    td3 = _train_config("td3", "Pendulum-v1")
    # The id this run had before DDPG's n_step existed.
    assert run_id(td3) == "882e78cfeb7d"
    assert "n_step" not in run_identity(td3)["hyperparameters"]
    three = run_identity({**td3, "overrides": {"n_step": 3}})["hyperparameters"]
    assert three["n_step"] == 3
    # The DQN family has had n_step from the start: its ids hash it at every value.
    dqn = _train_config("dqn", "CartPole-v1")
    assert run_identity(dqn)["hyperparameters"]["n_step"] == 1


def test_an_override_of_a_later_option_at_its_old_default_keeps_the_id():
    from morl.study.expand import run_id

    # Tuned settings and CleanRL's spell out bootstrap_truncated=true, the behaviour from
    # before the option existed: their runs keep the ids they had.
    base = _train_config("double_dqn", "CartPole-v1")
    spelled = {**base, "overrides": {"bootstrap_truncated": True, "bootstrap_gradient": False}}
    assert run_id(spelled) == run_id(base)
    assert run_id({**base, "overrides": {"bootstrap_truncated": False}}) != run_id(base)
