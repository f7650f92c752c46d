"""Behaviour of the built-in scalarizers, the registry, configs, specs and weight generators."""

from __future__ import annotations

import doctest
import json
import subprocess
import sys
from math import comb

import numpy as np
import pytest

from morl import scalarizers
from morl.scalarizers import (
    Chebyshev,
    Lexicographic,
    Linear,
    NoUtilityError,
    UnknownScalarizerError,
)

LANDER = ("landing", "leg_first", "shaping", "fuel")


# -- import hygiene --------------------------------------------------------------------------
def test_import_pulls_in_neither_torch_gymnasium_nor_pymunk(tmp_path):
    # A fresh interpreter, outside the working tree, using the installed package.
    code = """
import json, sys
import numpy as np
import morl.scalarizers as s
loaded_on_import = sorted(m for m in ("torch", "gymnasium", "pymunk", "pymoo") if m in sys.modules)
s.get("thesis").best(np.zeros((2, 3, 4)))
s.parse("lexicographic:[1,0]").best(np.zeros((3, 2)))
s.available()
s.simplex_grid(3, 4)
s.dirichlet_weights(3, 2, seed=0)
after_use = sorted(m for m in ("torch", "gymnasium", "pymunk") if m in sys.modules)
print(json.dumps([loaded_on_import, after_use]))
"""
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    loaded_on_import, after_use = json.loads(result.stdout.strip().splitlines()[-1])
    assert loaded_on_import == []  # pymoo is imported only by simplex_grid
    assert after_use == []


def test_docstring_examples_run():
    for module in (
        scalarizers,
        scalarizers.linear,
        scalarizers.chebyshev,
    ):
        failed, attempted = doctest.testmod(module)
        assert attempted > 0 and failed == 0, module.__name__


def test_every_public_name_has_a_docstring():
    for name in scalarizers.__all__:
        value = getattr(scalarizers, name)
        if isinstance(value, (str, tuple)):
            continue
        assert (value.__doc__ or "").strip(), name


# -- linear and presets ------------------------------------------------------------------------
def test_linear_utility_and_best_on_batches():
    scalarizer = Linear([1, 0, 2])
    v = np.array([[1.0, 5.0, 2.0], [0.0, 0.0, -1.0]])
    np.testing.assert_array_equal(scalarizer.utility(v), [5.0, -2.0])
    assert scalarizer.utility([1, 1, 1]) == 3.0
    q = np.array([[[1, 0, 0], [0, 9, 0], [0, 0, 1]], [[0, 0, 0], [0, 0, 0], [-1, 0, 0]]])
    best = scalarizer.best(q)
    assert best.shape == (2,) and best.dtype == np.int64
    np.testing.assert_array_equal(best, [2, 0])  # row 2: actions 0 and 1 tie -> lowest index
    assert scalarizer.best(q[0]) == 2
    deep = np.zeros((2, 3, 5, 3))
    deep[1, 2, 4] = 1.0
    assert scalarizer.best(deep).shape == (2, 3)
    assert scalarizer.best(deep)[1, 2] == 4


def test_presets_carry_lander_objectives_and_weights():
    gym_preset, thesis = scalarizers.get("gymnasium"), scalarizers.get("thesis")
    assert gym_preset.objectives == LANDER and thesis.objectives == LANDER
    np.testing.assert_array_equal(gym_preset.weights, [1, 0, 1, 1])
    np.testing.assert_array_equal(thesis.weights, [5, 50, 1, 1])
    assert gym_preset.is_linear and thesis.is_linear
    assert gym_preset.name == "gymnasium" and thesis.name == "thesis"
    assert thesis.to_config() == {"name": "thesis", "params": {}}
    assert scalarizers.from_config(thesis.to_config()) == thesis
    # A crash that touched right leg first: -100 landing, -1 leg_first.
    assert thesis.utility(np.array([-100.0, -1.0, 3.0, -0.5])) == -500 - 50 + 3 - 0.5


def test_weights_are_read_only():
    scalarizer = Linear([1, 2])
    with pytest.raises(ValueError):
        scalarizer.weights[0] = 5.0


def test_nan_ranks_below_every_number():
    q = np.array([[np.nan, 0.0], [-1e300, 0.0]])
    assert Linear([1, 0]).best(q) == 1
    assert Chebyshev([1, 1], [0, 0]).best(q) == 1
    assert Lexicographic([0, 1]).best(q) == 1


