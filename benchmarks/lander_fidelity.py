"""Do controllers carry over between Gymnasium's Box2D lander and morl's pymunk port?

Runs the same controllers on ``LunarLander-v3`` and ``morl/MOLunarLander-v0`` (and their
continuous variants) over the same seeds. A seed gives both envs the same terrain and the same
initial push, since morl's lander draws its random numbers in Gymnasium's order. Compares the
mean Gymnasium score (morl's ``info["gymnasium_reward"]``), episode lengths, and the rates of
landing at rest, crashing (or leaving the screen) and reaching the 1000-step limit.

A third env, "gymnasium, contacts counted", is Gymnasium's lander with one change: a leg's
ground-contact flag counts the leg's contacts, as morl's lander does, instead of being set on
every begin and cleared on every end of a contact. Gymnasium's flag drops to 0 while a leg
slides from one terrain segment onto the next, and its discrete heuristic, believing itself
airborne, then brakes with its engines; this row shows how much of the difference between the
two landers that accounts for.

A drop test comes first: each lander, level and at rest with its legs on their stops, is
released at a range of heights above the pad with its engines off; where it starts to crash
measures how hard a landing the legs absorb. Then the first observations of seeds 0..9 (the
reset's push, and with wind on the wind's first force added to it) are compared, component by
component, against ``FIRST_OBSERVATION_TOLERANCE``; the tests hold the lander to the same
tolerances.

Controllers: Gymnasium's own ``heuristic`` (imported from gymnasium, discrete and continuous),
uniformly random actions (seeded), and no-op. Needs the ``bench`` extra (``gymnasium[box2d]``).

    OMP_NUM_THREADS=1 flock /tmp/morl-bench.lock .venv/bin/python benchmarks/lander_fidelity.py
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

if __name__ == "__main__":  # not when a test imports the tolerances
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from Box2D.b2 import contactListener  # noqa: E402
from gymnasium.envs.box2d.lunar_lander import LunarLander, heuristic  # noqa: E402
from tqdm import tqdm  # noqa: E402

import morl.envs  # noqa: E402, F401  (registers the ids)


class _CountingContacts(contactListener):
    """Gymnasium's contact rules, with each leg's contacts counted."""

    def __init__(self, env: LunarLander) -> None:
        contactListener.__init__(self)
        self.env = env
        self.counts = [0, 0]

    def _legs(self, contact):
        bodies = (contact.fixtureA.body, contact.fixtureB.body)
        return [i for i, leg in enumerate(self.env.legs) if leg in bodies]

    def BeginContact(self, contact):  # noqa: N802  (Box2D's callback name)
        if self.env.lander in (contact.fixtureA.body, contact.fixtureB.body):
            self.env.game_over = True
        for i in self._legs(contact):
            self.counts[i] += 1
            self.env.legs[i].ground_contact = True

    def EndContact(self, contact):  # noqa: N802
        for i in self._legs(contact):
            self.counts[i] -= 1
            self.env.legs[i].ground_contact = self.counts[i] > 0


class CountedContactsLunarLander(LunarLander):
    """Gymnasium's LunarLander-v3 whose leg-contact flags count contacts."""

    def reset(self, *, seed=None, options=None):
        observation, info = super().reset(seed=seed, options=options)
        # The reset's single step starts high above the ground: no contact exists yet.
        self.world.contactListener_keepref = _CountingContacts(self)
        self.world.contactListener = self.world.contactListener_keepref
        return observation, info


Controller = Callable[[gym.Env, np.ndarray, np.random.Generator], object]


def heuristic_controller(env: gym.Env, observation: np.ndarray, rng: np.random.Generator):
    return heuristic(env, observation)


def random_controller(env: gym.Env, observation: np.ndarray, rng: np.random.Generator):
    if env.unwrapped.continuous:
        return rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
    return int(rng.integers(4))


def noop_controller(env: gym.Env, observation: np.ndarray, rng: np.random.Generator):
    return np.zeros(2, dtype=np.float32) if env.unwrapped.continuous else 0


CONTROLLERS: dict[str, Controller] = {
    "heuristic": heuristic_controller,
    "random": random_controller,
    "noop": noop_controller,
}


@dataclass
class Episode:
    score: float
    length: int
    outcome: str  # "landed", "crashed" or "time limit"


