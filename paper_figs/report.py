"""Write ``paper_figs/REPORT.md`` from the numbers the scripts left in ``paper_figs/out/``:
each published figure or claim beside ours, with the budget, the wall time and the verdict.

    .venv/bin/python paper_figs/report.py
"""

from __future__ import annotations

import json

from common import HERE, OUT


def _spread(value: dict) -> str:
    """A median [min, max] cell of ``common.median_spread``'s numbers."""
    return f"{value['median']:.1f} [{value['min']:.1f}, {value['max']:.1f}]"


def _duration(value: dict) -> str:
    """A median [min, max] cell of ``common.run_wall_seconds``'s numbers: in seconds where
    every run took under two minutes, else in minutes."""
    if value["max"] < 120:
        return f"{value['median']:.0f} [{value['min']:.0f}, {value['max']:.0f}] s"
    return f"{value['median'] / 60:.1f} [{value['min'] / 60:.1f}, {value['max'] / 60:.1f}] min"


# How the report's per-run wall times are taken (the runs' clocks are in their run.json).
RUN_WALL = (
    "Wall time per run: each run's own training clock, median [min, max] over "
    "seeds (runs trained together in a population share its clock, so each shows the "
    "population's time)."
)


def _value(value: object) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k}: {_value(v)}" for k, v in value.items())
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def thesis_section(numbers: dict, name: str) -> list[str]:
    """The thesis's claims beside ours."""
    tag = "-quick" if name.endswith("-quick") else ""  # the figures' names carry the budget
    lines = [
        f"## The thesis: BasicDQN, DQN, PDQN and A2C on the lander (`{name}`)",
        "",
        f"Budget: {numbers['budget']}; figure 4.7's PDQN run is longer (see its figure; wall "
        f"time per run {_duration(numbers['long_wall_seconds'])}). {RUN_WALL} Wall time "
        f"of the script's last call: {numbers['wall_seconds'] / 60:.1f} min (a call whose "
        "runs were already done only re-analyses them). Figures: "
        f"`out/thesis_fig4_1{tag}.png` to `out/thesis_fig4_7{tag}.png`; "
        "the A2C row (the thesis has no figure of it): "
        f"`out/thesis_figa2c_gymnasium{tag}.png` and `out/thesis_figa2c_thesis{tag}.png`.",
        "",
        "| the thesis's claim | measured as | ours | holds here |",
        "| --- | --- | --- | --- |",
    ]
    for claim, result in numbers["claims"].items():
        verdict = "yes" if result["holds"] else "**no**"
        lines.append(f"| {claim} | {result['measure']} | {_value(result['values'])} | {verdict} |")
    lines += ["", "Final evaluations (median over seeds, min to max in brackets):", ""]
    lines += [
        "| agent | weighting | Gymnasium score | own utility | landing rate | wall time per run |"
    ]
    lines += ["| --- | --- | --- | --- | --- | --- |"]
    for agent, entry in numbers["agents"].items():
        for weighting, values in entry.items():
            cells = []
            for key in ("final_gymnasium_score", "final_utility", "final_landing_rate"):
                v = values[key]
                cells.append(_spread(v))
            cells.append(_duration(values["wall_seconds"]))
            lines.append(f"| {agent} | {weighting} | " + " | ".join(cells) + " |")
    lines.append("")
    if "QUICK" in numbers["budget"]:
        lines += [
            "This is the quick budget: the runs are a fraction of the thesis's, so a claim "
            "that needs a converged agent cannot hold here; `make figs` runs the published "
            "budget.",
            "",
        ]
    else:
        lines += ["Where the gaps come from:", ""]
        lines += [f"- {note}" for note in thesis_gaps(numbers)]
        lines.append("")
    return lines