# -- chebyshev ---------------------------------------------------------------------------------
def test_chebyshev_utility_formula():
    scalarizer = Chebyshev([1, 2], reference=[10, 10])
    v = np.array([[4.0, 9.0], [7.0, 7.0], [10.0, 10.0]])
    np.testing.assert_array_equal(scalarizer.utility(v), [-6.0, -6.0, 0.0])
    assert scalarizer.best(v) == 2
    assert scalarizer.weights is None and not scalarizer.is_linear
    np.testing.assert_array_equal(scalarizer.chebyshev_weights, [1, 2])


def test_augmented_chebyshev_breaks_a_tie_on_the_worst_objective_toward_the_dominating_action():
    # Both actions are 6 from the reference on objective 0, the worst; action 1 is also closer
    # on objective 1, so it dominates. The plain utility ties them (and best takes index 0).
    q = np.array([[4.0, 5.0], [4.0, 9.0]])
    plain = Chebyshev([1, 1], reference=[10, 10])
    np.testing.assert_array_equal(plain.utility(q), [-6.0, -6.0])
    assert plain.best(q) == 0
    augmented = Chebyshev([1, 1], reference=[10, 10], augmentation=0.1)
    # -(6 + 0.1 * (6 + 5)) and -(6 + 0.1 * (6 + 1)).
    np.testing.assert_allclose(augmented.utility(q), [-7.1, -6.7])
    assert augmented.best(q) == 1 and augmented.augmentation == 0.1
    # The weights scale the sum too: with w = (1, 2) the distances are (6, 10) and (6, 2).
    weighted = Chebyshev([1, 2], reference=[10, 10], augmentation=0.5)
    np.testing.assert_allclose(weighted.utility(q), [-(10 + 8.0), -(6 + 4.0)])


def test_augmentation_is_kept_in_the_config_only_where_it_is_not_zero():
    plain = Chebyshev([1, 1], reference=[0, 0])
    assert "augmentation" not in plain.params() and plain.augmentation == 0.0
    augmented = Chebyshev([1, 1], reference=[0, 0], augmentation=0.05)
    assert augmented.params()["augmentation"] == 0.05
    assert scalarizers.from_config(augmented.to_config()) == augmented != plain
    parsed = scalarizers.get("chebyshev:weights=[1,1];reference=[0,0];augmentation=0.05")
    assert parsed == augmented


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf"), "0.1", True])
def test_augmentation_must_be_a_finite_number_at_least_zero(bad):
    with pytest.raises(ValueError, match=r"augmentation=.*expected a finite number >= 0"):
        Chebyshev([1, 1], reference=[0, 0], augmentation=bad)


def test_chebyshev_picks_a_non_convex_point_a_weighted_sum_cannot():
    # (0.45, 0.45) lies below the line between (1, 0) and (0, 1): no weights make it best
    # linearly, while Chebyshev with equal weights and a utopian reference prefers it.
    q = np.array([[1.0, 0.0], [0.45, 0.45], [0.0, 1.0]])
    assert Chebyshev([1, 1], reference=[1, 1]).best(q) == 1
    for w in scalarizers.simplex_grid(2, 20):
        if w.min() > 0:
            assert Linear(w).best(q) != 1


# -- lexicographic -----------------------------------------------------------------------------
def test_lexicographic_worked_example_of_the_docstring():
    tlo = Lexicographic(order=[0, 1], thresholds={0: 10})
    assert tlo.best(np.array([[12, 1], [15, 0], [8, 9]])) == 0
    assert Lexicographic(order=[0, 1]).best(np.array([[12, 1], [15, 0], [8, 9]])) == 1
    assert tlo.best(np.array([[12, 1], [15, 1], [8, 9]])) == 1  # raw tie-break on objective 0
    assert tlo.best(np.array([[12, 1], [12, 1]])) == 0  # full tie -> lowest index