def run_episode(env: gym.Env, controller: Controller, seed: int) -> Episode:
    rng = np.random.default_rng(seed + 1_000_003)
    observation, _ = env.reset(seed=seed)
    score, length = 0.0, 0
    while True:
        observation, reward, terminated, truncated, info = env.step(
            controller(env, observation, rng)
        )
        score += float(info["gymnasium_reward"]) if "gymnasium_reward" in info else float(reward)
        length += 1
        if terminated or truncated:
            break
    if truncated and not terminated:
        outcome = "time limit"
    else:
        final = info.get("gymnasium_reward", reward)
        outcome = "landed" if final == 100 else "crashed"
    return Episode(score, length, outcome)


def summarize(episodes: list[Episode]) -> dict[str, float]:
    scores = np.array([episode.score for episode in episodes])
    lengths = np.array([episode.length for episode in episodes])
    outcomes = [episode.outcome for episode in episodes]
    return {
        "score": scores.mean(),
        "score_std": scores.std(),
        "length": lengths.mean(),
        "landed": outcomes.count("landed") / len(outcomes),
        "crashed": outcomes.count("crashed") / len(outcomes),
        "time limit": outcomes.count("time limit") / len(outcomes),
        "solved": float((scores >= 200).mean()),
    }


DROP_HEIGHTS = tuple(round(0.8 + 0.01 * i, 2) for i in range(16))  # origin above the pad, m

# Largest difference allowed between the two landers' first observations (x, y, vx, vy, angle,
# angular velocity, leg contacts; Gymnasium's normalised units). Positions and velocities agree
# within 0.002. Box2D's first step snaps the legs from their initial pose, 0.05 rad outside
# their stops, onto the stops; the kick turns the body by a few milliradians and sets it
# spinning at up to 0.07 (normalised) more than pymunk's legs, which start on their stops.
FIRST_OBSERVATION_TOLERANCE = (0.002, 0.002, 0.002, 0.002, 0.01, 0.1, 0.0, 0.0)
FIRST_OBSERVATION_SEEDS = tuple(range(10))


OPTION_VARIANTS = (
    {"gravity": -11.9},
    {"gravity": -3.0},
    {"enable_wind": True, "wind_power": 15.0, "turbulence_power": 1.5},
)


def first_observation_differences(enable_wind: bool) -> np.ndarray:
    """|Gymnasium's first observation - morl's| per seed of FIRST_OBSERVATION_SEEDS, shape (n, 8)."""
    differences = []
    for seed in FIRST_OBSERVATION_SEEDS:
        reference, _ = LunarLander(enable_wind=enable_wind).reset(seed=seed)
        ours, _ = morl.envs.MOLunarLander(enable_wind=enable_wind).reset(seed=seed)
        differences.append(np.abs(reference.astype(np.float64) - ours))
    return np.array(differences)


def drop_outcome(lander: str, height: float, seed: int = 3) -> str:
    """Release the lander level and at rest, legs at their stops, ``height`` m above the pad;
    no engines."""
    if lander == "gymnasium":
        env = LunarLander()
        env.reset(seed=seed)
        for _ in range(30):  # let the legs swing onto their stops
            env.step(0)
        # The push has tilted the body a little; a tilted lander lands on one leg first and
        # crashes from lower down, so it is turned level, legs and all, like morl's below.
        pad_surface = 0.99 * env.helipad_y
        origin_x, origin_y = env.lander.position
        turn = -env.lander.angle
        cos, sin = math.cos(turn), math.sin(turn)
        for body in (env.lander, *env.legs):
            dx, dy = body.position[0] - origin_x, body.position[1] - origin_y
            body.position = (
                origin_x + cos * dx - sin * dy,
                pad_surface + height + sin * dx + cos * dy,
            )
            body.angle = body.angle + turn
            body.linearVelocity = (0.0, 0.0)
            body.angularVelocity = 0.0
    else:
        env = gym.make("morl/MOLunarLander-v0", disable_env_checker=True).unwrapped
        env.reset(seed=seed)
        terrain = env.terrain
        env.place_lander((terrain.pad_x1 + terrain.pad_x2) / 2, 0.99 * terrain.pad_y + height)
    for _ in range(500):
        _, reward, terminated, _, info = env.step(0)
        if terminated:
            final = info.get("gymnasium_reward", reward)
            return "lands" if final == 100 else "crashes"
    return "still moving"


