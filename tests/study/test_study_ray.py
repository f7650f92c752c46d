"""The Ray backend (a real local instance, 2 CPUs) gives the local backend's results, with
or without populations."""

from __future__ import annotations

import json

from study_files import cartpole_study

from morl.study.runner import run_study


def test_ray_backend_matches_local_backend_with_and_without_populations(tmp_path, capsys):
    results = {}
    # A population of 2 (and one run alone) travels to Ray as one task; its members are the
    # runs that the local backend trains one by one.
    for backend, population in (("local", "off"), ("ray", "off"), ("ray", 2), ("local", 2)):
        name = f"{backend}-{population}"
        study = tmp_path / f"{name}.yaml"
        study.write_text(
            cartpole_study(
                "backends", 1000, output=tmp_path / name, seeds=(0, 1, 2), evaluation_episodes=3
            )
        )
        status = run_study(
            study,
            backend=backend,
            workers=2,
            population=population,
            progress=False,
            analyse=False,
        )
        assert status == 0
        runs = tmp_path / name / "backends" / "runs"
        results[name] = {
            run.name: (
                json.loads((run / "final_evaluation.json").read_text()),
                (run / "episodes.csv").read_bytes(),
                (run / "evaluations.csv").read_bytes(),
            )
            for run in runs.iterdir()
            if (run / "done.json").is_file()
        }
    out = capsys.readouterr().out
    assert "backends: 3 runs, 0 already done, 3 to run (backend ray, 2 workers)" in out
    assert (
        "backends: 3 runs, 0 already done, 3 to run "
        "(backend ray, 2 workers; 1 population of 2 runs, 1 runs alone)"
    ) in out
    reference = results["local-off"]
    assert len(reference) == 3
    for name, found in results.items():
        assert found.keys() == reference.keys(), name
        for run_id, (final, episodes, evaluations) in reference.items():
            other_final, other_episodes, other_evaluations = found[run_id]
            assert other_final == final, (name, run_id)
            assert other_episodes == episodes, (name, run_id)
            assert other_evaluations == evaluations, (name, run_id)
    # Different seeds, different runs: the comparison is not between two copies of one run.
    finals = [final["returns"] for final, _, _ in reference.values()]
    assert finals[0] != finals[1]