def test_lexicographic_slack_keeps_near_ties_for_the_next_objective():
    # The docstring's example with slack 2 on objective 0: c (8 >= 10 - 2) stays in at key 1
    # and wins key 2; without slack it is out.
    q = np.array([[12, 1], [15, 0], [8, 9]])
    assert Lexicographic([0, 1], thresholds={0: 10}, slack={0: 2}).best(q) == 2
    assert Lexicographic([0, 1], thresholds={0: 10}, slack={0: 1.9}).best(q) == 0
    # Slack without a threshold: within 3 of the best raw value 15 are 12 and 15, not 8.
    assert Lexicographic([0, 1], slack={0: 3}).best(q) == 0
    assert Lexicographic([0, 1], slack={0: 7}).best(q) == 2
    # Slack is measured from the best candidate still in, not from all actions: key 1
    # (objective 1) leaves actions 0 and 2, so objective 0's best is 3, not action 1's 9.
    q3 = np.array([[0, 5, 7], [9, 1, 9], [3, 5, 3]])
    assert Lexicographic([1, 0, 2], slack={0: 4}).best(q3) == 0  # 0 >= 3 - 4; then 7 > 3
    assert Lexicographic([1, 0, 2], slack={0: 2}).best(q3) == 2  # 0 < 3 - 2: out
    assert Lexicographic([1, 0, 2], slack={1: 4}).best(q3) == 1  # 1 >= 5 - 4: all stay; 9 wins


def test_lexicographic_candidates_show_which_key_narrowed_the_choice():
    q = np.array([[12, 1], [15, 0], [8, 9]])  # the docstring's a, b, c
    tlo = Lexicographic([0, 1], thresholds={0: 10})
    # Keys: min(v_0, 10) drops c; v_1 drops b; raw v_0 (the tie-break) keeps a.
    np.testing.assert_array_equal(
        tlo.candidates(q), [[True, True, False], [True, False, False], [True, False, False]]
    )
    with_slack = Lexicographic([0, 1], thresholds={0: 10}, slack={0: 2})
    np.testing.assert_array_equal(with_slack.candidates(q)[:2], [[True] * 3, [False, False, True]])
    # The accrued reward counts where a threshold clips, as in best.
    np.testing.assert_array_equal(tlo.candidates(q, accrued=np.array([3, 0]))[0], [True] * 3)


def test_lexicographic_candidates_narrow_key_by_key_and_never_run_out():
    rng = np.random.default_rng(0)
    rule = Lexicographic([2, 0, 1], thresholds={2: 0.5}, slack={2: 0.3, 0: 0.2})
    q = rng.normal(size=(500, 4, 3)).round(1)  # rounded, so that ties occur
    left = rule.candidates(q)
    assert left.shape == (500, len(rule.comparison_keys), 4)
    assert left[:, -1].any(axis=-1).all() and (left[:, 1:] <= left[:, :-1]).all()
    # The first key keeps exactly the actions within 0.3 of the best clipped value.
    clipped = np.minimum(q[..., 2], 0.5)
    np.testing.assert_array_equal(left[:, 0], clipped >= clipped.max(axis=-1, keepdims=True) - 0.3)


def test_lexicographic_thresholds_count_the_accrued_reward():
    tlo = Lexicographic([0, 1], thresholds={0: 10})
    q = np.array([[12, 1], [15, 0], [8, 9]])
    # 3 already accrued on objective 0: c's 3 + 8 = 11 meets the threshold too, and wins on 1.
    assert tlo.best(q) == 0
    assert tlo.best(q, accrued=[3, 0]) == 2
    assert tlo.best(q, accrued=[1, 0]) == 0  # 1 + 8 = 9 still misses 10
    # Accrued reward on an objective without a threshold changes no order.
    assert tlo.best(q, accrued=[0, 100]) == 0
    # Batched: one accrued vector per state.
    batch = np.stack([q, q])
    np.testing.assert_array_equal(tlo.best(batch, accrued=[[0, 0], [3, 0]]), [0, 2])
    # Negative accrued reward pushes an objective below its threshold: with -5, only b
    # (15 - 5 = 10) still meets it.
    assert tlo.best(np.array([[12, 1], [15, 0]]), accrued=[-5, 0]) == 1