def thesis_gaps(numbers: dict) -> list[str]:
    """One explanation per claim, from the measured numbers (and the peer runs that tell the
    setting from the implementation)."""
    agents = numbers["agents"]

    def score(agent: str, weighting: str = "gymnasium") -> float:
        return agents[agent][weighting]["final_gymnasium_score"]["median"]

    def rate(agent: str, weighting: str) -> float:
        return agents[agent][weighting]["final_landing_rate"]["median"]

    best = max(agents, key=score)
    spread = {a: agents[a]["gymnasium"]["last_episodes_reward_std"]["median"] for a in agents}
    converged = [a for a in agents if score(a) >= 200]
    peers = (
        "The thesis's settings do not converge in stable-baselines3's DQN either, on this "
        "lander or on Box2D's (`benchmarks/RESULTS.md`, \"The thesis settings, beside SB3's "
        'DQN"), so the gap is the setting at this budget rather than this implementation. '
        "With `--hyperparams tuned` dqn and pdqn each end above 200 (median of 3 seeds; "
        '`benchmarks/RESULTS.md`, "Tuned settings").'
    )
    notes = [
        (
            "Convergence: no agent's median final score reaches 200 "
            f"(best: {best}, {score(best):.1f}; pdqn {score('pdqn'):.1f}). " + peers
        )
        if not converged
        else f"Convergence: the median final score reaches 200 for {', '.join(converged)}.",
        "DQN against BasicDQN: "
        + ("more" if spread["dqn"] < spread["basic_dqn"] else "not more")
        + f" stable (a spread of {spread['dqn']:.0f} against {spread['basic_dqn']:.0f} over "
        f"the last 100 training episodes) and {score('dqn') - score('basic_dqn'):+.0f} in "
        "median final score, "
        + (
            'so much better, not "not much better", here.'
            if score("dqn") - score("basic_dqn") >= 50
            else "so not much better, as the thesis says."
        ),
    ]
    lower_score = [a for a in agents if score(a, "thesis") < score(a)]
    lower_rate = [a for a in agents if rate(a, "thesis") < rate(a, "gymnasium")]
    never = [a for a in agents if rate(a, "thesis") == rate(a, "gymnasium") == 0.0]
    notes.append(
        "The custom lander: the landing rate is lower under the thesis weighting for "
        f"{', '.join(lower_rate) or 'no agent'}"
        + (
            f"; {', '.join(never)} {'lands' if len(never) == 1 else 'land'} under neither "
            "weighting, so the rate cannot show it"
            if never
            else ""
        )
        + ". By the median final Gymnasium score (not the measure chosen, shown as evidence) "
        "the thesis weighting leaves "
        + (
            f"every agent worse ({len(agents)} of {len(agents)})"
            if len(lower_score) == len(agents)
            else f"{', '.join(lower_score) or 'no agent'} worse"
        )
        + "."
    )
    long_claim = next(v for k, v in numbers["claims"].items() if k.startswith("PDQN on the custom"))
    high, low = long_claim["values"][">= 600"], long_claim["values"]["<= -200"]
    if high > 0 and low > 0:
        modes = "the two modes the thesis describes are there" + (
            ', but the high one is under the quarter of episodes read as "consistently".'
            if high < 0.25
            else "."
        )
    else:
        missing = "high (600)" if high == 0 else "low (-200)"
        modes = f"the {missing} mode the thesis describes is missing."
    notes.append(
        f"PDQN on the custom lander over the longer run: {high:.0%} of the last 100 training "
        f"episodes reach 600 and {low:.0%} fall to -200 or below: " + modes
    )
    return notes


def tutorial_section(numbers: dict, name: str) -> list[str]:
    """The TF-Agents tutorial's average return beside ours."""
    final, best = numbers["final_average_return"], numbers["best_average_return"]
    reached = [step for step in numbers["first_step_at_published"].values() if step is not None]
    gap = (
        "Every seed ends at the plateau."
        if final["min"] >= numbers["published"]
        else f"{len(reached)} of {final['seeds']} seeds reach the plateau at some evaluation; "
        "the final evaluation is below it where the table says so."
    )
    gap += (
        " The tutorial's curve starts at iteration 0 with the untrained policy; ours starts at "
        "the first evaluation (1,000 steps), with the random policy's return as its floor. Its "
        "100 initial steps are taken by a random policy, as ours are (`random_steps`)."
    )
    return [
        f"## The TF-Agents DQN tutorial, CartPole-v0 (`{name}`)",
        "",
        f"Budget: {numbers['budget']}. {RUN_WALL} Wall time of the script's last call: "
        f"{numbers['wall_seconds']:.0f} s. Figure: "
        f"`out/{name}.png`.",
        "",
        "| | published | ours: median [min, max] over seeds |",
        "| --- | --- | --- |",
        f"| average return of 10 episodes, at the end | {numbers['published']:g} (the plot's "
        f"plateau) | {_spread(final)} |",
        f"| best evaluation | | {_spread(best)} |",
        f"| random policy | computed in the tutorial, no figure | {numbers['random_average_return']:.1f} |",
        f"| first step at the plateau | | {', '.join(f'{s:,.0f}' for s in reached) or 'never'} |",
        f"| wall time per run | | {_duration(numbers['run_wall_seconds'])} |",
        "",
        gap,
        "",
    ]


