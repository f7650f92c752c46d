"""Write ``paper_figs/REPORT.md`` from the numbers the scripts left in ``paper_figs/out/``:
each published figure or claim beside ours, with the budget, the wall time and the verdict.

    .venv/bin/python paper_figs/report.py
"""

from __future__ import annotations

import json

import settings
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


def settings_section(title: str, rows: tuple) -> list[str]:
    """A seed document's settings beside ours (``paper_figs/settings.py``): the published
    value with its line, ours as the code resolves it now, and how and why they differ."""
    lines = [
        f"### {title}: the settings, beside ours",
        "",
        "| setting | published | where it says so | ours | in the code | same? |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        same = "yes" if row.matches() and not row.differs else f"**no**: {row.differs}"
        if row.differs and row.matches():
            same = f"yes, but {row.differs}"
        lines.append(
            f"| {row.name} | {row.published} | {row.line} | {row.ours()} | `{row.where}` | {same} |"
        )
    lines.append("")
    return lines


def thesis_section(numbers: dict, name: str, context: dict) -> list[str]:
    """The thesis's claims beside ours."""
    tag = "-quick" if name.endswith("-quick") else ""  # the figures' names carry the budget
    lines = [
        f"## The thesis: BasicDQN, DQN, PDQN and A2C on the lander (`{name}`)",
        "",
        f"Budget: {numbers['budget']}; the A2C row: {numbers.get('a2c_budget', 'as the others')} (150,000 steps of "
        "its 16-env batch, 001:1027 and 001:1081); figure 4.7's PDQN run is longer (see its "
        f"figure; wall time per run {_duration(numbers['long_wall_seconds'])}). {RUN_WALL} "
        f"Wall time of the script's last call: {numbers['wall_seconds'] / 60:.1f} min (a call "
        "whose runs were already done only re-analyses them). Figures, numbered as the thesis "
        "numbers them (001:281-318; its text calls the 4e5-step figure 4.5 at 001:311, its "
        f"caption 4.7): `out/thesis_fig4_1{tag}.png` (BasicDQN, original lander), 4.2 "
        "(BasicDQN, custom), 4.3 and 4.4 (DQN), 4.5 and 4.6 (PDQN), "
        f"`out/thesis_fig4_7{tag}.png` (PDQN, custom, 4e5 steps); the A2C row (the thesis has "
        f"no figure of it): `out/thesis_figa2c_gymnasium{tag}.png` and "
        f"`out/thesis_figa2c_thesis{tag}.png`.",
        "",
        "| the thesis's claim | measured as | ours | holds here |",
        "| --- | --- | --- | --- |",
    ]
    for claim, result in numbers["claims"].items():
        verdict = {True: "yes", False: "**no**", None: "not measurable here"}[result["holds"]]
        lines.append(f"| {claim} | {result['measure']} | {_value(result['values'])} | {verdict} |")
    lines += ["", "Final evaluations (median over seeds, min to max in brackets):", ""]
    lines += [
        "| agent | weighting | Gymnasium score | own utility | landing rate | training episodes "
        "| wall time per run |"
    ]
    lines += ["| --- | --- | --- | --- | --- | --- | --- |"]
    for agent, entry in numbers["agents"].items():
        for weighting, values in entry.items():
            cells = []
            for key in ("final_gymnasium_score", "final_utility", "final_landing_rate"):
                cells.append(_spread(values[key]))
            episodes = values.get("training_episodes")  # numbers written before it was kept
            cells.append("-" if episodes is None else f"{episodes['median']:.0f}")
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
        return lines + ablation_section(context.get("ablation"))
    lines += ["Where the gaps come from:", ""]
    lines += [f"- {note}" for note in thesis_gaps(numbers, context)]
    lines.append("")
    lines += ablation_section(context.get("ablation"))
    lines += settings_section("The thesis", settings.THESIS)
    return lines


def which_setting(changed: list[str], ablation: dict | None) -> str:
    """Which reverted setting undid each changed verdict, from ``thesis_ablation.py``'s
    numbers, or that it was not separated."""
    judged = (ablation or {}).get("claims", {})
    if not all(claim in judged for claim in changed):
        return "which one did it is not separated (`paper_figs/thesis_ablation.py` not run)"
    parts = []
    for claim in changed:
        undone = judged[claim]["undone_by"]
        parts.append(
            f'for "{claim}", '
            + (
                "putting back alone "
                + " or ".join(f"the earlier {name}" for name in undone)
                + " undoes it"
                if undone
                else "no setting put back alone undoes it: only all of them together, the "
                "earlier settings, gave the earlier verdict"
            )
        )
        if judged[claim]["earlier_holds"] == judged[claim]["holds"]:
            parts[-1] += " (this budget's runs agree with the earlier verdict)"
    return "; ".join(parts) + " (the table after this list)"


def ablation_section(ablation: dict | None) -> list[str]:
    """Each changed claim judged again with one setting of the thesis presets put back to its
    earlier value (``thesis_ablation.py``)."""
    if not ablation:
        return []
    lines = [
        "### Which setting changed a verdict (`paper_figs/thesis_ablation.py`)",
        "",
        f"Budget: {ablation['budget']}; figure 4.7's claim: {ablation['long_budget']}. For each claim whose verdict differs between the "
        "thesis's own settings and the earlier ones, each setting in which they differ is put "
        "back alone on the claim's agents; the others keep the thesis study's runs. A "
        "reversal that gives the earlier verdict is one the new verdict rests on. Wall time "
        f"of the script's last call: {ablation['wall_seconds'] / 60:.1f} min.",
        "",
        "| claim | setting put back (thesis's -> earlier) | agents | runs | values | holds |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    verdicts = {True: "yes", False: "no", None: "not measurable"}
    for claim, entry in ablation["claims"].items():
        lines.append(
            f"| {claim} | none: the thesis's settings (earlier settings: "
            f"{verdicts[entry['earlier_holds']]}) | | | {_value(entry['values'])} | "
            f"{verdicts[entry['holds']]} |"
        )
        for name, result in entry["reverts"].items():
            undone = " (**undone**)" if name in entry["undone_by"] else ""
            lines.append(
                f"| | {name}: {result['thesis_value']} -> {result['earlier_value']} | "
                f"{', '.join(result['agents'])} | {result['runs']} | {_value(result['values'])} "
                f"| {verdicts[result['holds']]}{undone} |"
            )
    lines.append("")
    return lines


def control_note(records: list[dict]) -> str:
    """What the SB3 control runs of the thesis's DQN setting show, from their records in
    ``benchmarks/thesis_control.jsonl`` (the latest record of each case and implementation)."""
    latest: dict[tuple[str, str], dict] = {}
    for record in records:
        latest[(record["case"], record.get("peer", "morl"))] = record
    cases = sorted({case for case, _ in latest})
    pairs = [(c, latest.get((c, "morl")), latest.get((c, "sb3"))) for c in cases]
    pairs = [(c, ours, peer) for c, ours, peer in pairs if ours and peer]
    if not pairs:
        return (
            "No control run of the thesis's setting with stable-baselines3 is recorded "
            "(`benchmarks/learning.py lander_dqn gym_lander_dqn [--sb3] --out "
            "benchmarks/thesis_control.jsonl`)."
        )

    def seeds(record: dict) -> str:
        finals = record.get("finals")
        return "" if not finals else f" [{min(finals):.1f}, {max(finals):.1f}]"

    cells = "; ".join(
        f"{case}: morl {ours['median_final']:.1f}{seeds(ours)}, SB3 "
        f"{peer['median_final']:.1f}{seeds(peer)} ({ours['date']}, {len(peer['seeds'])} seeds)"
        for case, ours, peer in pairs
    )
    target = pairs[0][1]["target"]
    peer_reaches = [c for c, _, peer in pairs if peer["median_final"] >= target]
    ours_reaches = [c for c, ours, _ in pairs if ours["median_final"] >= target]
    if not peer_reaches and not ours_reaches:
        verdict = (
            f"neither implementation's median final evaluation reaches {target:g} with this "
            "setting at this budget"
        )
    elif peer_reaches and not ours_reaches:
        verdict = f"SB3 reaches {target:g} where morl does not ({', '.join(peer_reaches)})"
    elif ours_reaches and not peer_reaches:
        verdict = f"morl reaches {target:g} where SB3 does not ({', '.join(ours_reaches)})"
    else:
        verdict = f"both reach {target:g} on some lander"
    # Whether the seeds tell the two apart: their final evaluations' ranges overlap or not.
    apart = [
        (case, "higher" if peer["median_final"] > ours["median_final"] else "lower")
        for case, ours, peer in pairs
        if ours.get("finals")
        and peer.get("finals")
        and (min(peer["finals"]) > max(ours["finals"]) or max(peer["finals"]) < min(ours["finals"]))
    ]
    if apart:
        verdict += "; " + ", ".join(
            f"on {case} every SB3 seed ends {side} than every morl seed" for case, side in apart
        )
        verdict += ", so the implementations differ there as well as the setting"
    elif all(ours.get("finals") and peer.get("finals") for _, ours, peer in pairs):
        verdict += (
            "; on each lander the seeds' final evaluations overlap, so at these seeds the "
            "two implementations are not told apart"
        )
    return (
        "The thesis's DQN setting beside stable-baselines3's DQN with the same settings, its "
        "exponential explorer and time-limit handling included (`benchmarks/RESULTS.md`, "
        f'"The thesis settings, beside SB3\'s DQN"; median final evaluation): {cells}: '
        f"{verdict}."
    )


def thesis_gaps(numbers: dict, context: dict) -> list[str]:
    """One explanation per claim, computed from the measured numbers, the control runs and the
    earlier settings' verdicts."""
    agents = {a: v for a, v in numbers["agents"].items() if a != "a2c"}

    def score(agent: str, weighting: str = "gymnasium") -> float:
        return agents[agent][weighting]["final_gymnasium_score"]["median"]

    def rate(agent: str, weighting: str) -> float:
        return agents[agent][weighting]["final_landing_rate"]["median"]

    best = max(agents, key=score)
    spread = {a: agents[a]["gymnasium"]["last_episodes_reward_std"]["median"] for a in agents}
    converged = [a for a in agents if score(a) >= 200]
    notes = [
        (
            "Convergence: no DQN agent's median final score reaches 200 "
            f"(best: {best}, {score(best):.1f}; pdqn {score('pdqn'):.1f}). "
        )
        if not converged
        else f"Convergence: the median final score reaches 200 for {', '.join(converged)}. "
    ]
    notes[0] += control_note(context.get("thesis_control", []))
    notes.append(
        "DQN against BasicDQN: "
        + ("more" if spread["dqn"] < spread["basic_dqn"] else "not more")
        + f" stable (a spread of {spread['dqn']:.0f} against {spread['basic_dqn']:.0f} over "
        f"the last 100 training episodes) and {score('dqn') - score('basic_dqn'):+.0f} in "
        "median final score, "
        + (
            'so much better, not "not much better", here.'
            if score("dqn") - score("basic_dqn") >= 50
            else "so not much better, as the thesis says."
        )
    )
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
    claims = numbers["claims"]
    episodes_claim = next(v for k, v in claims.items() if "2000 episodes" in k)
    at = episodes_claim["values"]
    by_2000 = next(v for k, v in at.items() if k.startswith("mean score"))
    unconverged = [a for a, v in by_2000.items() if v < 200]
    landing = [a for a, v in at["final landing rate"].items() if v > 0]
    counts = ", ".join(f"{v:.0f}" for v in at["training episodes"].values())
    short = [a for a, v in at["training episodes"].items() if v < 2000]
    notes.append(
        "The custom lander after 2000 episodes (001:37): "
        + (
            f"{', '.join(short)} end before episode 2000 (median training episodes {counts} at "
            "150k steps: their episodes last longer than the thesis's did), so the claim "
            "cannot be judged at its episode; over the runs' last 100 episodes "
            if short
            else ""
        )
        + f"{', '.join(unconverged) or 'no agent'} stay below a mean score of 200, and "
        f"{', '.join(landing) or 'no agent'} land in the final evaluation."
    )
    long_claim = next(v for k, v in claims.items() if k.startswith("PDQN on the custom"))
    high, low = long_claim["values"][">= 600"], long_claim["values"]["<= -200"]
    if high > 0 and low > 0:
        modes = "the two modes the thesis describes are there" + (
            ', but the high one is under the quarter of episodes read as "consistently".'
            if high < 0.25
            else "."
        )
    else:
        missing = [
            name for name, share in (("high (600)", high), ("low (-200)", low)) if share == 0
        ]
        modes = f"the {' and the '.join(missing)} mode{'s' if len(missing) > 1 else ''} the thesis describes {'are' if len(missing) > 1 else 'is'} missing."
    notes.append(
        f"PDQN on the custom lander over the longer run: {high:.0%} of the last 100 training "
        f"episodes reach 600 and {low:.0%} fall to -200 or below: " + modes
    )
    earlier = context.get("thesis_earlier", {}).get("claims", {})
    changed = [
        claim
        for claim, result in claims.items()
        if claim in earlier and earlier[claim]["holds"] != result["holds"]
    ]
    kept = [claim for claim in claims if claim in earlier and claim not in changed]
    notes.append(
        "Against the earlier settings (geometric epsilon to 0.01 at step 3,000, BasicDQN "
        "every 4 steps with a semi-gradient, Schaul et al.'s PER for PDQN, bootstrapped time "
        "limits, A2C at 150,000 transitions; `out/thesis_earlier_settings.json`): "
        + (
            "the verdict changed for "
            + "; ".join(
                f'"{c}" ({"now holds" if claims[c]["holds"] else "no longer holds"})'
                for c in changed
            )
            + ", with every setting of the table below changed at once; "
            + which_setting(changed, context.get("ablation"))
            if changed
            else "no verdict changed"
        )
        + (f"; unchanged: {len(kept)} of {len(kept) + len(changed)}" if kept else "")
        + ". Checked: every setting in the table below against the thesis and its library's "
        "source; not checked: the thesis's own runs (one unseeded run per setting, not "
        "published as data)."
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
        f"| average return of 10 episodes, at the end | {numbers['published']:g} (the "
        "plateau of the tutorial's published plot, which seed 002 does not hold; its text "
        f"never states it: CartPole-v0's episode limit) | {_spread(final)} |",
        f"| best evaluation | | {_spread(best)} |",
        f"| random policy | computed in the tutorial, no figure | {numbers['random_average_return']:.1f} |",
        f"| first step at the plateau | | {', '.join(f'{s:,.0f}' for s in reached) or 'never'} |",
        f"| wall time per run | | {_duration(numbers['run_wall_seconds'])} |",
        "",
        gap,
        "",
        *(
            []
            if "QUICK" in numbers["budget"]
            else settings_section("The tutorial", settings.TUTORIAL)
        ),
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
        f"| agent | env | CleanRL | its source | ours, last {window} training episodes | ours, "
        "final evaluation | gap | wall time per run |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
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
            f"| {row.get('source', 'not recorded')} | {_spread(last)} | {_spread(final)} | {verdict} | {_duration(row['wall_seconds'])} |"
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
        return lines
    if outside:
        lines += [f"Outside CleanRL's spread: {', '.join(outside)}.", ""]
    else:
        so_far = " so far" if finished < planned else ""
        lines += [f"Every row is within CleanRL's spread over seeds{so_far}.", ""]
    if name == "cleanrl":  # one settings table for the CleanRL document, after its first table
        lines += settings_section("CleanRL", settings.CLEANRL)
    return lines


def _runs(numbers: dict) -> tuple[int, int]:
    """Finished and planned runs behind a script's numbers (all of them where not recorded)."""
    runs = numbers.get("runs")
    return (1, 1) if runs is None else (runs["finished"], runs["planned"])


def _episodes(value: float | None, solved: bool = True) -> str:
    if value is None:
        return "not solved"
    return f"{value:.0f}" if solved else f"> {value:.0f} (not solved)"


# The course report's seed text, as REPORT.md cites its lines ("003:N" is line N).
COURSE_SEED = "`../shared/seeds/003_8e90f2bd4822ecd8.txt`"
COURSE_EVIDENCE = {
    "diverged": '[`benchmarks/RESULTS.md`, "CartPole DQN: why the README example diverged"]'
    "(../benchmarks/RESULTS.md#cartpole-dqn-why-the-readme-example-diverged)",
    "variants": "[`benchmarks/RESULTS.md`, \"The course report's actor-critic variants on "
    'CartPole-v1"](../benchmarks/RESULTS.md#the-course-reports-actor-critic-variants-on-cartpole-v1)',
}


def course_section(numbers: dict, name: str) -> list[str]:
    """The course report's episodes to solve, average rewards and claims beside ours."""
    lines = [f"## The course report: episodes to solve (`{name}`)", ""]
    if "claims" not in numbers:
        # Written before the course report's settings were traced to its lines (PER as its
        # listing 2, time limits as its done, the MountainCar table, its actor-critic setting).
        return lines + [
            f"`out/{name}.json` was written by an earlier `course_report.py`, whose settings "
            "differ from the current ones, so its numbers are not set beside the report's "
            "here; `paper_figs/course_report.py` (`make figs`) writes them anew.",
            "",
        ]
    seconds = numbers["wall_seconds"]
    wall = (
        "none (it trained nothing: `--finished-only`)"
        if seconds is None
        else f"{seconds / 60:.1f} min"
    )
    lines += [
        f"Budget: {numbers['budget']} for the rows of the `main` studies; the rows of the "
        f"report's own episode counts (`table`, `ac`) train {numbers['long_seeds']} seed until "
        "that many episodes have ended (an episode budget; the steps they would take at the "
        "env's time limit are the upper bound), and are read over those episodes (the runs "
        "column). Wall time of the script's last call: "
        f"{wall}. {RUN_WALL} Solved: the mean of 100 training episodes reaching Gymnasium's "
        "reward threshold; on Acrobot that is the report's own criterion (`np.mean("
        "scores_window) ≥-100.0`, 003:89), for CartPole it states none. Episodes to solve as "
        "the report counts them (its `i_episode-100`, 003:91-93): on the seeds' mean curve (a "
        "masked mean where runs have different numbers of episodes), the first episode at "
        "which the mean of the last 100 reaches the threshold, minus 100; where that curve "
        "never gets there, the number of episodes it has, a lower bound. Average reward (the "
        "report's MountainCar measure): the mean of the last 100 training episodes, as its "
        f"`scores_window` (003:75, 89). `003:N` is line N of {COURSE_SEED}.",
        "",
    ]
    finished, planned = _runs(numbers)
    if finished < planned:
        lines += [
            f"**Partial: {finished} of {planned} runs finished**; no row yet for: "
            f"{', '.join(numbers['pending']) or 'none'}.",
            "",
        ]
    lines += [
        "| setting | env | runs | published | ours: episodes to solve (seeds' mean curve) "
        "| per seed | best mean of 100 training episodes | mean of the last 100 | final "
        "evaluation | gap | wall time per run |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in numbers["rows"]:
        lines.append(_course_row(row))
    lines.append("")
    lines += ["The report's claims, each measured from the rows above:", ""]
    lines += [
        "| the report's claim | its lines | measured as | ours | holds here |",
        "| --- | --- | --- | --- | --- |",
    ]
    for claim, result in numbers["claims"].items():
        verdict = {True: "yes", False: "**no**"}.get(result["holds"], "not measured yet")
        values = _value(result["values"]) or "its runs have not finished"
        lines.append(
            f"| {claim} | {result['lines']} | {result['measure']} | {values} | {verdict} |"
        )
    lines.append("")
    if "QUICK" in numbers["budget"]:
        solved = [r for r in numbers["rows"] if r["mean_curve_solved"]]
        counted = [r for r in numbers["rows"] if "episodes_to_solve" in r["published"]]
        lines += [
            f"This is the quick budget: {len(solved)} of {len(numbers['rows'])} rows solve "
            f"(of the {len(counted)} with a published count: "
            f"{sum(r['mean_curve_solved'] for r in counted)}); it checks that the script "
            "runs, and the verdicts above say little.",
            "",
        ]
    else:
        lines += ["Where the gaps come from:", ""]
        lines += [f"- {note}" for note in course_gaps(numbers["rows"])]
        lines.append("")
    lines += ["Where our settings differ from the report's:", ""]
    lines += [f"- {note}" for note in numbers["differences"]]
    lines += ["", "The report's settings beside ours (as the code resolves them):", ""]
    lines += ["| setting | the report | its line | ours |", "| --- | --- | --- | --- |"]
    for s in numbers["settings"]:
        lines.append(f"| {s['setting']} | {s['report']} | {s['line']} | {s['ours']} |")
    lines.append("")
    return lines


def _course_row(row: dict) -> str:
    """One row of the course report's table: the published number with its line, ours."""
    published, final = row["published"], row["final_evaluation"]
    curve, curve_solved = row["episodes_to_solve_mean_curve"], row["mean_curve_solved"]
    per_seed = ", ".join(_episodes(x) for x in row["episodes_to_solve_per_seed"])
    last = row["last_window_mean"]
    shown, gap = "-", ""
    if "episodes_to_solve" in published:
        count = published["episodes_to_solve"]
        shown = f"{count} episodes"
        if published.get("copied_from"):
            gap = f"none: a copy of {published['copied_from']}"
        elif not curve_solved:
            gap = "**not solved within the budget**"
        else:
            gap = f"{curve - count:+.0f} episodes"
            if "text_says" in published:
                gap += f" ({curve - published['text_says']:+.0f} against {published['text_says']})"
    elif "average_reward" in published:
        shown = f"about {published['average_reward']} (average reward)"
        gap = f"{last['median'] - published['average_reward']:+.1f}"
    if published:
        shown += f" ({published['line']}" + (
            f"; {published['note']}" if "note" in published else ""
        )
        shown += ")"
    kind = f"{row['preset']} + PER" if row["prioritized"] else row["preset"]
    runs = f"{row['study']}: {len(row['episodes_covered'])} x {row['steps']:,} steps"
    if row["report_episodes"]:
        runs += f", first {row['report_episodes']:,} episodes"
    return (
        f"| {row['setting']} ({kind}) | {row['env']} | {runs} | {shown} | "
        f"{_episodes(curve, curve_solved)} | {per_seed} | {_spread(row['best_window_mean'])} "
        f"| {_spread(last)} | {_spread(final)} | {gap} | {_duration(row['wall_seconds'])} |"
    )


def _best(best: dict) -> str:
    """A best mean of 100 episodes over seeds, in words (none where runs are shorter)."""
    if best["median"] != best["median"]:  # NaN: fewer than 100 episodes
        return "none (fewer than 100 episodes)"
    return f"{best['median']:.1f} (median of seeds; {best['min']:.1f} to {best['max']:.1f})"


def course_gaps(rows: list[dict]) -> list[str]:
    """One note per row that misses the report's number, each fact computed from the runs,
    and each cause that these runs do not measure linked to where it was measured."""
    notes = []
    for row in rows:
        published, best = row["published"], row["best_window_mean"]
        name = f"{row['setting']} on {row['env']}"
        if row["report_episodes"] and min(row["episodes_covered"]) < row["report_episodes"]:
            notes.append(
                f"{name}: its runs cover {min(row['episodes_covered']):,} of the report's "
                f"{row['report_episodes']:,} episodes within {row['steps']:,} steps, so its "
                "numbers are of fewer episodes than the report's."
            )
        if "average_reward" in published:
            gap = row["last_window_mean"]["median"] - published["average_reward"]
            notes.append(
                f"{name}: a mean of the last 100 training episodes of "
                f"{row['last_window_mean']['median']:.1f} against the report's about "
                f"{published['average_reward']} ({published['line']}): "
                + ("better" if gap > 0 else "worse" if gap < 0 else "the same")
                + f" by {abs(gap):.1f}; its best 100 episodes: {_best(best)}."
            )
            continue
        if "episodes_to_solve" not in published:
            continue
        if published.get("copied_from"):
            notes.append(
                f"{name}: the report's {published['episodes_to_solve']} "
                f"({published['line']}) is not an Acrobot number: the row is a copy of "
                f"{published['copied_from']}, settings and count alike, so there is nothing "
                "to compare; ours "
                + (
                    f"solves in {row['episodes_to_solve_mean_curve']:.0f} episodes."
                    if row["mean_curve_solved"]
                    else f"does not solve (best mean of 100: {_best(best)})."
                )
            )
            continue
        if row["mean_curve_solved"]:
            more = row["episodes_to_solve_mean_curve"] - published["episodes_to_solve"]
            if more > 0:
                notes.append(
                    f"{name}: solved, {more:.0f} episodes later than the report's "
                    f"{published['episodes_to_solve']}."
                )
            continue
        note = (
            f"{name}: not solved within the budget; its best mean of 100 training episodes is "
            f"{_best(best)} against the threshold {row['threshold']:g}. Its training episodes last "
            f"{row['mean_episode_length']['median']:.1f} steps on average (median of seeds)"
        )
        floor = row["epsilon_floor"]
        reached = [s for s in (floor or {}).get("steps", []) if s is not None]
        if reached:
            span = f"{min(reached):,}" + (
                f" to {max(reached):,}" if max(reached) > min(reached) else ""
            )
            note += (
                f"; its per-episode epsilon reaches its floor {floor['epsilon_end']:g} at "
                f"episode {floor['episode']}, by step {span}"
            )
        note += "."
        copies = row["gradient_steps_per_target_copy"]
        if copies is not None and copies <= 25:
            note += (
                f" Its target network is copied every {copies:g} gradient steps: on CartPole "
                "25 gradient steps a copy made DQN's Q-values diverge and 100 or 250 did not "
                f"({COURSE_EVIDENCE['diverged']}), a cause measured there, not in these runs."
            )
        if row["episodes_to_195"] is not None:
            note += (
                f" At CartPole-v0's threshold (195) the seeds' mean curve gets there in "
                f"{row['episodes_to_195']:.0f} episodes; the report does not state its own."
            )
        notes.append(note)
    if any(row["setting"] == "tutorial-soft-target" for row in rows):
        notes.append(
            "The tables give the target network's update frequency (20 for the tutorial, "
            "003:249) without saying what it counts; the tutorial row counts environment "
            "steps, the tutorial-soft-target row is the other reading (a soft update, tau "
            "1e-3, after each gradient step)."
        )
    if any(row["study"] == "ac" for row in rows):
        notes.append(
            "The variance claims rest on the spread of training returns, which mixes the "
            "estimator's variance with how far each run has got (the presets' defaults on "
            f"CartPole showed it: {COURSE_EVIDENCE['variants']}); the spread about a centred "
            "100-episode mean takes out the curve's rise, not the level it is at."
        )
    return notes or ["No row misses the report's number."]


SECTIONS = ("thesis", "tutorial", "course_report", "cleanrl", "cleanrl_ddpg")
ABLATION = "thesis_ablation"  # rendered inside the thesis's section
SCRIPTS = (*SECTIONS, ABLATION)  # every script whose numbers the report reads
CONTROL = HERE.parent / "benchmarks" / "thesis_control.jsonl"  # SB3 control runs, a record a line


def load_numbers() -> dict[str, dict]:
    """Every script's numbers in ``out/``, by name (``thesis``, ``thesis-quick``, ...)."""
    loaded = {}
    for base in SCRIPTS:
        for name in (base, f"{base}-quick"):
            path = OUT / f"{name}.json"
            if path.is_file():
                loaded[name] = json.loads(path.read_text())
    return loaded


def load_context() -> dict:
    """What the report sets beside the scripts' numbers: the SB3 control runs, and the
    thesis's verdicts with the earlier settings."""
    lines = CONTROL.read_text().splitlines() if CONTROL.is_file() else []
    earlier = OUT / "thesis_earlier_settings.json"
    return {
        "thesis_control": [json.loads(line) for line in lines if line.strip()],
        "thesis_earlier": json.loads(earlier.read_text()) if earlier.is_file() else {},
    }


def render(loaded: dict[str, dict], context: dict, quick: bool = False) -> str:
    """REPORT.md's text (or with ``quick``, REPORT-quick.md's) from the scripts' numbers
    (``load_numbers``) and ``context``."""
    if quick:
        lines = [
            "# paper_figs at the quick budget (`make figs-quick`)",
            "",
            "Written by `paper_figs/report.py` from `paper_figs/out/*-quick.json`: the same "
            "scripts at a fraction of the published budgets, a check that they run, not a "
            "result. The published budgets' report is `REPORT.md`.",
            "",
        ]
    else:
        lines = [
            "# paper_figs: the published results beside ours",
            "",
            "Written by `paper_figs/report.py` from `paper_figs/out/*.json` (`make figs` at the "
            "published budgets; `make figs-quick` writes `REPORT-quick.md`). The run files "
            "behind every number here are kept in `paper_figs/out/kept/`, and "
            "`tests/reproductions/test_paper_report.py` recomputes this report from them.",
            "",
        ]
    sections = {
        "thesis": lambda numbers, name: thesis_section(
            numbers, name, context | {"ablation": loaded.get(name.replace("thesis", ABLATION))}
        ),
        "tutorial": tutorial_section,
        "course_report": course_section,
        "cleanrl": cleanrl_section,
        "cleanrl_ddpg": cleanrl_section,
    }
    for base in SECTIONS:
        name = f"{base}-quick" if quick else base
        if name in loaded:
            lines += sections[base](loaded[name], name)
    if quick:
        return "\n".join(lines)
    missing = []
    for base in SCRIPTS:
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
    return "\n".join(lines)


def main() -> None:
    loaded, context = load_numbers(), load_context()
    for name, quick in (("REPORT.md", False), ("REPORT-quick.md", True)):
        (HERE / name).write_text(render(loaded, context, quick))
        print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()