def test_lexicographic_slack_round_trips_and_leaves_old_configs_alone():
    with_slack = Lexicographic([0, 1, 2], {0: 5}, slack=[1.5, 2, None])
    assert with_slack.slack == {0: 1.5, 1: 2.0}
    assert with_slack.params()["slack"] == {"0": 1.5, "1": 2.0}
    assert scalarizers.from_config(with_slack.to_config()) == with_slack
    assert with_slack != Lexicographic([0, 1, 2], {0: 5})
    assert "slack" not in Lexicographic([0, 1, 2], {0: 5}).params()
    assert Lexicographic([0, 1, 2], {0: 5}, slack={0: 0.0}) == Lexicographic([0, 1, 2], {0: 5})
    parsed = scalarizers.get('lexicographic:order=[0,1,2];thresholds={"0":5};slack={"0":1.5,"1":2}')
    assert parsed == with_slack


def test_lexicographic_with_names_and_order():
    tlo = Lexicographic(
        order=["fuel", "landing", "shaping", "leg_first"],
        thresholds={"fuel": -1.0, "landing": 0.0},
        objectives=LANDER,
    )
    assert tlo.order == (3, 0, 2, 1)
    assert tlo.thresholds == {0: 0.0, 3: -1.0}
    q = np.array(
        [
            [100.0, 0.0, 0.0, -5.0],  # misses the fuel threshold
            [-100.0, 0.0, 50.0, -0.5],  # meets fuel, misses landing
            [0.0, 1.0, -3.0, -0.9],  # meets both, shaping -3
            [0.0, 0.0, -2.0, -0.8],  # meets both, shaping -2 -> best
        ]
    )
    assert tlo.best(q) == 3
    assert tlo.to_config()["params"]["order"] == ["fuel", "landing", "shaping", "leg_first"]
    assert tlo.to_config()["params"]["thresholds"] == {"landing": 0.0, "fuel": -1.0}


def test_lexicographic_has_no_utility():
    tlo = Lexicographic([0, 1])
    assert not tlo.has_utility
    assert scalarizers.get("linear", weights=[1, 1]).has_utility
    with pytest.raises(NoUtilityError, match="no utility"):
        tlo.utility(np.zeros(2))


def test_lexicographic_thresholds_as_list():
    by_list = Lexicographic([2, 0, 1], thresholds=[1.0, None, 3.0])
    assert by_list.thresholds == {0: 1.0, 2: 3.0}
    assert by_list == Lexicographic([2, 0, 1], thresholds={"0": 1.0, 2: 3.0})


