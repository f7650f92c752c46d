"""Third-party scalarizers arrive through the entry-point group ``morl.scalarizers``."""

from __future__ import annotations

import json
import sys
import textwrap
import uuid
from pathlib import Path

import numpy as np
import pytest

from morl import scalarizers
from morl.scalarizers import UnknownScalarizerError

PLUGIN_MODULE = '''
"""A throwaway third-party scalarizer package."""

import numpy as np

from morl.scalarizers import Linear, Scalarizer


class WorstCase(Scalarizer):
    """Worst objective: ``u(v) = min_i v_i``."""

    name = "{name}"

    def __init__(self, num_objectives: int, objectives=None):
        super().__init__(num_objectives, objectives)

    def utility(self, v):
        return np.min(self.as_values(v), axis=-1)[()]

    def params(self):
        objectives = list(self.objectives) if self.objectives is not None else None
        return {{"num_objectives": self.num_objectives, "objectives": objectives}}


def not_a_scalarizer(**params):
    return "oops"


def takeover(**params):
    return Linear([123.0])
'''


def _write_distribution(root: Path, name: str) -> str:
    """Install, as files, a distribution declaring scalarizer ``name``; return its module name."""
    module = f"morl_plugin_{name}"
    (root / f"{module}.py").write_text(textwrap.dedent(PLUGIN_MODULE.format(name=name)))
    dist_info = root / f"{module}-1.0.dist-info"
    dist_info.mkdir()
    (dist_info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {module.replace('_', '-')}\nVersion: 1.0\n"
    )
    (dist_info / "entry_points.txt").write_text(
        f"[morl.scalarizers]\n"
        f"{name} = {module}:WorstCase\n"
        f"{name}_broken = {module}:not_a_scalarizer\n"
        f"linear = {module}:takeover\n"
    )
    return module


@pytest.fixture
def plugin_root(tmp_path, monkeypatch):
    """A folder for throwaway distributions; sys.path and sys.modules are restored afterwards."""
    root = tmp_path / "site"
    root.mkdir()
    modules_before = set(sys.modules)
    monkeypatch.setattr(sys, "path", list(sys.path))
    yield root
    for module in set(sys.modules) - modules_before:
        if module.startswith("morl_plugin_"):
            del sys.modules[module]
    scalarizers.refresh()


def test_a_distribution_on_sys_path_is_found_by_name(plugin_root):
    name = f"worst_case_{uuid.uuid4().hex[:8]}"
    _write_distribution(plugin_root, name)
    sys.path.insert(0, str(plugin_root))

    worst = scalarizers.get(name, num_objectives=3)
    assert type(worst).__name__ == "WorstCase" and worst.name == name
    q = np.array([[[1.0, 5.0, 2.0], [3.0, 3.0, 4.0]], [[0.0, 0.0, 0.0], [9.0, -1.0, 9.0]]])
    np.testing.assert_array_equal(worst.utility(q), [[1.0, 3.0], [0.0, -1.0]])
    np.testing.assert_array_equal(worst.best(q), [1, 0])

    config = json.loads(json.dumps(worst.to_config()))
    assert config == {"name": name, "params": {"num_objectives": 3, "objectives": None}}
    assert scalarizers.from_config(config) == worst
    assert scalarizers.parse(f"{name}:num_objectives=3") == worst

    listing = scalarizers.available()
    assert listing[name]["source"] == f"plugin morl_plugin_{name}:WorstCase"
    assert listing[name]["params"]["num_objectives"] == {"required": True}
    assert listing[name]["summary"] == "Worst objective: ``u(v) = min_i v_i``."

    # Built-in names win over plugins that claim them.
    assert scalarizers.get("linear", weights=[1, 2]) == scalarizers.Linear([1, 2])
    assert listing["linear"]["source"] == "built-in"


def test_a_distribution_installed_after_a_lookup_is_found(plugin_root):
    # The folder is on sys.path before the distribution exists, and a failed look-up has
    # scanned it: the registry must not keep that stale answer.
    name = f"late_{uuid.uuid4().hex[:8]}"
    sys.path.insert(0, str(plugin_root))
    with pytest.raises(UnknownScalarizerError, match=f"unknown scalarizer '{name}'"):
        scalarizers.get(name, num_objectives=2)
    _write_distribution(plugin_root, name)
    assert scalarizers.get(name, num_objectives=2).best(np.array([[0.0, 1.0], [0.5, 0.5]])) == 1


def test_a_removed_path_entry_removes_its_plugins(plugin_root):
    name = f"gone_{uuid.uuid4().hex[:8]}"
    _write_distribution(plugin_root, name)
    sys.path.insert(0, str(plugin_root))
    assert name in scalarizers.available()
    sys.path.remove(str(plugin_root))
    with pytest.raises(UnknownScalarizerError):
        scalarizers.get(name, num_objectives=2)


def test_a_plugin_that_returns_no_scalarizer_is_reported(plugin_root):
    name = f"bad_{uuid.uuid4().hex[:8]}"
    _write_distribution(plugin_root, name)
    sys.path.insert(0, str(plugin_root))
    with pytest.raises(TypeError, match=f"'{name}_broken'.*returned 'oops'.*Scalarizer"):
        scalarizers.get(f"{name}_broken")
