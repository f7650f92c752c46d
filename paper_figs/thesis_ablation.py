"""Which of the thesis's settings changed a verdict: for every claim of ``thesis.py`` whose
verdict differs between the thesis's own settings (``out/thesis.json``) and the earlier ones
(``out/thesis_earlier_settings.json``), each setting that differs between the two is put back
to its earlier value alone, on the claim's agents, and the claim is judged again. A setting
whose reversal undoes the new verdict is one the verdict rests on; the report names each.

The reverted runs are one study per length: ``thesis-ablation`` (the thesis study's steps, for
the claims of figures 4.1 to 4.6) and ``thesis-ablation-long`` (figure 4.7's). Every other
agent of a claim keeps the thesis study's own runs, which train bit for bit as they would
beside the reverted ones (a population's members equal their solo runs). Run ``thesis.py``
first: this script reads its results. ``out/thesis_ablation.json``: each claim's verdict under
each reversal, with the values it rests on.

    .venv/bin/python paper_figs/thesis_ablation.py [--quick]
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import thesis
from common import (
    OUT,
    RESULTS,
    Budget,
    finished_runs,
    keep_runs,
    parse_budget,
    run_study_text,
    study_file,
    write_numbers,
)

from morl.agents.registry import make_config


@dataclass(frozen=True)
class Inputs:
    """What one claim reads: its agents' runs under these weightings, of the thesis study or
    of figure 4.7's longer one."""

    agents: tuple[str, ...]
    weightings: tuple[str, ...]
    long: bool = False


CLAIM_INPUTS = {  # as thesis.claims reads them
    thesis.ONLY_PDQN: Inputs(thesis.DQN_FAMILY, ("gymnasium",)),
    thesis.DQN_NOT_MUCH_BETTER: Inputs(("basic_dqn", "dqn"), ("gymnasium",)),
    thesis.CUSTOM_HARDER: Inputs(thesis.DQN_FAMILY, thesis.WEIGHTINGS),
    thesis.NO_CONVERGENCE_AT_2000: Inputs(thesis.DQN_FAMILY, ("thesis",)),
    thesis.PDQN_LONG: Inputs(("pdqn",), ("thesis",), long=True),
}


@dataclass(frozen=True)
class Revert:
    """One setting of the thesis presets put back to its earlier value."""

    thesis_value: str
    earlier_value: str
    overrides: dict[str, Any]

    def applies_to(self, preset: str) -> bool:
        """Whether the preset's setting differs from the earlier value at all."""
        return make_config(preset).to_dict() != make_config(preset, self.overrides).to_dict()


# The earlier PDQN's priorities: the per_dqn preset's values of every priority option the
# thesis's pdqn sets.
_THESIS_PDQN, _EARLIER_PDQN = make_config("pdqn").to_dict(), make_config("per_dqn").to_dict()
EARLIER_PRIORITIES = {
    key: value
    for key, value in _EARLIER_PDQN.items()
    if key.startswith("priority_") and value != _THESIS_PDQN[key]
}
# Each setting in which the thesis presets differ from the earlier ones (REPORT.md's settings
# table, which traces each to its line), by a short name used in labels: the explorer
# (001:629-634), the 1,000-step limit stored as terminal (the thesis's lander reports it as
# done), BasicDQN's update clock and its bootstrap inside the gradient (001:615-627; RLZoo
# v0.1.7's basic_dqn.jl), PDQN's priorities (001:896; RLZoo v0.1.7's prioritized_dqn.jl).
REVERTS = {
    "exploration": Revert(
        "0.01 + 0.99 exp(-t / 3000)",
        "geometric decay to 0.01 at step 3,000",
        {"epsilon_schedule": "exponential"},
    ),
    "time-limits": Revert(
        "the 1,000-step limit learned as terminal",
        "bootstrapped through the limit",
        {"bootstrap_truncated": True},
    ),
    "update-clock": Revert(
        "BasicDQN: a gradient step every transition", "every 4 transitions", {"train_every": 4}
    ),
    "residual-gradient": Revert(
        "BasicDQN: the gradient through its bootstrap",
        "a semi-gradient",
        {"bootstrap_gradient": False},
    ),
    "priorities": Revert(
        "PDQN: ReinforcementLearning.jl's priorities",
        "Schaul et al.'s proportional PER (the per_dqn preset)",
        EARLIER_PRIORITIES,
    ),
}
STUDIES = ("thesis-ablation", "thesis-ablation-long")


def changed_claims() -> list[str]:
    """The claims whose verdict at the published budget differs between the thesis's own
    settings and the earlier ones."""
    paths = [OUT / "thesis.json", OUT / "thesis_earlier_settings.json"]
    for path in paths:
        if not path.is_file():
            raise SystemExit(f"{path}: missing; run paper_figs/thesis.py first")
    now, earlier = (json.loads(path.read_text())["claims"] for path in paths)
    return [
        claim
        for claim, result in now.items()
        if claim in earlier and result["holds"] != earlier[claim]["holds"]
    ]


def label(agent: str, revert: str) -> str:
    """The study label of ``agent``'s runs with ``revert`` put back."""
    return f"{agent}-{revert}"