# -- errors ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("make", "fragments"),
    [
        (lambda: Linear([1, 2, 3], objectives=LANDER), ["objectives", "4 names", "expected 3"]),
        (lambda: Chebyshev([1, 1], reference=[0, 0, 0]), ["reference", "[0, 0, 0]", "expected 2"]),
        (lambda: Linear([1, -0.5, 1]), ["weights", "[1, -0.5, 1]", ">= 0"]),
        (lambda: Linear([1, float("nan")]), ["weights", "nan", "NaN"]),
        (lambda: Linear([0, 0, 0]), ["weights", "[0, 0, 0]", "positive sum"]),
        (lambda: Linear([]), ["weights", "[]", "non-empty"]),
        (lambda: Linear("1,0"), ["weights", "'1,0'", "list of numbers"]),
        (lambda: Chebyshev([1, 1], [0, float("inf")]), ["reference", "inf", "finite"]),
        (
            lambda: Lexicographic([0, 1], thresholds={"speed": 1}, objectives=["a", "b"]),
            ["thresholds['speed']", "not an objective", "a, b"],
        ),
        (
            lambda: Lexicographic(["fuel", "landin"], objectives=["landing", "fuel"]),
            ["order", "'landin'", "did you mean 'landing'?", "allowed: landing, fuel"],
        ),
        (lambda: Lexicographic([0, 1], thresholds={5: 1}), ["thresholds[5]", "index 5", "0..1"]),
        (lambda: Lexicographic([0, 1], thresholds={1: 1}), ["thresholds[1]", "last", "allowed: 0"]),
        (lambda: Lexicographic([0, 1], slack={1: 1}), ["slack[1]", "last", "allowed: 0"]),
        (lambda: Lexicographic([0, 1], slack={0: -1}), ["slack[0]", "-1", ">= 0"]),
        (lambda: Lexicographic([0, 1], slack={0: float("inf")}), ["slack[0]", "inf", "finite"]),
        (lambda: Lexicographic([0, 1], slack=[1]), ["slack", "1 entries", "one per objective"]),
        (
            lambda: Lexicographic([0, 1], thresholds={0: float("nan")}),
            ["thresholds[0]", "nan", "number"],
        ),
        (lambda: Lexicographic([0, 0, 1]), ["order", "[0, 0, 1]", "permutation", "exactly once"]),
        (lambda: Lexicographic([0, 2]), ["order", "index 2", "0..1"]),
        (lambda: Lexicographic([]), ["order", "[]", "every objective"]),
        (lambda: Lexicographic(["b", "a"]), ["order", "'b'", "no objective names"]),
        (lambda: scalarizers.get("linear"), ["'linear'", "weights", "needs"]),
        (lambda: scalarizers.get("linear", wieghts=[1]), ["wieghts", "weights, objectives"]),
        (lambda: scalarizers.get("thesis", weights=[1]), ["'thesis'", "weights", "none"]),
        (lambda: scalarizers.simplex_grid(3, 0), ["partitions=0", ">= 1"]),
        (lambda: scalarizers.simplex_grid(0, 3), ["num_objectives=0", ">= 1"]),
        (lambda: scalarizers.dirichlet_weights(3, 4, 0, alpha=0.0), ["alpha=0.0", "> 0"]),
        (lambda: scalarizers.dirichlet_weights(3, 4, 0, alpha=[1, 2]), ["alpha", "expected 3"]),
        (lambda: scalarizers.axis_sweep([1, 1], 2, [0, 1]), ["axis=2", "0..1"]),
        (lambda: scalarizers.axis_sweep([1, 1], 0, [-1]), ["values=[-1]", ">= 0"]),
        (lambda: scalarizers.axis_sweep([0, 1], 1, [1, 0]), ["values[1]", "positive sum"]),
    ],
)
def test_bad_parameters_raise_value_errors_that_say_what_is_allowed(make, fragments):
    with pytest.raises(ValueError) as info:
        make()
    for fragment in fragments:
        assert fragment in str(info.value), (fragment, str(info.value))


def test_bad_shapes_are_reported():
    with pytest.raises(ValueError, match=r"shape \(3, 2\).*length 4 \(landing, leg_first"):
        scalarizers.get("thesis").utility(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"q has shape \(4,\).*\[\.\.\., A, 4\]"):
        scalarizers.get("thesis").best(np.zeros(4))
    with pytest.raises(ValueError, match="at least one action"):
        Lexicographic([0, 1]).best(np.zeros((3, 0, 2)))


def test_unknown_name_lists_the_available_and_suggests_the_closest():
    with pytest.raises(UnknownScalarizerError) as info:
        scalarizers.get("chebychev", weights=[1], reference=[0])
    message = str(info.value)
    assert "'chebychev'" in message and "did you mean 'chebyshev'" in message
    for name in ("chebyshev", "gymnasium", "lexicographic", "linear", "thesis"):
        assert name in message
    assert isinstance(info.value, ValueError) and isinstance(info.value, LookupError)
    with pytest.raises(UnknownScalarizerError, match="available: chebyshev"):
        scalarizers.parse("zzz")


def test_check_compatible():
    thesis = scalarizers.get("thesis")
    thesis.check_compatible(4, LANDER)
    with pytest.raises(ValueError, match="takes 4 objectives.*has 3"):
        thesis.check_compatible(3)
    with pytest.raises(ValueError, match="names and their order must match"):
        thesis.check_compatible(4, ("fuel", "shaping", "leg_first", "landing"))


# -- registry, configs and specs -----------------------------------------------------------------
def test_available_lists_every_builtin_with_its_parameters():
    listing = scalarizers.available()
    assert {"linear", "chebyshev", "lexicographic", "gymnasium", "thesis"} <= set(listing)
    assert listing["linear"]["params"] == {
        "weights": {"required": True},
        "objectives": {"required": False, "default": None},
    }
    assert set(listing["chebyshev"]["params"]) == {
        "weights",
        "reference",
        "objectives",
        "augmentation",
    }
    assert set(listing["lexicographic"]["params"]) == {"order", "thresholds", "objectives", "slack"}
    assert listing["thesis"]["params"] == {}
    assert "max_i" in listing["chebyshev"]["summary"]
    json.dumps(listing)  # JSON-able, for `morl` listings