def cleanrl_section(numbers: dict, name: str) -> list[str]:
    """CleanRL's DQN, PPO or DDPG table beside ours."""
    rows = numbers["rows"]
    agents = sorted({row["agent"].removeprefix("cleanrl-").upper() for row in rows})
    window = rows[0]["last_training_episodes"]
    seconds = numbers["wall_seconds"]
    wall = (
        "none (it trained nothing: `--finished-only`)"
        if seconds is None
        else f"{seconds / 60:.1f} min"
    )
    lines = [
        f"## CleanRL's {' and '.join(agents)} table (`{name}`)",
        "",
        f"Budget: {numbers['budget']}. {RUN_WALL} Wall time of the script's last call: {wall}. "
        f"Figure: `out/{name}.png`. CleanRL reports "
        "the training episodes' return (mean +- std over seeds); ours: the mean of the last "
        f"{window} training episodes and the final greedy evaluation, median [min, max] over "
        "seeds. The gap is ours (training) minus CleanRL's; within 2 std means within twice "
        "CleanRL's spread over seeds, or 10, whichever is larger.",
        "",
        f"| agent | env | CleanRL | ours, last {window} training episodes | ours, final "
        "evaluation | gap | wall time per run |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    outside = []
    for row in rows:
        last = row["training_return"]
        final = row["final_evaluation"]
        gap = last["median"] - row["published"]
        within = abs(gap) <= max(2 * row["published_std"], 10.0)
        verdict = "within 2 std" if within else f"**{gap:+.1f}**"
        if not within:
            outside.append(f"{row['agent']} on {row['env']}")
        lines.append(
            f"| {row['agent']} | {row['env']} | {row['published']:g} +- {row['published_std']:g} "
            f"| {_spread(last)} | {_spread(final)} | {verdict} | {_duration(row['wall_seconds'])} |"
        )
    lines.append("")
    finished, planned = _runs(numbers)
    if finished < planned:
        seeds = ", ".join(f"{row['env']} {row['final_evaluation']['seeds']}" for row in rows)
        lines += [
            f"**Partial: {finished} of {planned} runs finished** (seeds per env: {seeds}); "
            "the medians are over the finished seeds, and an env without one has no row.",
            "",
        ]
    if "QUICK" in numbers["budget"]:
        lines += ["This is the quick budget: a fraction of CleanRL's, so the gaps say little.", ""]
    elif outside:
        lines += [f"Outside CleanRL's spread: {', '.join(outside)}.", ""]
    else:
        so_far = " so far" if finished < planned else ""
        lines += [f"Every row is within CleanRL's spread over seeds{so_far}.", ""]
    return lines


def _runs(numbers: dict) -> tuple[int, int]:
    """Finished and planned runs behind a script's numbers (all of them where not recorded)."""
    runs = numbers.get("runs")
    return (1, 1) if runs is None else (runs["finished"], runs["planned"])


def _episodes(value: float | None, solved: bool = True) -> str:
    if value is None:
        return "not solved"
    return f"{value:.0f}" if solved else f"> {value:.0f} (not solved)"


def course_section(numbers: dict, name: str) -> list[str]:
    """The course report's episodes to solve and returns beside ours."""
    lines = [
        f"## The course report: episodes to solve (`{name}`)",
        "",
        f"Budget: {numbers['budget']} per run. Wall time of the script's last call: "
        f"{numbers['wall_seconds'] / 60:.1f} min. {RUN_WALL} Solved: Gymnasium's reward "
        "threshold as the mean of 100 training episodes (the report does not state its own). "
        "Episodes to solve as the report counts them: on the seeds' mean curve (a masked mean "
        "where runs have different numbers of episodes), the first episode at which the mean "
        "of the last 100 reaches the threshold, minus 100; where that curve never gets there, "
        "the number of episodes it has, a lower bound. Each seed's own count is beside it.",
        "",
        "| setting | env | published | ours: episodes to solve (seeds' mean curve) | per seed "
        "| best mean of 100 training episodes | final evaluation | gap | wall time per run |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in numbers["rows"]:
        published, final = row["published"], row["final_evaluation"]
        curve, curve_solved = row["episodes_to_solve_mean_curve"], row["mean_curve_solved"]
        ours = _episodes(curve, curve_solved)
        per_seed = ", ".join(_episodes(x) for x in row["episodes_to_solve_per_seed"])
        shown, gap = "-", ""
        if "episodes_to_solve" in published:
            shown = f"{published['episodes_to_solve']} episodes"
            gap = (
                f"{curve - published['episodes_to_solve']:+.0f} episodes"
                if curve_solved
                else "**not solved within the budget**"
            )
        elif "final_return" in published:
            shown = f"about {published['final_return']} (final return)"
            gap = f"{final['median'] - published['final_return']:+.1f}"
        lines.append(
            f"| {row['setting']} ({row['preset']}) | {row['env']} | {shown} | {ours} "
            f"| {per_seed} | {_spread(row['best_window_mean'])} | {_spread(final)} | {gap} "
            f"| {_duration(row['wall_seconds'])} |"
        )
    lines.append("")
    if "QUICK" in numbers["budget"]:
        lines += ["This is the quick budget: no setting is expected to solve at it.", ""]
    else:
        lines += ["Where the gaps come from:", ""]
        lines += [f"- {note}" for note in course_gaps(numbers["rows"])]
        lines.append("")
    return lines


def course_gaps(rows: list[dict]) -> list[str]:
    """One note per setting that misses the report's number, from the measured numbers."""
    notes = []
    for row in rows:
        published, best = row["published"], row["best_window_mean"]
        if "episodes_to_solve" not in published or row["mean_curve_solved"]:
            continue
        note = (
            f"{row['setting']} on {row['env']}: not solved within the budget; its best mean of "
            f"100 training episodes is {best['median']:.1f} (median of seeds; "
            f"{best['min']:.1f} to {best['max']:.1f}) against the threshold "
            f"{row['threshold']:g}."
        )
        if row["setting"] == "tutorial" and row["env"] == "CartPole-v1" and best["max"] < 50:
            note += (
                " It collapses from the start: with the target copied every 20 environment "
                "steps (every 5 gradient steps) the greedy policy pushes one way and its "
                "episodes stay near 10 steps, so the per-episode epsilon reaches its floor "
                "within a few thousand steps. The report does not say what its period counts; "
                "the soft-target row (tau 1e-3 after each gradient step) is the other reading."
            )
        if row["episodes_to_195"] is not None:
            note += (
                f" At CartPole-v0's threshold (195) the seeds' mean curve gets there in "
                f"{row['episodes_to_195']:.0f} episodes; the report does not state its own."
            )
        notes.append(note)
    return notes or ["Every setting with a published count reaches it, or see the table."]


def main() -> None:
    lines = [
        "# paper_figs: the published results beside ours",
        "",
        "Written by `paper_figs/report.py` from `paper_figs/out/*.json` (`make figs` at the "
        "published budgets, `make figs-quick` at reduced ones, labelled QUICK).",
        "",
    ]
    sections = (
        ("thesis", thesis_section),
        ("tutorial", tutorial_section),
        ("course_report", course_section),
        ("cleanrl", cleanrl_section),
        ("cleanrl_ddpg", cleanrl_section),
    )
    loaded: dict[str, dict] = {}
    for base, section in sections:
        for name in (base, f"{base}-quick"):
            path = OUT / f"{name}.json"
            if path.is_file():
                loaded[name] = json.loads(path.read_text())
                lines += section(loaded[name], name)
    missing = []
    for base, _ in sections:
        if base not in loaded:
            missing.append(f"- `paper_figs/{base}.py` (`make figs` runs it)")
        elif (runs := _runs(loaded[base]))[0] < runs[1]:
            missing.append(
                f"- `paper_figs/{base}.py`: {runs[0]} of {runs[1]} runs finished (`make figs` "
                "trains the rest)"
            )
    if missing:
        lines += ["## Not run at the published budget yet", ""]
        lines += missing
        lines.append("")
    (HERE / "REPORT.md").write_text("\n".join(lines))
    print(f"wrote {HERE / 'REPORT.md'}")


if __name__ == "__main__":
    main()