def study_texts(budget: Budget, claims: list[str]) -> dict[str, str]:
    """The ablation's study files, by study name (with the budget's suffix): one entry per
    agent and reversal that a changed claim reads, under the weightings it reads."""
    entries: dict[bool, dict[str, dict]] = {False: {}, True: {}}
    for claim in claims:
        inputs = CLAIM_INPUTS[claim]
        for name, revert in REVERTS.items():
            for agent in inputs.agents:
                if not revert.applies_to(agent):
                    continue
                entry = entries[inputs.long].setdefault(
                    label(agent, name),
                    {
                        "preset": agent,
                        "overrides": dict(revert.overrides),  # a copy: no YAML anchors
                        "label": label(agent, name),
                        "scalarizers": [],
                    },
                )
                entry["scalarizers"] += [
                    w for w in inputs.weightings if w not in entry["scalarizers"]
                ]
    texts = {}
    for study, long in zip(STUDIES, (False, True), strict=True):
        if not entries[long]:
            continue
        agents = list(entries[long].values())
        weightings = tuple(dict.fromkeys(w for entry in agents for w in entry["scalarizers"]))
        name = study + budget.suffix
        texts[name] = study_file(
            "thesis_ablation.py",
            name,
            thesis.budgets(budget)["thesis-pdqn-long" if long else "thesis"],
            [{"id": "morl/MOLunarLander-v0"}],
            agents,
            scalarizers=tuple({"name": w} for w in weightings),
            pareto={"objectives": ["landing", "leg_first"], "reference": [-150, -1.5]},
        )
    return texts


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], thesis.FULL, thesis.QUICK)
    claims = changed_claims()
    roots, seconds = {}, 0.0
    for study, text in study_texts(budget, claims).items():
        roots[study.removesuffix(budget.suffix)], took = run_study_text(study, text)
        seconds += took
    thesis_roots = {study: RESULTS / (study + budget.suffix) for study in thesis.STUDIES}
    results = numbers(thesis_roots | roots, budget, claims)
    results["wall_seconds"] = seconds
    write_numbers(f"thesis_ablation{budget.suffix}", results)
    if not budget.quick:
        keep_runs(roots.values())
    for claim, result in results["claims"].items():
        undone = ", ".join(result["undone_by"]) or "no single setting"
        print(f"{claim}: {'holds' if result['holds'] else 'does not hold'}; undone by {undone}")


def report_numbers(rooted: Callable[[str], Path]) -> dict:
    """The published budget's numbers, from the folders ``rooted`` gives each study (the
    kept copies in git, for the test that recomputes REPORT.md)."""
    claims = changed_claims()
    studies = (*thesis.STUDIES, *(s for s in STUDIES if s in study_names(thesis.FULL, claims)))
    return numbers({study: rooted(study) for study in studies}, thesis.FULL, claims)


def study_names(budget: Budget, claims: list[str]) -> list[str]:
    """The ablation's studies that ``claims`` need, without the budget's suffix."""
    return [name.removesuffix(budget.suffix) for name in study_texts(budget, claims)]


def numbers(roots: dict, budget: Budget, claims: list[str]) -> dict:
    """Each changed claim judged with the thesis's settings, and again with each setting put
    back alone: the values and verdict of each, and which reversals undo the verdict."""
    base = thesis.numbers({study: roots[study] for study in thesis.STUDIES}, budget)
    base_runs = finished_runs(roots["thesis"])
    long_root = roots["thesis-pdqn-long"]
    long_last = thesis.last_rewards(long_root, finished_runs(long_root))
    long_steps = thesis.LONG_STEPS[budget.quick]
    earlier = json.loads((OUT / "thesis_earlier_settings.json").read_text())["claims"]
    results: dict = {
        "budget": base["budget"],
        "long_budget": thesis.budgets(budget)["thesis-pdqn-long"].label,
        "claims": {},
    }
    for claim in claims:
        inputs = CLAIM_INPUTS[claim]
        root = roots[STUDIES[inputs.long]]
        runs = finished_runs(root)
        now = base["claims"][claim]
        entry: dict = {
            "holds": now["holds"],
            "earlier_holds": earlier[claim]["holds"],
            "values": now["values"],
            "reverts": {},
        }
        for name, revert in REVERTS.items():
            reverted = [agent for agent in inputs.agents if revert.applies_to(agent)]
            if not reverted:
                continue
            agents, table, last = copy.deepcopy(base["agents"]), base_runs, long_last
            chosen = runs[runs["agent"].isin([label(a, name) for a in reverted])]
            for agent in reverted:
                mine = chosen[chosen["agent"] == label(agent, name)]
                if inputs.long:
                    last = thesis.last_rewards(root, mine)
                    continue
                for weighting in inputs.weightings:
                    group = mine[mine["scalarizer"] == weighting]
                    agents[agent][weighting] = thesis.group_numbers(root, group)
            if not inputs.long:
                # The reverted runs stand in for the thesis study's runs of the same agents.
                table = pd.concat([base_runs[~base_runs["preset"].isin(reverted)], chosen])
            judged = thesis.claims(agents, table, last, long_steps)[claim]
            entry["reverts"][name] = {
                "thesis_value": revert.thesis_value,
                "earlier_value": revert.earlier_value,
                "agents": reverted,
                "runs": len(chosen),
                "values": judged["values"],
                "holds": judged["holds"],
            }
        entry["undone_by"] = [
            name for name, result in entry["reverts"].items() if result["holds"] != now["holds"]
        ]
        results["claims"][claim] = entry
    return results


if __name__ == "__main__":
    main()