@pytest.mark.parametrize(
    "scalarizer",
    [
        Linear([1, 0, 1, 1]),
        Linear([0.5, 2], objectives=["speed", "safety"]),
        scalarizers.get("gymnasium"),
        Chebyshev([1, 2, 3], reference=[1.5, 0, -2]),
        Lexicographic([2, 0, 1]),
        Lexicographic([1, 0], thresholds={1: 0.25}, objectives=["a", "b"]),
    ],
    ids=repr,
)
def test_configs_round_trip_through_json(scalarizer):
    config = json.loads(json.dumps(scalarizer.to_config()))
    rebuilt = scalarizers.from_config(config)
    assert rebuilt == scalarizer and hash(rebuilt) == hash(scalarizer)
    assert rebuilt.objectives == scalarizer.objectives
    assert scalarizers.get(config["name"], **config["params"]) == scalarizer


def test_equality_is_by_config():
    assert Linear([1, 2]) == Linear([1.0, 2.0])
    assert Linear([1, 2]) != Linear([2, 1])
    assert Linear([1, 0, 1, 1], LANDER) != scalarizers.get("gymnasium")  # a preset is its name
    assert Linear([1, 1]) != Chebyshev([1, 1], [0, 0])
    assert len({Linear([1, 2]), Linear([1, 2]), Linear([2, 1])}) == 2


def test_from_config_errors_and_shortcuts():
    assert scalarizers.from_config("thesis") == scalarizers.get("thesis")
    thesis = scalarizers.get("thesis")
    assert scalarizers.from_config(thesis) is thesis
    assert scalarizers.from_config({"name": "linear", "params": {"weights": [1]}}) == Linear([1])
    with pytest.raises(ValueError, match="unknown key 'weights'; allowed keys: name, params"):
        scalarizers.from_config({"name": "linear", "weights": [1]})
    with pytest.raises(ValueError, match='no "name"'):
        scalarizers.from_config({"params": {}})
    with pytest.raises(ValueError, match="expected a mapping"):
        scalarizers.from_config(["linear"])


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("thesis", scalarizers.get("thesis")),
        (" linear:[1,0,1,1] ", Linear([1, 0, 1, 1])),
        ("linear:weights=[1,0,1,1]", Linear([1, 0, 1, 1])),
        ('linear:weights=[1, 2]; objectives=["a;b", "c=d"]', Linear([1, 2], ["a;b", "c=d"])),
        ("chebyshev:[1,1];reference=[0,-1]", Chebyshev([1, 1], [0, -1])),
        ("lexicographic:[1,0]", Lexicographic([1, 0])),
        ('lexicographic:order=[1,0];thresholds={"1":0.5}', Lexicographic([1, 0], {1: 0.5})),
        ("lexicographic:thresholds=[0.5,null];order=[0,1]", Lexicographic([0, 1], [0.5, None])),
    ],
)
def test_parse_cli_specs(spec, expected):
    assert scalarizers.parse(spec) == expected


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("linear:weights=1,0", "expected ';' between parameters"),
        ("linear:weights", "not key=value"),
        ("linear:weights=[1,0", "is not JSON"),
        ("lexicographic:order=[0,1];thresholds=fuel", "'thresholds'"),
        ("linear:weights=[1];weights=[2]", "'weights' twice"),
        ("thesis:[1]", "takes no parameters"),
        (":[1]", "has no name"),
    ],
)
def test_parse_errors_say_what_is_wrong(spec, fragment):
    with pytest.raises(ValueError) as info:
        scalarizers.parse(spec)
    assert fragment in str(info.value)
    assert repr(spec.strip()) in str(info.value) or spec == ":[1]"


def test_register_in_process():
    scalarizers.register("double_weights", lambda weights: Linear(2 * np.asarray(weights)))
    try:
        assert scalarizers.get("double_weights", weights=[1, 2]) == Linear([2, 4])
        assert scalarizers.available()["double_weights"]["source"] == "registered"
        with pytest.raises(ValueError, match="registered already"):
            scalarizers.register("double_weights", Linear)
        with pytest.raises(ValueError, match="built-in"):
            scalarizers.register("linear", Linear)
    finally:
        scalarizers.unregister("double_weights")
    with pytest.raises(UnknownScalarizerError):
        scalarizers.get("double_weights", weights=[1])


