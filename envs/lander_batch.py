"""Many landers stepped together: the engines' forces, the observations and the rewards of every
lander computed as numpy arrays, one pymunk space per lander.

A lander's step spends most of its time outside the physics: the force of its engines, wind
and turbulence, its pose, observation and reward are a few dozen float operations, each of
which costs a Python lander as much as the same operation on an array of 64 landers costs
numpy. ``LanderBatch`` keeps every lander's state in arrays and does that arithmetic once per
step for the whole batch; what is left per lander is the physics (chipmunk's step and a few
reads of the lander's body).

Each lander keeps a space of its own, so the batch's trajectories are those of the single
lander, bit for bit: chipmunk's result depends on the order in which it solves contacts and
joints, and on the solver's iteration count, which the lander lowers in free flight; a shared
space would change both. The float operations are those of ``MOLunarLander._advance`` in the
same order, and sine, cosine and tanh are Python's ``math`` functions (numpy's vectorised ones
may round differently on some CPUs). Resets are the single lander's own ``reset``, made by each
lander's ``MOLunarLander``, whose random generator the batch goes on drawing from.

    batch = LanderBatch(64, enable_wind=True)
    obs = batch.reset(seeds=range(64))
    obs, rewards, terminated, truncated = batch.step(actions)
    obs[ended] = batch.reset_landers(np.flatnonzero(ended))

The batch steps ``make_env``'s lander: ``MOLunarLander`` under Gymnasium's time limit (an
episode is truncated after ``max_episode_steps`` steps); it draws nothing, and a lander inside
it cannot be pickled or moved by hand (``place_lander``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from morl.envs import lunar_lander as L
from morl.envs.constants import CHUNKS, DT

_cp = L._cp
_sin, _cos, _tanh = math.sin, math.cos, math.tanh
_DISCRETE = np.array(L._DISCRETE_THROTTLES, dtype=np.float64)
_CLIP_LOW = np.array([low for low, _ in L._CLIP])
_CLIP_HIGH = np.array([high for _, high in L._CLIP])
_PAIRS = L._DISPERSION_BLOCK // 2  # dispersion draws come in pairs, one pair a step
# What each lander's physics step reports: its Box2D pose (x, y, vx, vy, angle, spin), the
# angle's sine and cosine, and the rest test, leg contacts and crash flag (1.0 or 0.0).
_PHYSICS_COLUMNS = 12
_POSITION_DIVISORS = np.array([L._OBS_X_SCALE, L._OBS_Y_SCALE])
_VELOCITY_FACTORS = np.array([L._OBS_VX_SCALE, L._OBS_VY_SCALE, 1.0, L._OBS_W_SCALE])


# The settings every lander of a batch must share, by MOLunarLander attribute.
_SHARED_SETTINGS = (
    "continuous",
    "enable_wind",
    "wind_power",
    "turbulence_power",
    "terminal_shaping_and_fuel",
    "observe_rest",
    "reward_layout",
)
# The wrappers make_env puts around the lander (gymnasium.make's TimeLimit and OrderEnforcing,
# morl's VectorRewardEnv); an env with any other wrapper is not stepped as a batch.
_PLAIN_WRAPPERS = ("VectorRewardEnv", "TimeLimit", "OrderEnforcing")
# From this many landers on, a batch steps them faster than a loop over their envs; below, the
# batch's fixed cost per step (about a hundred numpy calls) outweighs what it saves
# (benchmarks/lander_batch_speed.py, RESULTS.md "Many landers as one batch": 0.69x at 16,
# 0.95x at 32, 1.23x at 64 and 2.09x at 256 landers).
BATCH_PAYS_FROM = 64


class LanderBatch:
    """``num_landers`` landers of one configuration, stepped as one.

    Args:
        num_landers: how many landers.
        max_episode_steps: Gymnasium's time limit on an episode (``make_env``'s is 1000).
        **lander_kwargs: ``MOLunarLander``'s keyword arguments (``continuous``,
            ``enable_wind``, ...), the same for every lander; ``render_mode`` is refused.

    ``LanderBatch.adopt(envs)`` takes over the landers of ``make_env`` envs in mid-episode.
    """

    def __init__(
        self,
        num_landers: int,
        *,
        max_episode_steps: int = 1000,
        **lander_kwargs: Any,
    ) -> None:
        if isinstance(num_landers, bool) or not isinstance(num_landers, int) or num_landers < 1:
            raise ValueError(f"num_landers={num_landers!r} is invalid; allowed: an integer >= 1")
        if lander_kwargs.get("render_mode") is not None:
            raise ValueError(
                f"render_mode={lander_kwargs['render_mode']!r}: a LanderBatch draws nothing "
                "(allowed: leave it out, and render a single MOLunarLander)"
            )
        landers = [L.MOLunarLander(**lander_kwargs) for _ in range(num_landers)]
        self._take(landers, max_episode_steps)

    @classmethod
    def adopt(cls, envs: Sequence[Any]) -> LanderBatch | None:
        """A batch that steps the landers of ``envs`` (``make_env`` envs whose episodes have
        started) from where they are, or None where they cannot be batched: an env that is
        not the morl lander, has a wrapper ``make_env`` does not add, draws frames, or differs
        from the first in its settings or time limit. The envs themselves are not to be
        stepped any more; the batch steps their landers."""
        landers, limits, elapsed = [], set(), []
        for env in envs:
            wrapper = env
            limit = None
            while wrapper is not getattr(wrapper, "unwrapped", wrapper):
                name = type(wrapper).__name__
                if name not in _PLAIN_WRAPPERS:
                    return None
                if name == "TimeLimit":
                    limit = wrapper._max_episode_steps
                    elapsed.append(wrapper._elapsed_steps)
                wrapper = wrapper.env
            lander = wrapper
            if type(lander) is not L.MOLunarLander or lander._renderer is not None:
                return None
            if limit is None or lander._world is None or lander._prev_potential is None:
                return None  # no episode yet, or one placed by hand (place_lander)
            landers.append(lander)
            limits.add(limit)
        if not landers or len(limits) != 1:
            return None
        first = landers[0]
        if any(
            getattr(lander, name) != getattr(first, name)
            for lander in landers
            for name in _SHARED_SETTINGS
        ):
            return None
        batch = cls.__new__(cls)
        batch._take(landers, limits.pop())
        for i, lander in enumerate(landers):
            batch._load(i, lander)
            batch._elapsed[i] = elapsed[i]
        return batch

    def _take(self, landers: list[L.MOLunarLander], max_episode_steps: int) -> None:
        """Hold ``landers`` (one configuration) under the time limit ``max_episode_steps``."""
        if (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int)
            or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps={max_episode_steps!r} is invalid; allowed: an integer >= 1"
            )
        self.num_landers = n = len(landers)
        self.max_episode_steps = max_episode_steps
        self.landers = landers
        first = landers[0]
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        self.reward_space = first.reward_space
        self.objectives = first.objectives
        self.reward_dim = first.reward_dim
        self.continuous = first.continuous
        self._wind = first.enable_wind
        self._wind_power = first.wind_power
        self._turbulence_power = first.turbulence_power
        self._keep_terminal = first.terminal_shaping_and_fuel
        self._mo_gymnasium_reward = first._mo_gymnasium_reward
        self._observe_rest = first.observe_rest
        self._worlds: list[L._World | None] = [None] * n
        self._rows = np.arange(n)
        # The state MOLunarLander keeps in attributes, one entry per lander.
        self._x = np.zeros(n)
        self._y = np.zeros(n)
        self._vy = np.zeros(n)
        self._tip_x = np.zeros(n)
        self._tip_y = np.ones(n)
        self._potential = np.zeros(n)
        self._leg_first_given = np.zeros(n, dtype=bool)
        self._rest_steps = np.zeros(n, dtype=np.int64)
        self._contact = np.zeros((n, 2), dtype=bool)
        self._wind_index = [0] * n
        self._torque_index = [0] * n
        self._dispersion = np.zeros((n, _PAIRS, 2))
        self._pair = np.zeros(n, dtype=np.int64)
        self._elapsed = np.zeros(n, dtype=np.int64)
        # Per lander and terrain segment, the height below which the full solver count is used.
        self._near_ground_y = np.zeros((n, CHUNKS - 1))
        self._chunk_width = np.ones(n)
        # Subtracted from (x, y, vx, vy, angle, spin): the observation's origin.
        self._feature_shift = np.zeros((n, 6))
        self._feature_shift[:, 0] = L._OBS_X_SCALE
        self._started = np.zeros(n, dtype=bool)
        # Gymnasium's scalar reward of each lander's last step (info["gymnasium_reward"]).
        self.gymnasium_rewards = np.zeros(n)

    # ------------------------------------------------------------------ episodes
    def reset(self, seeds: Iterable[int | None] | None = None) -> np.ndarray:
        """Start an episode on every lander (``seeds``: one per lander, or None); return the
        first observations, shape ``(num_landers, obs_dim)``."""
        seeds = [None] * self.num_landers if seeds is None else list(seeds)
        if len(seeds) != self.num_landers:
            raise ValueError(
                f"{len(seeds)} seeds for {self.num_landers} landers (allowed: one seed or None "
                "per lander, or seeds=None)"
            )
        return self._reset(range(self.num_landers), seeds)

    def reset_landers(
        self, indices: Sequence[int] | np.ndarray, seeds: Sequence[int | None] | None = None
    ) -> np.ndarray:
        """Start a new episode on the landers ``indices``, each drawing from its own generator
        (as an ended episode's reset does) or reseeded with ``seeds`` (one per index); return
        their first observations."""
        seeds = [None] * len(indices) if seeds is None else list(seeds)
        if len(seeds) != len(indices):
            raise ValueError(
                f"{len(seeds)} seeds for {len(indices)} landers to reset (allowed: one seed or "
                "None per index, or seeds=None)"
            )
        return self._reset(indices, seeds)

    def _reset(self, indices: Iterable[int], seeds: Sequence[int | None]) -> np.ndarray:
        observations = []
        for i, seed in zip(indices, seeds, strict=True):
            i = int(i)
            lander = self.landers[i]
            observation, _ = lander.reset(seed=seed)
            observations.append(observation)
            self._load(i, lander)
            self._elapsed[i] = 0
        return np.array(observations, dtype=np.float32).reshape(
            len(observations), *self.observation_space.shape
        )

    def _load(self, i: int, lander: L.MOLunarLander) -> None:
        """Take lander ``i``'s state from its ``MOLunarLander`` (current after its reset and
        after each of its own steps)."""
        if lander._prev_potential is None:
            raise ValueError(
                "a lander placed by hand (place_lander) cannot join a LanderBatch before its "
                "next step (allowed: landers after reset() or step())"
            )
        world = lander._world
        self._worlds[i] = world
        self._x[i], self._y[i], self._vy[i] = lander._x, lander._y, lander._vy
        self._tip_x[i], self._tip_y[i] = lander._tip
        self._potential[i] = lander._prev_potential
        self._leg_first_given[i] = lander._leg_first_given
        self._rest_steps[i] = lander._rest_steps
        self._contact[i] = lander._contact
        self._wind_index[i] = lander._wind_index
        self._torque_index[i] = lander._torque_index
        self._dispersion[i] = np.reshape(lander._dispersion, (-1, 2))
        self._pair[i] = lander._dispersion_index // 2
        self._near_ground_y[i] = world.near_ground_y
        self._chunk_width[i] = world.chunk_width
        self._feature_shift[i, 1] = world.obs_y_offset
        self._started[i] = True

    # ----------------------------------------------------------------------- step
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Step every lander with its action; return (observations, reward vectors,
        terminated, truncated). A lander whose episode ended goes on being simulated, its
        results meaningless, until ``reset_landers`` starts its next episode."""
        if not self._started.all():
            raise RuntimeError(
                "LanderBatch.step() was called before reset(); call batch.reset() first"
            )
        throttles = self._throttles(actions)
        forces = self._forces(throttles)
        physics = self._step_physics(forces.tolist(), self._solver_iterations())
        return self._outcomes(physics, throttles)

    def step_into(
        self,
        actions: Any,
        next_obs: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        after: np.ndarray,
    ) -> None:
        """``step`` with same-step autoreset, written into the given arrays: each transition's
        next observation (an ended episode's true last one), reward vector and end flags, and
        in ``after`` the observations to act on next (a new episode's first where one ended)."""
        observations, step_rewards, step_terminated, step_truncated = self.step(actions)
        next_obs[...] = observations
        rewards[...] = step_rewards
        terminated[...] = step_terminated
        truncated[...] = step_truncated
        ended = np.flatnonzero(step_terminated | step_truncated)
        if len(ended):
            observations[ended] = self.reset_landers(ended)
        after[...] = observations

    def _throttles(self, actions: Any) -> np.ndarray:
        """Each lander's (main throttle, side throttle, side direction) as the rows of an
        ``(n, 3)`` array, after the single lander's checks of its action."""
        n = self.num_landers
        if self.continuous:
            values = np.asarray(actions, dtype=np.float64)
            if values.shape != (n, 2):
                raise L.InvalidActionError(
                    f"actions of shape {values.shape} for {n} landers; expected ({n}, 2) "
                    "floats (main, lateral) in [-1, 1]"
                )
            if not (values.min() >= -1.0 and values.max() <= 1.0):  # NaN fails both
                inside = ((values >= -1.0) & (values <= 1.0)).all(axis=1)
                bad = int(np.flatnonzero(~inside)[0])
                reason = "contains NaN" if np.isnan(values[bad]).any() else "is outside [-1, 1]"
                raise L.InvalidActionError(
                    f"lander {bad}'s action {values[bad].tolist()} {reason}; it must lie in "
                    f"the action space {self.action_space}"
                )
            main_cmd, lateral = values[:, 0], values[:, 1]
            throttles = np.empty((n, 3))
            throttles[:, 0] = np.where(main_cmd > 0.0, (main_cmd + 1.0) * 0.5, 0.0)
            right, left = lateral > 0.5, lateral < -0.5
            throttles[:, 1] = np.where(right, lateral, np.where(left, -lateral, 0.0))
            throttles[:, 2] = np.where(right, 1.0, np.where(left, -1.0, 0.0))
            return throttles
        chosen = np.asarray(actions)
        allowed = "integers 0 (noop), 1 (left engine), 2 (main engine) or 3 (right engine)"
        if chosen.shape != (n,) or chosen.dtype.kind not in "iu":
            raise L.InvalidActionError(
                f"actions of shape {chosen.shape} and dtype {chosen.dtype} for {n} landers; "
                f"expected ({n},) {allowed}"
            )
        if not (chosen.min() >= 0 and chosen.max() <= 3):
            bad = int(np.flatnonzero((chosen < 0) | (chosen > 3))[0])
            raise L.InvalidActionError(
                f"lander {bad}'s action {int(chosen[bad])} is not in the action space "
                f"{self.action_space}: expected {allowed}"
            )
        return _DISCRETE[chosen]

    def _forces(self, throttles: np.ndarray) -> np.ndarray:
        """Each lander's (force x, force y, torque) for this step, as the rows of an ``(n, 3)``
        array: ``MOLunarLander._applied_force``'s sums, in its order, over arrays."""
        n = self.num_landers
        forces = np.zeros((n, 3))
        if self._wind:
            windy = ~(self._contact[:, 0] | self._contact[:, 1])
            for i in np.flatnonzero(windy).tolist():
                wind_index, torque_index = self._wind_index[i], self._torque_index[i]
                wind = _tanh(_sin(0.02 * wind_index) + _sin(L._PI * 0.01 * wind_index))
                turbulence = _tanh(_sin(0.02 * torque_index) + _sin(L._PI * 0.01 * torque_index))
                self._wind_index[i] = wind_index + 1
                self._torque_index[i] = torque_index + 1
                forces[i, 0] = 0.0 + wind * self._wind_power
                forces[i, 2] = 0.0 + turbulence * self._turbulence_power
        main, side = throttles[:, 0], throttles[:, 1]
        fires_main, fires_side = main > 0.0, side > 0.0

        # Two dispersion draws every step, whether an engine fires or not: the block holds
        # them in pairs, and ``_pair`` is the next pair of each lander.
        pair = self._pair
        if pair.max() >= _PAIRS:
            for i in np.flatnonzero(pair >= _PAIRS).tolist():
                self._dispersion[i] = np.reshape(self.landers[i]._refill_dispersion(), (-1, 2))
                pair[i] = 0
        drawn = self._dispersion[self._rows, pair]
        pair += 1
        if not (fires_main.any() or fires_side.any()):
            return forces
        d0, d1 = drawn[:, 0], drawn[:, 1]
        tip_x, tip_y = self._tip_x, self._tip_y
        # The sideways unit vector is (-tip_y, tip_x); the centre of mass, relative to the
        # body's origin, sets the engines' lever arms.
        side_x, side_y = -tip_y, tip_x
        com_x = -tip_x * L._COG_Y
        com_y = tip_y * L._COG_Y
        force_x, force_y, torque = forces[:, 0], forces[:, 1], forces[:, 2]
        if fires_main.any():
            reach = L._MAIN_REACH + 2.0 * d0
            ox = tip_x * reach + side_x * d1
            oy = -tip_y * reach - side_y * d1
            power = L._MAIN_FORCE * main
            fx, fy = -ox * power, -oy * power
            force_x = np.where(fires_main, force_x + fx, force_x)
            force_y = np.where(fires_main, force_y + fy, force_y)
            torque = np.where(fires_main, torque + ((ox - com_x) * fy - (oy - com_y) * fx), torque)
        if fires_side.any():
            reach = 3.0 * d1 + throttles[:, 2] * L._SIDE_AWAY
            ox = tip_x * d0 + side_x * reach
            oy = -tip_y * d0 - side_y * reach
            arm_x = ox - tip_x * L._SIDE_X_OFFSET
            arm_y = oy + tip_y * L._SIDE_HEIGHT
            power = L._SIDE_FORCE * side
            fx, fy = -ox * power, -oy * power
            force_x = np.where(fires_side, force_x + fx, force_x)
            force_y = np.where(fires_side, force_y + fy, force_y)
            torque = np.where(
                fires_side, torque + ((arm_x - com_x) * fy - (arm_y - com_y) * fx), torque
            )
        forces[:, 0], forces[:, 1], forces[:, 2] = force_x, force_y, torque
        return forces

    def _solver_iterations(self) -> list[int]:
        """The full solver count for landers near the ground, the flight count elsewhere."""
        segment = (self._x / self._chunk_width).astype(np.int64)
        np.minimum(np.maximum(segment, 0, out=segment), L._LAST_SEGMENT, out=segment)
        near = self._y + self._vy * DT <= self._near_ground_y[self._rows, segment]
        return np.where(near, L.SOLVER_ITERATIONS, L.FLIGHT_SOLVER_ITERATIONS).tolist()

    def _step_physics(self, forces: list[list[float]], iterations: list[int]) -> np.ndarray:
        """Apply the forces, step each space, and read each lander's Box2D pose (see
        ``MOLunarLander._update_pose``): rows of ``_PHYSICS_COLUMNS``."""
        cp = _cp
        step, get_position, get_velocity = (
            cp.cpSpaceStep,
            cp.cpBodyGetPosition,
            cp.cpBodyGetVelocity,
        )
        get_spin, get_angle = cp.cpBodyGetAngularVelocity, cp.cpBodyGetAngle
        cog_y, linear_sleep, angular_sleep = L._COG_Y, L._LINEAR_SLEEP_SQ, L._ANGULAR_SLEEP_SQ
        values: list[float] = []
        extend = values.extend
        for world, (force_x, force_y, torque), count in zip(
            self._worlds, forces, iterations, strict=True
        ):
            lander = world.lander_ptr
            if force_x or force_y:
                cp.cpBodySetForce(lander, (force_x, force_y))
            if torque:
                cp.cpBodySetTorque(lander, torque)
            if count != world.iterations:
                cp.cpSpaceSetIterations(world.space_ptr, count)
                world.iterations = count
            step(world.space_ptr, DT)
            position = get_position(lander)
            velocity = get_velocity(lander)
            vx, vy = velocity.x, velocity.y
            spin = get_spin(lander)
            old_angle = get_angle(lander)
            angle = old_angle + spin * DT
            tip_x, tip_y = _sin(angle), _cos(angle)
            resting = vx * vx + vy * vy <= linear_sleep and spin * spin <= angular_sleep
            if resting:
                resting = L._legs_at_rest(world)
            contacts = world.leg_contacts
            extend(
                (
                    position.x + vx * DT + cog_y * (tip_x - _sin(old_angle)),
                    position.y + vy * DT - cog_y * (tip_y - _cos(old_angle)),
                    vx,
                    vy,
                    angle,
                    spin,
                    tip_x,
                    tip_y,
                    resting,
                    contacts[0] > 0,
                    contacts[1] > 0,
                    world.crashed,
                )
            )
        count = len(values)
        return np.fromiter(values, np.float64, count).reshape(-1, _PHYSICS_COLUMNS)

    def _outcomes(
        self, physics: np.ndarray, throttles: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Observations, rewards and end flags: ``MOLunarLander._advance``'s arithmetic over
        arrays."""
        self._x, self._y = physics[:, 0], physics[:, 1]
        self._vy = physics[:, 3]
        self._tip_x, self._tip_y = physics[:, 6], physics[:, 7]
        resting = physics[:, 8] > 0.0
        contact = physics[:, 9:11] > 0.0
        crashed = physics[:, 11] > 0.0
        self._contact = contact
        rest_steps = np.where(resting, self._rest_steps + 1, 0)
        self._rest_steps = rest_steps

        # (x, y, vx, vy, angle, spin) -> the observation's first six: the positions are
        # shifted and divided, the velocities multiplied (the angle by 1, which leaves it).
        features = physics[:, :6] - self._feature_shift
        features[:, :2] /= _POSITION_DIVISORS
        features[:, 2:] *= _VELOCITY_FACTORS
        off_screen = np.abs(features[:, 0]) >= 1.0
        # Clipping a value inside the box leaves it as it is, so every row is clipped.
        # (np.clip's wrapper costs more than the two ufuncs it calls.)
        np.minimum(np.maximum(features, _CLIP_LOW, out=features), _CLIP_HIGH, out=features)
        squares = features * features
        legs_down = contact.sum(axis=1)
        potential = (
            -100.0 * np.sqrt(squares[:, 0] + squares[:, 1])
            - 100.0 * np.sqrt(squares[:, 2] + squares[:, 3])
            - 100.0 * np.abs(features[:, 4])
            + 10.0 * legs_down
        )
        shaping = potential - self._potential
        self._potential = potential
        main, side = throttles[:, 0], throttles[:, 1]
        fuel = -(0.30 * main + 0.03 * side)

        first_touch = (legs_down > 0) & ~self._leg_first_given
        if first_touch.any():
            self._leg_first_given |= first_touch
            # +1 for the left leg alone, -1 for the right leg alone, 0 for both at once.
            leg_first = np.where(first_touch, contact[:, 1] * 1.0 - contact[:, 0], 0.0)
        else:
            leg_first = 0.0

        at_rest = rest_steps >= L.REST_STEPS
        terminated = crashed | off_screen | at_rest
        # Gymnasium lets "at rest" win over a crash.
        landing = np.where(at_rest, 100.0, np.where(terminated, -100.0, 0.0))
        # Gymnasium's scalar reward, the single lander's info["gymnasium_reward"].
        self.gymnasium_rewards = np.where(terminated, landing, shaping + fuel)
        if not self._keep_terminal and terminated.any():
            shaping = np.where(terminated, 0.0, shaping)
            fuel = np.where(terminated, 0.0, fuel)

        n = self.num_landers
        observations = np.empty((n, self.observation_space.shape[0]), dtype=np.float32)
        observations[:, :6] = features
        observations[:, 6:8] = contact
        if self._observe_rest:
            observations[:, 8] = np.minimum(rest_steps, L.REST_STEPS) / L.REST_STEPS
        rewards = np.empty((n, self.reward_dim), dtype=np.float32)
        rewards[:, 0] = landing
        if self._mo_gymnasium_reward:
            rewards[:, 1] = shaping
            rewards[:, 2:] = -throttles[:, :2]
        else:
            rewards[:, 1], rewards[:, 2], rewards[:, 3] = leg_first, shaping, fuel

        self._elapsed += 1
        truncated = self._elapsed >= self.max_episode_steps
        return observations, rewards, terminated, truncated

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError(
            "a LanderBatch cannot be pickled (its landers' state lives in the batch's arrays); "
            "pickle single MOLunarLander envs instead"
        )

    def close(self) -> None:
        """Close every lander."""
        for lander in self.landers:
            lander.close()
