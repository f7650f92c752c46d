"""The Ray backend (a real local instance, 2 CPUs) gives the local backend's results."""

from __future__ import annotations

import json

from morl.study.runner import run_study

STUDY = """\
name: backends
output: {output}
envs:
  - id: CartPole-v1
agents:
  - preset: dqn
scalarizers:
  - name: linear
    params: {{weights: [1]}}
seeds: [0, 1]
steps: 1000
evaluation: {{every: 500, episodes: 3}}
pareto:
  reference: [0]
"""


def test_ray_backend_matches_local_backend(tmp_path, capsys):
    results = {}
    for backend in ("local", "ray"):
        study = tmp_path / f"{backend}.yaml"
        study.write_text(STUDY.format(output=tmp_path / backend))
        status = run_study(study, backend=backend, workers=2, progress=False, analyse=False)
        assert status == 0
        runs = tmp_path / backend / "backends" / "runs"
        results[backend] = {
            run.name: (
                json.loads((run / "final_evaluation.json").read_text()),
                (run / "episodes.csv").read_bytes(),
                (run / "evaluations.csv").read_bytes(),
            )
            for run in runs.iterdir()
            if (run / "done.json").is_file()
        }
    out = capsys.readouterr().out
    assert "backends: 2 runs, 0 already done, 2 to run (backend ray, 2 workers)" in out
    assert len(results["local"]) == 2
    assert results["ray"].keys() == results["local"].keys()
    for run_id, (final, episodes, evaluations) in results["local"].items():
        ray_final, ray_episodes, ray_evaluations = results["ray"][run_id]
        assert ray_final == final
        assert ray_episodes == episodes
        assert ray_evaluations == evaluations
    # Different seeds, different runs: the comparison is not between two copies of one run.
    finals = [final["returns"] for final, _, _ in results["local"].values()]
    assert finals[0] != finals[1]
