"""A study's explorer page: ``explorer.html``, one self-contained file to open in a browser.

The page shows what the analysis found (:func:`morl.study.analysis.analyse`), drawn with Plotly:

- the front of configuration means (with their seed intervals) and each seed's run, for any
  pair of objectives picked from two menus, and parallel coordinates of the means for three
  or more objectives;
- a point's agent, scalarizer, seed, returns and run id on hover; on a click, its learning
  curve and an animation of its greedy policy (a small GIF per run, recorded here and kept
  in ``animations/<id>.gif`` beside the runs, whose folders the analysis never writes into);
- for a multi-policy run (Envelope), a weight slider that moves along the run's policy front;
- the indicators with their seed intervals.

plotly.js and every GIF are inlined, so the file needs no server and no network.
``write_explorer`` writes it; ``morl study`` and ``morl plot`` call it after the analysis, and
``morl explore RESULTS`` opens it.

The explorer reads the analysis's tables and the runs' files, and replays checkpoints with
:mod:`morl.evaluate` and :mod:`morl.envs`; it imports nothing from the study runner, which calls it.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import warnings
from dataclasses import asdict, dataclass
from itertools import permutations
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from morl.fronts import (
    KNOWN_FRONT_INDICATORS,
    RANDOM_AGENT,
    SEED_INDICATORS,
    env_column,
    mean_column,
    weight_column,
)
from morl.io import atomic_write_bytes, atomic_write_text
from morl.pareto import non_dominated
from morl.policy_front import POLICY

if TYPE_CHECKING:
    import pandas as pd

    from morl.study.analysis import Analysis

EXPLORER_FILE = "explorer.html"
ANIMATIONS_FOLDER = "animations"  # <results>/animations/<id>.gif and <id>.json
"""The GIFs are kept beside the runs, not in them: a finished run's folder is the driver's
record (done.json hashes it), and an analysis must leave it byte for byte as it was."""
RUNS_FOLDER = "runs"  # a study's run folders: <results>/runs/<id>/ (morl.study.layout)
CURVE_POINTS = 200  # a learning curve drawn from training episodes is thinned to this
CURVE_WINDOW = 20  # training episodes in the moving average of such a curve


@dataclass(frozen=True)
class AnimationSettings:
    """How each run's greedy episode is recorded: short and small, since every GIF is inlined
    (a 54-run study's page stays well under 30 MB)."""

    max_steps: int = 400  # 8 s of the lander at 50 steps a second
    every: int = 5  # one frame drawn per 5 steps: 10 frames a second, played in real time
    shrink: int = 2  # the lander's 600 x 400 frames become 300 x 200
    colors: int = 32  # one palette for the whole episode


def write_explorer(
    root: str | Path,
    analysis: Analysis,
    videos: bool = True,
    settings: AnimationSettings | None = None,
) -> Path:
    """Write ``root/explorer.html`` from ``analysis`` (that of the study in ``root``); returns
    its path. With ``videos``, each finished run's greedy episode is recorded as a GIF (or
    read from its folder when recorded before with the same ``settings``) and inlined."""
    root = Path(root)
    settings = settings or AnimationSettings()
    runs = _finished(analysis.summary)
    animations: dict[str, dict[str, Any]] = {}
    if videos:
        for _, run in runs.iterrows():
            animations[run["run_id"]] = run_animation(
                root / RUNS_FOLDER / run["run_id"],
                root / ANIMATIONS_FOLDER,
                int(run["seed"]),
                settings,
            )
    page = explorer_html(analysis, curves(root, runs, analysis.all_objectives), animations)
    return atomic_write_text(root / EXPLORER_FILE, page)


# ---- animations ---------------------------------------------------------------------------


def run_animation(
    directory: Path, cache: Path, seed: int, settings: AnimationSettings
) -> dict[str, Any]:
    """A finished run's greedy episode as ``{"gif": bytes, "note": str}``: the first of its
    evaluation episodes, cut at ``settings.max_steps``; read from ``cache`` when it was
    recorded there with the same settings from the same checkpoint. A run whose episode
    cannot be played or drawn gets ``{"gif": None, "note": why}`` and a warning; its page
    entry says why."""
    path = cache / f"{directory.name}.gif"
    recorded = cache / f"{directory.name}.json"
    # The checkpoint's size and time tell a run trained again under the same id (a damaged
    # run is rerun so) from the one the GIF shows.
    checkpoint = directory / "checkpoint.pt"
    stat = checkpoint.stat() if checkpoint.is_file() else None
    made = None if stat is None else [stat.st_size, stat.st_mtime_ns]
    wanted = {"settings": asdict(settings), "seed": seed, "checkpoint": made}
    if path.is_file() and recorded.is_file():
        try:
            facts = json.loads(recorded.read_text())
        except ValueError:
            facts = {}
        if {key: facts.get(key) for key in wanted} == wanted:
            return {"gif": path.read_bytes(), "note": facts.get("note", "")}
    try:
        gif, note = record_greedy_gif(directory / "checkpoint.pt", seed, settings)
    except Exception as error:  # an animation is an aid: the page is written without it
        reason = f"no animation ({type(error).__name__}: {error})"
        warnings.warn(f"explorer: run {directory.name}: {reason}", stacklevel=2)
        return {"gif": None, "note": reason}
    atomic_write_bytes(path, gif)
    atomic_write_text(recorded, json.dumps({**wanted, "note": note}) + "\n")
    return {"gif": gif, "note": note}


def headless_render_problem(env_id: str) -> str | None:
    """Why ``env_id`` cannot draw frames here, or None. MuJoCo's renderer needs a display or
    an offscreen backend (MUJOCO_GL=egl or osmesa): without either its first attempt fails and
    a second one aborts the whole process, so it is not tried."""
    try:
        entry_point = str(gym.spec(env_id).entry_point)
    except Exception:  # not a registered gymnasium id: nothing known against it
        return None
    if "mujoco" in entry_point and not (os.environ.get("DISPLAY") or os.environ.get("MUJOCO_GL")):
        return (
            "MuJoCo draws frames only with a display or an offscreen backend; set "
            "MUJOCO_GL=egl (or osmesa) for animations"
        )
    return None


def record_greedy_gif(
    checkpoint: Path, seed: int, settings: AnimationSettings
) -> tuple[bytes, str]:
    """Play the checkpoint's greedy policy on the first evaluation episode of ``seed`` and
    return it as GIF bytes, with a line on what it shows (steps, cut or not, return)."""
    from morl.envs.adapters import make_env
    from morl.evaluate import load_run_checkpoint
    from morl.seeding import EVALUATION, derive_seeds

    learner, config, objectives = load_run_checkpoint(checkpoint)
    problem = headless_render_problem(config.env_id)
    if problem is not None:
        raise RuntimeError(problem)
    policy = learner.policy()
    (episode_seed,) = derive_seeds(seed, EVALUATION, 1)
    env = make_env(config.env_id, **{**config.env_kwargs, "render_mode": "rgb_array"})
    try:
        observation, _ = env.reset(seed=episode_seed)
        frames = [env.render()]
        total = np.zeros(len(objectives))
        ended, steps = False, 0
        while steps < settings.max_steps and not ended:
            observation, reward, terminated, truncated, _ = env.step(policy(observation))
            total += np.atleast_1d(np.asarray(reward, dtype=np.float64))
            steps += 1
            ended = bool(terminated or truncated)
            # Drawing a frame costs more than a step: only the frames kept are drawn.
            if steps % settings.every == 0 or ended:
                frames.append(env.render())
        fps = float(env.metadata.get("render_fps", 50)) / settings.every
    finally:
        env.close()
    returns = ", ".join(f"{n} {v:.4g}" for n, v in zip(objectives, total, strict=True))
    length = f"{steps} steps" if ended else f"its first {steps} steps"
    note = f"greedy policy, evaluation episode 1 ({length}): {returns}"
    return encode_gif(frames, fps, settings.shrink, settings.colors), note


def encode_gif(frames: list[np.ndarray], fps: float, shrink: int = 1, colors: int = 32) -> bytes:
    """RGB frames (H x W x 3 uint8) as a looping GIF, each side divided by ``shrink`` (box
    filter), all frames on one palette of ``colors`` colours."""
    from PIL import Image

    if not frames:
        raise ValueError("encode_gif needs at least one frame")
    stack = np.stack([np.asarray(frame, dtype=np.uint8) for frame in frames])
    count, height, width = stack.shape[:3]
    height, width = height - height % shrink, width - width % shrink
    # The frames as one tall image: Pillow then shrinks and maps colours in one call each,
    # where a call per frame cost as much again as drawing the frames.
    tall = Image.fromarray(np.ascontiguousarray(stack[:, :height, :width]).reshape(-1, width, 3))
    if shrink > 1:
        tall = tall.reduce(shrink)
    height, width = height // shrink, width // shrink
    # One palette, from a few frames: every frame then maps colours alike (no flicker).
    pixels = np.asarray(tall).reshape(count, height, width, 3)
    sample = pixels[:: max(1, count // 6)][:6].reshape(-1, width, 3)
    palette = Image.fromarray(sample).quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    indexed_tall = tall.quantize(palette=palette, dither=Image.Dither.NONE)
    indexed = [indexed_tall.crop((0, k * height, width, (k + 1) * height)) for k in range(count)]
    buffer = io.BytesIO()
    indexed[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=indexed[1:],
        duration=round(1000.0 / fps),
        loop=0,
        # Pillow's optimize pass takes ten times as long as the encoding and makes these
        # few-colour frames no smaller.
        optimize=False,
    )
    return buffer.getvalue()


# ---- the page's data ----------------------------------------------------------------------


def _finished(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[(frame["status"] == "done") & (frame["agent"] != RANDOM_AGENT)]


def curves(
    root: Path, runs: pd.DataFrame, objectives: tuple[str, ...]
) -> dict[str, dict[str, Any]]:
    """Each finished run's learning curve, by run id: ``{"step": [...], "source": ..., metric:
    [...]}`` for ``utility`` and each objective; the greedy evaluations' means, or, for a run
    evaluated only at its end, a moving average of its training episodes."""
    import pandas as pd

    result = {}
    for _, run in runs.iterrows():
        directory = root / RUNS_FOLDER / run["run_id"]
        log = pd.read_csv(directory / "evaluations.csv")
        source = "greedy evaluations (mean over episodes)"
        if log["step"].nunique() >= 2:
            log = log.groupby("step", as_index=False).mean(numeric_only=True)
        else:
            log = pd.read_csv(directory / "episodes.csv")
            log = log.rolling(min(CURVE_WINDOW, len(log)), min_periods=1).mean()
            log = log.iloc[:: max(1, len(log) // CURVE_POINTS)]
            source = f"training episodes (moving mean of {CURVE_WINDOW})"
        curve: dict[str, Any] = {"step": log["step"].tolist(), "source": source}
        for metric in ("utility", *objectives):
            column = metric if metric == "utility" else f"return_{metric}"
            if column in log.columns:
                curve[metric] = log[column].tolist()
        result[run["run_id"]] = curve
    return result


def explorer_html(
    analysis: Analysis,
    run_curves: dict[str, dict[str, Any]],
    animations: dict[str, dict[str, Any]],
) -> str:
    """The explorer page of ``analysis`` as one HTML string, plotly.js inlined."""
    from plotly.offline import get_plotlyjs

    data = explorer_data(analysis, run_curves, animations)
    title = f"Study {analysis.root.name}: front explorer"
    page = (
        _PAGE.replace("__TITLE__", html.escape(title))
        .replace("__SUMMARY__", _summary_line(analysis, data))
        .replace("__INDICATORS__", indicator_tables(analysis))
        .replace("__MENUS__", _menus(data))
    )
    # A "</script>" inside the data would end its element early; "<\/" is the same JSON.
    payload = _to_json(data).replace("</", "<\\/")
    head, tail = page.split("__PLOTLYJS__")
    tail_head, tail_tail = tail.split("__DATA__")
    return "".join([head, get_plotlyjs(), tail_head, payload, tail_tail])


def explorer_data(
    analysis: Analysis,
    run_curves: dict[str, dict[str, Any]],
    animations: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    """What the page's script reads: the configurations, the runs and the figures."""
    points = analysis.points if analysis.points is not None else analysis.summary
    objectives = [
        name
        for name in analysis.all_objectives
        if mean_column(name) in points.columns and points[mean_column(name)].notna().any()
    ]
    pair = list(analysis.objectives[:2]) if len(analysis.objectives) >= 2 else objectives[:2]
    if len(pair) < 2:  # a one-objective study: the menus still need two names
        pair = [objectives[0], objectives[0]]
    finished = _finished(points)
    several_envs = finished[env_column(finished)].nunique() > 1
    configs, families = _configurations(finished, objectives, several_envs)
    runs = _runs(
        finished,
        analysis.summary,
        objectives,
        tuple(analysis.objectives),
        run_curves,
        animations,
        several_envs,
    )
    random = points[points["agent"] == RANDOM_AGENT]
    data: dict[str, Any] = {
        "objectives": objectives,
        "pair": pair,
        "configs": configs,
        "runs": runs,
        "fronts": _pair_fronts(configs, objectives),
    }
    data["front"] = _front_figure(data, families, finished, random, objectives)
    data["parcoords"] = _parcoords_figure(configs, families, objectives)
    return data


def _label(row: pd.Series, several_envs: bool) -> str:
    label = f"{row['agent']} · {row['scalarizer']}"
    env = row["env"] if "env" in row.index else row["env_id"]
    return f"{label} [{env}]" if several_envs else label


def _number(value: Any) -> float | None:
    number = float(value)
    return None if math.isnan(number) else number


def _configurations(
    finished: pd.DataFrame, objectives: list[str], several_envs: bool
) -> tuple[list[dict[str, Any]], list[str]]:
    """Configurations as ``morl.fronts.front_of_means`` groups them (env, agent, scalarizer,
    policy), with their means and t intervals over every objective; and the families (a
    configuration bar its policy), which share a colour."""
    from morl.seed_analysis import mean_interval

    columns = [mean_column(name) for name in objectives]
    frame = finished.assign(**{POLICY: finished[POLICY].fillna("")})
    configs, families = [], []
    keys = [env_column(frame), "agent", "scalarizer", POLICY]
    for (_, _, _, policy), rows in frame.groupby(keys, sort=True):
        family = _label(rows.iloc[0], several_envs)
        if family not in families:
            families.append(family)
        values = rows[columns].to_numpy(dtype=np.float64)
        finite = values[:, np.isfinite(values).all(axis=0)]
        halves = np.full(len(objectives), math.nan)
        halves[np.isfinite(values).all(axis=0)] = (
            mean_interval(finite) if finite.size else np.zeros(0)
        )
        configs.append(
            {
                "label": family + (f" · {policy}" if policy else ""),
                "family": families.index(family),
                "policy": policy,
                "runs": rows["run_id"].tolist(),
                "seeds": [int(seed) for seed in rows["seed"]],
                "mean": {
                    n: _number(v) for n, v in zip(objectives, values.mean(axis=0), strict=True)
                },
                "ci": {n: _number(v) for n, v in zip(objectives, halves, strict=True)},
            }
        )
    return configs, families


def _runs(
    finished: pd.DataFrame,
    summary: pd.DataFrame,
    objectives: list[str],
    pareto_objectives: tuple[str, ...],
    run_curves: dict[str, dict[str, Any]],
    animations: dict[str, dict[str, Any]],
    several_envs: bool,
) -> dict[str, dict[str, Any]]:
    """Each finished run: its labels, its final evaluation's returns (and a multi-policy run's
    per weight, from ``finished``, the analysis's points), learning curve and animation."""
    own = summary.set_index("run_id")
    runs: dict[str, dict[str, Any]] = {}
    for run_id, rows in finished.groupby("run_id", sort=False):
        first = own.loc[run_id]
        policies = []
        if rows[POLICY].fillna("").astype(str).ne("").any():
            # The slider runs from the most weight on the first Pareto objective to the least
            # (then by the second, ...): along the front, where the weights allow an order.
            order = [*pareto_objectives, *(n for n in objectives if n not in pareto_objectives)]
            ordered = rows.sort_values(
                [weight_column(n) for n in order if weight_column(n) in rows], ascending=False
            )
            for _, row in ordered.iterrows():
                policies.append(
                    {
                        "label": row[POLICY],
                        "weights": [
                            _number(row.get(weight_column(n), math.nan)) for n in objectives
                        ],
                        "returns": {n: _number(row[mean_column(n)]) for n in objectives},
                    }
                )
        animation = animations.get(run_id, {})
        gif = animation.get("gif")
        runs[str(run_id)] = {
            "agent": first["agent"],
            "scalarizer": first["scalarizer"],
            "family": _label(rows.iloc[0], several_envs),
            "seed": int(first["seed"]),
            "steps": int(first["steps"]),
            "returns": {n: _number(first[mean_column(n)]) for n in objectives},
            "std": {n: _number(first.get(f"std_{n}", math.nan)) for n in objectives},
            "policies": policies,
            "curve": _curve_figure(run_curves.get(run_id), objectives),
            "gif": None if gif is None else base64.b64encode(gif).decode("ascii"),
            "gif_note": animation.get("note", "animations are off (--no-videos)"),
        }
    return runs


def _pair_fronts(configs: list[dict[str, Any]], objectives: list[str]) -> dict[str, list[int]]:
    """For each ordered pair of objectives, the configurations whose means are non-dominated
    in that pair, sorted by the first: the front line the page draws."""
    fronts = {}
    for x, y in permutations(objectives, 2):
        index = [
            i
            for i, config in enumerate(configs)
            if config["mean"][x] is not None and config["mean"][y] is not None
        ]
        if not index:
            fronts[f"{x}|{y}"] = []
            continue
        values = np.array([[configs[i]["mean"][x], configs[i]["mean"][y]] for i in index])
        front = [index[i] for i in non_dominated(values)]
        fronts[f"{x}|{y}"] = sorted(
            front, key=lambda i: (configs[i]["mean"][x], -configs[i]["mean"][y])
        )
    return fronts


# ---- figures (Plotly) -----------------------------------------------------------------------

PALETTE = (
    "#1f77b4 #ff7f0e #2ca02c #d62728 #9467bd #8c564b #e377c2 #7f7f7f #bcbd22 #17becf "
    "#393b79 #637939 #8c6d31 #843c39 #7b4173 #3182bd #e6550d #31a354 #756bb1 #636363"
).split()


# Figures are Plotly figure specs (plain dicts, drawn by the inlined plotly.js): building
# plotly.graph_objects figures would validate every value, a second per page.
_LAYOUT: dict[str, Any] = {"paper_bgcolor": "white", "plot_bgcolor": "white", "font": {"size": 12}}
_AXIS: dict[str, Any] = {"gridcolor": "#e5e5e5", "zerolinecolor": "#bbb", "automargin": True}


_ERROR_BARS: dict[str, Any] = {"type": "data", "visible": True, "thickness": 1, "color": "#888"}


def _trace(kind: str, **attributes: Any) -> dict[str, Any]:
    return {"type": kind, **attributes}


def _color(index: int) -> str:
    return PALETTE[index % len(PALETTE)]


def _returns_text(
    returns: dict[str, float | None], spread: dict[str, float | None], sign: str
) -> str:
    parts = []
    for name, value in returns.items():
        if value is None:
            continue
        extra = spread.get(name)
        parts.append(f"{name} {value:.4g}" + ("" if extra is None else f" {sign} {extra:.3g}"))
    return "<br>".join(parts)


Traced = list[tuple[Any, dict[str, Any] | None]]  # plotly traces, each with its restyle series


def _run_traces(
    families: list[str],
    finished: pd.DataFrame,
    runs: dict[str, Any],
    objectives: list[str],
    pair: tuple[str, str],
) -> Traced:
    """Each family's runs (a run per seed; a multi-policy run's point per weight)."""
    x, y = pair
    traced: Traced = []
    for family_index, family in enumerate(families):
        rows = finished[[runs[str(i)]["family"] == family for i in finished["run_id"]]]
        values = {n: [_number(v) for v in rows[mean_column(n)]] for n in objectives}
        hover, custom = [], []
        for _, row in rows.iterrows():
            run = runs[str(row["run_id"])]
            policy = str(row.get(POLICY) or "")
            index = next((k for k, p in enumerate(run["policies"]) if p["label"] == policy), -1)
            returns = {n: _number(row[mean_column(n)]) for n in objectives}
            hover.append(
                f"<b>{html.escape(family)}</b>"
                + (f" · {html.escape(policy)}" if policy else "")
                + f"<br>seed {run['seed']}<br>{_returns_text(returns, {}, '')}"
                + f"<br>run {row['run_id']}"
            )
            custom.append([str(row["run_id"]), index])
        trace = _trace(
            "scatter",
            x=values[x],
            y=values[y],
            mode="markers",
            name=family,
            legendgroup=family,
            meta="runs",
            marker={"color": _color(family_index), "size": 8, "opacity": 0.55},
            hovertext=hover,
            hovertemplate="%{hovertext}<extra>run</extra>",
            customdata=custom,
        )
        traced.append((trace, {"values": values}))
    return traced


def _mean_traces(
    configs: list[dict[str, Any]], front: list[int], objectives: list[str], pair: tuple[str, str]
) -> Traced:
    """The configurations' means with their 95% half-widths, and the front of the means."""
    x, y = pair
    means = {n: [c["mean"][n] for c in configs] for n in objectives}
    halves = {n: [c["ci"][n] for c in configs] for n in objectives}
    mean_hover = [
        f"<b>{html.escape(c['label'])}</b><br>mean of {len(c['runs'])} seeds "
        f"(± t 95% half-width)<br>{_returns_text(c['mean'], c['ci'], '±')}"
        f"<br>runs {', '.join(c['runs'])}"
        for c in configs
    ]
    mean_trace = _trace(
        "scatter",
        x=means[x],
        y=means[y],
        mode="markers",
        name="configuration means",
        meta="means",
        marker={
            "color": [_color(c["family"]) for c in configs],
            "size": 14,
            "symbol": "diamond",
            "line": {"color": "black", "width": 1.5},
        },
        # A colour of their own: by default they take the marker's, here one per point,
        # which error bars cannot have.
        error_x={**_ERROR_BARS, "array": halves[x]},
        error_y={**_ERROR_BARS, "array": halves[y]},
        hovertext=mean_hover,
        hovertemplate="%{hovertext}<extra>configuration</extra>",
        customdata=[[i] for i in range(len(configs))],
    )
    front_trace = _trace(
        "scatter",
        x=[means[x][i] for i in front],
        y=[means[y][i] for i in front],
        mode="lines",
        name="front of the means",
        meta="front",
        line={"color": "black", "dash": "dot", "width": 1.5, "shape": "vh"},
        hoverinfo="skip",
    )
    return [(mean_trace, {"values": means, "errors": halves}), (front_trace, None)]


def _random_traces(random: pd.DataFrame, objectives: list[str], pair: tuple[str, str]) -> Traced:
    """The random policy's point per env, where the study measured one."""
    if not len(random):
        return []
    x, y = pair
    values = {n: [_number(v) for v in random[mean_column(n)]] for n in objectives}
    trace = _trace(
        "scatter",
        x=values[x],
        y=values[y],
        mode="markers",
        name="random policy",
        meta="random",
        marker={"color": "grey", "size": 11, "symbol": "x"},
        hovertext=[f"random policy [{e}]" for e in random[env_column(random)]],
        hovertemplate="%{hovertext}<br>%{x:.4g}, %{y:.4g}<extra></extra>",
    )
    return [(trace, {"values": values})]


def _chosen_traces() -> Traced:
    """Empty traces the page's script fills: the chosen run's policy front, and the chosen
    point."""
    policies = _trace(
        "scatter",
        x=[],
        y=[],
        mode="lines+markers",
        name="chosen run's policy front",
        meta="policies",
        line={"color": "#444", "width": 1},
        marker={"size": 6, "color": "#444"},
        hoverinfo="skip",
        showlegend=False,
    )
    chosen = _trace(
        "scatter",
        x=[],
        y=[],
        mode="markers",
        name="chosen",
        meta="chosen",
        marker={"size": 22, "color": "rgba(0,0,0,0)", "line": {"color": "red", "width": 3}},
        hoverinfo="skip",
        showlegend=False,
    )
    return [(policies, None), (chosen, None)]


def _front_figure(
    data: dict[str, Any],
    families: list[str],
    finished: pd.DataFrame,
    random: pd.DataFrame,
    objectives: list[str],
) -> dict[str, Any]:
    """The front figure for the first pair, and per trace the values of every objective, so
    that the menus restyle it (``series``) without drawing it anew."""
    pair = tuple(data["pair"])
    x, y = pair
    traced = [
        *_run_traces(families, finished, data["runs"], objectives, pair),
        *_mean_traces(data["configs"], data["fronts"].get(f"{x}|{y}", []), objectives, pair),
        *_random_traces(random, objectives, pair),
        *_chosen_traces(),
    ]
    layout = {
        **_LAYOUT,
        "xaxis": {**_AXIS, "title": {"text": f"{x} (mean return)"}},
        "yaxis": {**_AXIS, "title": {"text": f"{y} (mean return)"}},
        "hovermode": "closest",
        "margin": {"l": 60, "r": 10, "t": 30, "b": 50},
        "legend": {"orientation": "h", "y": -0.15},
        "height": 560,
    }
    return {
        "data": [trace for trace, _ in traced],
        "layout": layout,
        "series": [series for _, series in traced],
    }


def _parcoords_figure(
    configs: list[dict[str, Any]], families: list[str], objectives: list[str]
) -> dict[str, Any] | None:
    """Parallel coordinates of the configuration means over every objective (three or more)."""
    if len(objectives) < 3 or not configs:
        return None
    dimensions = []
    if len(configs) <= 40:  # beyond that the names overlap; the colours still tell families
        dimensions.append(
            {
                "label": "configuration",
                "values": list(range(len(configs))),
                "tickvals": list(range(len(configs))),
                "ticktext": [c["label"] for c in configs],
            }
        )
    for name in objectives:
        dimensions.append({"label": name, "values": [c["mean"][name] for c in configs]})
    count = max(len(families) - 1, 1)
    scale = [[i / count, _color(i)] for i in range(len(families))] if len(families) > 1 else None
    trace = _trace(
        "parcoords",
        line={
            "color": [c["family"] for c in configs],
            "colorscale": scale or [[0, _color(0)], [1, _color(0)]],
            "cmin": 0,
            "cmax": count,
        },
        dimensions=dimensions,
    )
    longest = max((len(c["label"]) for c in configs), default=10)
    layout = {
        **_LAYOUT,
        "margin": {"l": min(40 + 6 * longest, 320), "r": 40, "t": 50, "b": 20},
        "height": 380,
    }
    return {"data": [trace], "layout": layout}


def _curve_figure(curve: dict[str, Any] | None, objectives: list[str]) -> dict[str, Any] | None:
    """A run's learning curve: utility shown, each objective a button away."""
    if curve is None:
        return None
    metrics = [m for m in ("utility", *objectives) if m in curve]
    data = [
        {
            "type": "scatter",
            "mode": "lines+markers",
            "x": curve["step"],
            "y": curve[metric],
            "name": metric,
            "visible": index == 0,
            "hovertemplate": f"step %{{x}}<br>{metric} %{{y:.4g}}<extra></extra>",
        }
        for index, metric in enumerate(metrics)
    ]
    buttons = [
        {
            "label": metric,
            "method": "update",
            "args": [{"visible": [m == metric for m in metrics]}, {"yaxis.title.text": metric}],
        }
        for metric in metrics
    ]
    layout = {
        **_LAYOUT,
        "height": 260,
        "margin": {"l": 55, "r": 10, "t": 40, "b": 40},
        "xaxis": {**_AXIS, "title": {"text": "step"}},
        "yaxis": {**_AXIS, "title": {"text": metrics[0] if metrics else ""}},
        "title": {"text": curve["source"], "font": {"size": 12}, "x": 0.02},
        "updatemenus": [
            {"buttons": buttons, "x": 1.0, "xanchor": "right", "y": 1.25, "yanchor": "top"}
        ],
        "showlegend": False,
    }
    return {"data": data, "layout": layout}


def _to_json(data: Any) -> str:
    # allow_nan=False: JSON.parse refuses NaN, so every missing number must be null by now.
    return json.dumps(_plain(data), separators=(",", ":"), allow_nan=False)


def _plain(value: Any) -> Any:
    """``value`` with numpy scalars as Python numbers and NaN or infinity as None."""
    if isinstance(value, dict):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# ---- the page's tables and text -------------------------------------------------------------


def indicator_tables(analysis: Analysis) -> str:
    """The indicators as HTML tables: each seed's front summarised over the seeds (mean, 95%
    bootstrap interval, IQM), and all runs pooled."""
    parts = []
    seeds = analysis.seed_indicators
    if seeds is not None and len(seeds):
        header = ["env", "scope", "seeds"]
        known = [n for n in KNOWN_FRONT_INDICATORS if f"{n}_mean" in seeds.columns]
        names = (*SEED_INDICATORS, *known)
        rows = []
        for _, row in seeds.iterrows():
            cells = [
                html.escape(str(row["env"])),
                html.escape(str(row["scope"])),
                str(row["seeds"]),
            ]
            for name in names:
                cells.append(
                    f"{row[f'{name}_mean']:.4g} <span class=ci>[{row[f'{name}_ci_low']:.4g}, "
                    f"{row[f'{name}_ci_high']:.4g}]</span> <span class=iqm>IQM "
                    f"{row[f'{name}_iqm']:.4g}</span>"
                )
            rows.append(cells)
        parts.append(
            "<h3>Each seed's front, over the seeds</h3><p class=note>Mean over seeds, "
            "<span class=ci>[95% bootstrap interval]</span> and interquartile mean "
            f"(hypervolume reference {list(analysis.reference)}).</p>"
            + _html_table(header + list(names), rows)
        )
    pooled = analysis.indicators
    if len(pooled):
        columns = [c for c in pooled.columns]
        rows = [[_cell(row[c]) for c in columns] for _, row in pooled.iterrows()]
        parts.append(
            "<h3>All runs pooled</h3><p class=note>Every seed's run in one set (a lucky seed "
            "can carry a configuration).</p>" + _html_table(columns, rows)
        )
    return "\n".join(parts) or "<p>No finished runs.</p>"


def _cell(value: Any) -> str:
    if isinstance(value, float | np.floating):
        return "" if math.isnan(value) else f"{value:.4g}"
    return html.escape(str(value))


def _html_table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _summary_line(analysis: Analysis, data: dict[str, Any]) -> str:
    runs = len(data["runs"])
    configs = len(data["configs"])
    return html.escape(
        f"{runs} finished runs in {configs} configurations; Pareto objectives "
        f"{', '.join(analysis.objectives)} (maximised). Hover a point for its run, click it "
        "for its learning curve and greedy episode."
    )


def _menus(data: dict[str, Any]) -> str:
    parts = []
    for axis, chosen in zip(("x", "y"), data["pair"], strict=True):
        options = "".join(
            f"<option value='{html.escape(n)}'{' selected' if n == chosen else ''}>"
            f"{html.escape(n)}</option>"
            for n in data["objectives"]
        )
        parts.append(f"<label>{axis}: <select id='{axis}-objective'>{options}</select></label>")
    return " ".join(parts)


# ---- morl explore -----------------------------------------------------------------------------


# ---- the page --------------------------------------------------------------------------------

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__</title>
<style>
body { font-family: system-ui, sans-serif; margin: 16px 24px; color: #222; }
h1 { font-size: 1.4em; margin: 0 0 4px; }
h2 { font-size: 1.15em; margin: 18px 0 6px; }
h3 { font-size: 1em; margin: 12px 0 4px; }
.note { color: #555; font-size: 0.9em; margin: 2px 0 8px; }
#top { display: flex; gap: 20px; align-items: flex-start; }
#left { flex: 1 1 0; min-width: 480px; }
#detail { flex: 0 0 430px; border-left: 1px solid #ddd; padding-left: 16px; }
#menus { margin: 6px 0; }
#menus select { font-size: 1em; margin-right: 12px; }
#animation { width: 400px; image-rendering: auto; border: 1px solid #ccc; display: block; }
table { border-collapse: collapse; font-size: 0.88em; margin-bottom: 8px; }
th, td { border: 1px solid #ddd; padding: 3px 8px; text-align: left; }
th { background: #f4f4f4; }
.ci { color: #666; } .iqm { color: #888; font-size: 0.9em; }
#seed-buttons button { margin: 2px 4px 2px 0; font-size: 0.85em; }
#policy-box label { display: block; margin-top: 6px; }
#policy-slider { width: 100%; }
</style>
</head>
<body>
<h1>__TITLE__</h1>
<p class=note>__SUMMARY__</p>
<div id=top>
<div id=left>
<div id=menus>__MENUS__</div>
<div id=front></div>
</div>
<div id=detail>
<h2 id=run-title>No point chosen</h2>
<p class=note id=run-facts>Click a point of the front: a run (small dot) or a configuration's
mean (diamond, its first seed).</p>
<div id=seed-buttons></div>
<div id=policy-box hidden>
<label for=policy-slider>Weight of the policy front: <span id=policy-label></span></label>
<input type=range id=policy-slider min=0 max=0 step=1 value=0>
</div>
<table id=run-returns></table>
<img id=animation alt="greedy episode" hidden>
<p class=note id=animation-note></p>
<div id=curve></div>
</div>
</div>
<div id=parcoords-box>
<h2>All objectives: parallel coordinates of the configuration means</h2>
<p class=note>Drag along an axis to keep only the configurations in a range.</p>
<div id=parcoords></div>
</div>
<h2>Indicators</h2>
__INDICATORS__
<script>__PLOTLYJS__</script>
<script type="application/json" id="explorer-data">__DATA__</script>
<script>
"use strict";
const DATA = JSON.parse(document.getElementById("explorer-data").textContent);
const CONFIG = {displaylogo: false, responsive: true};
const front = document.getElementById("front");
const xMenu = document.getElementById("x-objective"), yMenu = document.getElementById("y-objective");
const traceOf = {};
DATA.front.data.forEach((trace, i) => { traceOf[trace.meta] = i; });
let chosen = null;  // {id, policy}: the run shown at the right, and its weight

function fmt(v) { return v === null || v === undefined ? "" : Number(v).toPrecision(4).replace(/\\.?0+$/, ""); }

function pointOf(id, policy) {
  const run = DATA.runs[id];
  return policy >= 0 && run.policies.length ? run.policies[policy].returns : run.returns;
}

function drawChosen() {
  const x = xMenu.value, y = yMenu.value;
  let mark = {x: [[]], y: [[]]}, line = {x: [[]], y: [[]]};
  if (chosen) {
    const at = pointOf(chosen.id, chosen.policy);
    mark = {x: [[at[x]]], y: [[at[y]]]};
    const policies = DATA.runs[chosen.id].policies;
    if (policies.length) {
      const sorted = policies.map(p => p.returns).sort((a, b) => a[x] - b[x]);
      line = {x: [sorted.map(r => r[x])], y: [sorted.map(r => r[y])]};
    }
  }
  Plotly.restyle(front, mark, [traceOf.chosen]);
  Plotly.restyle(front, line, [traceOf.policies]);
}

function setPair() {
  const x = xMenu.value, y = yMenu.value;
  const xs = [], ys = [], index = [];
  DATA.front.series.forEach((s, i) => {
    if (!s) return;
    index.push(i); xs.push(s.values[x]); ys.push(s.values[y]);
  });
  Plotly.restyle(front, {x: xs, y: ys}, index);
  const means = DATA.front.series[traceOf.means];
  Plotly.restyle(front, {"error_x.array": [means.errors[x]], "error_y.array": [means.errors[y]]},
                 [traceOf.means]);
  const line = DATA.fronts[x + "|" + y] || [];
  Plotly.restyle(front, {x: [line.map(i => means.values[x][i])], y: [line.map(i => means.values[y][i])]},
                 [traceOf.front]);
  Plotly.relayout(front, {"xaxis.title.text": x + " (mean return)", "yaxis.title.text": y + " (mean return)"});
  drawChosen();
}

function showReturns() {
  const run = DATA.runs[chosen.id];
  const policy = chosen.policy >= 0 && run.policies.length ? run.policies[chosen.policy] : null;
  const returns = policy ? policy.returns : run.returns;
  let rows = "<tr><th>objective</th><th>mean return</th>" + (policy ? "<th>weight</th>" : "<th>std</th>") + "</tr>";
  DATA.objectives.forEach((name, k) => {
    rows += "<tr><td>" + name + "</td><td>" + fmt(returns[name]) + "</td><td>" +
      fmt(policy ? policy.weights[k] : run.std[name]) + "</td></tr>";
  });
  document.getElementById("run-returns").innerHTML = rows;
  if (policy) document.getElementById("policy-label").textContent = policy.label;
}

function choose(id, policy) {
  const run = DATA.runs[id];
  if (!run) return;
  chosen = {id: id, policy: policy};
  document.getElementById("run-title").textContent = "Run " + id;
  document.getElementById("run-facts").textContent = run.agent + " · " + run.scalarizer +
    " · seed " + run.seed + " · " + run.steps + " steps";
  const siblings = DATA.configs.filter(c => c.runs.includes(id))[0];
  const box = document.getElementById("seed-buttons");
  box.innerHTML = "";
  if (siblings && siblings.runs.length > 1) {
    siblings.runs.forEach((other, k) => {
      const button = document.createElement("button");
      button.textContent = "seed " + siblings.seeds[k] + (other === id ? " (shown)" : "");
      button.disabled = other === id;
      button.onclick = () => choose(other, chosen.policy);
      box.appendChild(button);
    });
  }
  const img = document.getElementById("animation");
  if (run.gif) { img.src = "data:image/gif;base64," + run.gif; img.hidden = false; }
  else { img.removeAttribute("src"); img.hidden = true; }
  document.getElementById("animation-note").textContent = run.gif_note;
  const slider = document.getElementById("policy-slider");
  document.getElementById("policy-box").hidden = !run.policies.length;
  if (run.policies.length) {
    if (chosen.policy < 0) chosen.policy = Math.floor(run.policies.length / 2);
    slider.max = run.policies.length - 1;
    slider.value = chosen.policy;
  }
  if (run.curve) Plotly.react("curve", run.curve.data, run.curve.layout, CONFIG);
  showReturns();
  drawChosen();
}

Plotly.newPlot(front, DATA.front.data, DATA.front.layout, CONFIG).then(() => {
  front.on("plotly_click", event => {
    const point = event.points[0], meta = point.data.meta;
    if (meta === "runs") choose(point.customdata[0], point.customdata[1]);
    if (meta === "means") {
      const config = DATA.configs[point.customdata[0]];
      const run = DATA.runs[config.runs[0]];
      choose(config.runs[0], run.policies.findIndex(p => p.label === config.policy));
    }
  });
  document.body.dataset.ready = "yes";
});
xMenu.onchange = setPair; yMenu.onchange = setPair;
document.getElementById("policy-slider").oninput = event => {
  chosen.policy = Number(event.target.value);
  showReturns();
  drawChosen();
};
if (DATA.parcoords) Plotly.newPlot("parcoords", DATA.parcoords.data, DATA.parcoords.layout, CONFIG);
else document.getElementById("parcoords-box").hidden = true;
</script>
</body>
</html>
"""