def print_options_table(episodes: int, first_seed: int) -> None:
    """Gymnasium's discrete heuristic on both landers (and Gymnasium's with counted contacts)
    under each of OPTION_VARIANTS."""
    seeds = range(first_seed, first_seed + episodes)
    print(
        f"Gymnasium's heuristic under the options (discrete actions, seeds "
        f"{seeds[0]}..{seeds[-1]}):"
    )
    print("| options | env | mean score (std) | mean length | landed | crashed | time limit |")
    print("|---|---|---|---|---|---|---|")
    for options in OPTION_VARIANTS:
        label = ", ".join(f"{key}={value}" for key, value in options.items())
        for name, env in (
            ("gymnasium", gym.make("LunarLander-v3", disable_env_checker=True, **options)),
            (
                "gymnasium, contacts counted",
                gym.wrappers.TimeLimit(
                    CountedContactsLunarLander(**options), max_episode_steps=1000
                ),
            ),
            ("morl", gym.make("morl/MOLunarLander-v0", disable_env_checker=True, **options)),
        ):
            stats = summarize([run_episode(env, heuristic_controller, seed) for seed in seeds])
            print(
                f"| {label} | {name} | {stats['score']:.1f} ({stats['score_std']:.1f}) "
                f"| {stats['length']:.1f} | {stats['landed']:.0%} | {stats['crashed']:.0%} "
                f"| {stats['time limit']:.0%} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100, help="episodes per cell")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument(
        "--options-only",
        action="store_true",
        help="run only the table of the heuristic under the options (gravity, wind)",
    )
    args = parser.parse_args()
    if args.options_only:
        print_options_table(args.episodes, args.seed)
        return

    pairs = {
        "discrete": ("LunarLander-v3", {}, "morl/MOLunarLander-v0"),
        "continuous": ("LunarLander-v3", {"continuous": True}, "morl/MOLunarLanderContinuous-v0"),
    }
    rows = []
    for mode, (gym_id, gym_kwargs, morl_id) in pairs.items():
        envs = {
            "gymnasium": gym.make(gym_id, disable_env_checker=True, **gym_kwargs),
            "gymnasium, contacts counted": gym.wrappers.TimeLimit(
                CountedContactsLunarLander(**gym_kwargs), max_episode_steps=1000
            ),
            "morl": gym.make(morl_id, disable_env_checker=True),
        }
        for name, controller in CONTROLLERS.items():
            for label, env in envs.items():
                seeds = range(args.seed, args.seed + args.episodes)
                episodes = [
                    run_episode(env, controller, seed)
                    for seed in tqdm(seeds, desc=f"{mode} {name} {label}", leave=False)
                ]
                rows.append((mode, name, label, summarize(episodes)))

    print("Drop test: released level and at rest, legs at their stops, origin h metres above")
    print("the pad (l: lands at rest, c: crashes)")
    print("| h (m) | " + " | ".join(f"{h:.2f}" for h in DROP_HEIGHTS) + " |")
    print("|---" * (len(DROP_HEIGHTS) + 1) + "|")
    for lander in ("gymnasium", "morl"):
        outcomes = [drop_outcome(lander, h)[0] for h in DROP_HEIGHTS]
        print(f"| {lander} | " + " | ".join(outcomes) + " |")
    print()
    seeds = FIRST_OBSERVATION_SEEDS
    print(f"First observations, seeds {seeds[0]}..{seeds[-1]}: largest |gymnasium - morl|")
    print("| wind | x | y | vx | vy | angle | angular velocity | legs | within tolerance |")
    print("|---|---|---|---|---|---|---|---|---|")
    for enable_wind in (False, True):
        largest = first_observation_differences(enable_wind).max(axis=0)
        within = bool(np.all(largest <= np.array(FIRST_OBSERVATION_TOLERANCE)))
        cells = " | ".join(f"{value:.4f}" for value in largest[:6])
        print(
            f"| {'on' if enable_wind else 'off'} | {cells} | {largest[6:].max():.0f} | {within} |"
        )
    tolerance = ", ".join(f"{value:g}" for value in FIRST_OBSERVATION_TOLERANCE[:6])
    print(f"(tolerance: {tolerance}; legs exact)")
    print()
    print_options_table(args.episodes, args.seed)
    print()
    print(f"{args.episodes} episodes per row, seeds {args.seed}..{args.seed + args.episodes - 1}")
    print()
    print(
        "| actions | controller | env | mean score (std) | mean length | landed | crashed "
        "| time limit | score >= 200 |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for mode, name, label, stats in rows:
        print(
            f"| {mode} | {name} | {label} | {stats['score']:.1f} ({stats['score_std']:.1f}) "
            f"| {stats['length']:.1f} | {stats['landed']:.0%} | {stats['crashed']:.0%} "
            f"| {stats['time limit']:.0%} | {stats['solved']:.0%} |"
        )


if __name__ == "__main__":
    main()