# -- weight generators -------------------------------------------------------------------------
@pytest.mark.parametrize(("d", "p"), [(1, 3), (2, 4), (3, 2), (4, 5)])
def test_simplex_grid_is_the_even_grid(d, p):
    grid = scalarizers.simplex_grid(d, p)
    assert grid.shape == (comb(p + d - 1, d - 1), d)
    assert np.all(grid >= 0)
    np.testing.assert_array_equal(grid.sum(axis=1), 1.0)
    steps = grid * p
    np.testing.assert_array_equal(steps, np.round(steps))  # every entry is k / p
    assert len({tuple(row) for row in grid}) == len(grid)  # no duplicates, so all points


def test_dirichlet_weights_are_seeded_and_on_the_simplex():
    a = scalarizers.dirichlet_weights(4, 50, seed=7)
    b = scalarizers.dirichlet_weights(4, 50, seed=7)
    c = scalarizers.dirichlet_weights(4, 50, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.shape == (50, 4) and np.all(a >= 0)
    np.testing.assert_allclose(a.sum(axis=1), 1.0)
    peaked = scalarizers.dirichlet_weights(3, 2000, seed=0, alpha=[50.0, 50.0, 100.0])
    np.testing.assert_allclose(peaked.mean(axis=0), [0.25, 0.25, 0.5], atol=0.01)


def test_axis_sweep_varies_one_component():
    grid = scalarizers.axis_sweep([5, 50, 1, 1], 1, [0, 25, 100])
    np.testing.assert_array_equal(grid, [[5, 0, 1, 1], [5, 25, 1, 1], [5, 100, 1, 1]])
    for row in grid:
        Linear(row)  # every row is valid weights


def test_a_parameter_called_name_reaches_the_factory():
    scalarizers.register("labelled", lambda name, weights: Linear(weights, objectives=[name]))
    try:
        labelled = scalarizers.from_config(
            {"name": "labelled", "params": {"name": "x", "weights": [1]}}
        )
        assert labelled == Linear([1], objectives=["x"])
    finally:
        scalarizers.unregister("labelled")


# -- one spec grammar, and scalarizers called as their utility ----------------------------------
@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("linear:[1,2,3,4]", Linear([1, 2, 3, 4])),
        ("linear:weights=[1,0,1,1]", Linear([1, 0, 1, 1])),
        (" thesis ", scalarizers.get("thesis")),
        ("chebyshev:[1,1];reference=[0,-1]", Chebyshev([1, 1], [0, -1])),
        ('lexicographic:order=[1,0];thresholds={"1":0.5}', Lexicographic([1, 0], {1: 0.5})),
    ],
)
def test_get_accepts_every_spec_that_parse_accepts(spec, expected):
    assert scalarizers.get(spec) == expected == scalarizers.parse(spec)


def test_get_with_keywords_still_works_and_refuses_params_given_twice():
    assert scalarizers.get("linear", weights=[1, 2]) == Linear([1, 2])
    with pytest.raises(ValueError, match=r"'linear:\[1,2\]' already gives its parameters"):
        scalarizers.get("linear:[1,2]", objectives=["a", "b"])
    with pytest.raises(ValueError, match="expected ';' between parameters"):
        scalarizers.get("linear:weights=1,0")


def test_a_scalarizer_called_on_values_is_its_utility():
    v = np.array([[-100.0, 1.0, 2.0, -0.3], [10.0, 0.0, 0.0, 0.0]])
    for scalarizer in (Linear([1, 0, 1, 1]), Chebyshev([1, 2, 1, 1], [0, 0, 0, 0])):
        np.testing.assert_array_equal(scalarizer(v), scalarizer.utility(v))
    assert scalarizers.get("thesis")([1, 1, 0, 0]) == 55.0
    with pytest.raises(NoUtilityError, match=r"'lexicographic' ranks actions .* use best\(q\)"):
        Lexicographic([1, 0])(np.zeros(2))


def test_a_scalarizer_instance_is_not_taken_for_a_factory():
    with pytest.raises(ValueError, match="expected a Scalarizer subclass or a callable"):
        scalarizers.register("an_instance", Linear([1]))
