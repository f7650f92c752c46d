"""A multi-objective lunar lander simulated with pymunk.

The dynamics, observation and action semantics are those of Gymnasium's LunarLander-v3 (Box2D),
ported to pymunk 7. The reward is a vector of four objectives:

====  ==========  ==========================================================================
 idx  name        per step
====  ==========  ==========================================================================
  0   landing     +100 on the step that ends the episode at rest, -100 on a crash or on
                  leaving the screen, else 0
  1   leg_first   +1 on the first step at which only the left leg (-x side) touches the
                  ground, -1 if only the right leg touches first, 0 otherwise; once per episode
  2   shaping     change of Gymnasium's potential
                  -100*dist - 100*speed - 100*|angle| + 10 per leg in contact
  3   fuel        -(0.3 * main throttle + 0.03 * side throttle)
====  ==========  ==========================================================================

Weights (1, 0, 1, 1) give Gymnasium's scalar reward at every step, which
``info["gymnasium_reward"]`` also carries. On the step that ends an episode (a crash, leaving the
screen, at rest) Gymnasium replaces its whole reward by +-100, so shaping and fuel are 0 there.
MO-Gymnasium's lander keeps that step's shaping and fuel; ``terminal_shaping_and_fuel=True``
follows its convention.

``reward_layout="mo-gymnasium"`` gives MO-Gymnasium's ``mo-lunar-lander-v3`` reward instead, in
its order and scale: (landing, shaping, main_fuel, side_fuel), the fuel terms the engines'
throttles (-1 for a full burn of one step), shaping and fuel kept on the terminal step as it
keeps them (``mo_gymnasium/envs/lunar_lander/lunar_lander.py``, ``step``). Its fronts then
compare with those published on that env.

An env can be pickled or deep-copied at any step; the copy continues on a bit-identical
trajectory (see ``MOLunarLander.__getstate__``).

Integration order. Box2D updates velocities (forces, gravity, joints, contacts) and then moves
the bodies; pymunk moves the bodies first and then updates velocities. Over a run of steps the
two sequences are the same, shifted by half a step: after a pymunk step the velocities equal
Box2D's, and the positions equal Box2D's one step earlier. So engine impulses are applied as
forces for one step (they then act in the velocity update, as in Box2D), and the observation
reports the pose that pymunk's next position update produces, which is Box2D's pose. Joints,
contacts and the initial push then act in Box2D's order. One difference remains: Box2D's
continuous collision reports a new contact (a crash, a leg touching down) within the step in
which it happens, pymunk one step later.

Observation index 6 is the leg on the +x side (the right leg) and index 7 the left leg, the order
of Gymnasium's ``legs`` list. Two deliberate differences from Gymnasium: an observation beyond
the observation space (reachable only once the lander is lost, e.g. spinning past 2 pi) is
clipped into it, and so is the state the shaping reward is computed from, which keeps every
reward inside ``reward_space``; and a continuous action outside ``[-1, 1]`` (or NaN) raises
``InvalidActionError`` where Gymnasium silently clips it.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from pymunk._chipmunk_cffi import ffi as _ffi
from pymunk._chipmunk_cffi import lib as _cp

from morl.envs import constants as C
from morl.envs.terrain import Terrain, generate_terrain

OBJECTIVES: tuple[str, ...] = ("landing", "leg_first", "shaping", "fuel")
# MO-Gymnasium's mo-lunar-lander-v3 reward: result, shaping, main engine cost, side engine cost.
MO_GYMNASIUM_OBJECTIVES: tuple[str, ...] = ("landing", "shaping", "main_fuel", "side_fuel")
REWARD_LAYOUTS = ("morl", "mo-gymnasium")

# Box2D runs 180 velocity iterations per step; pymunk's default of 10 leaves the leg hinges soft
# enough that the body sags onto the ground, and the lander never comes to rest. This count keeps
# hinges and contacts stiff while the lander is near the ground.
SOLVER_ITERATIONS = 40
# In free flight the legs hang at their stops and no contact needs solving; fewer iterations
# give the same motion there (see benchmarks/lander_fidelity.py) at a lower cost.
FLIGHT_SOLVER_ITERATIONS = 10
# Clearance (m) below which the full count is used: the lander's lowest point lies at most
# _LANDER_REACH below its origin, plus a margin for a step of fast descent.
_LANDER_REACH = 1.2
_NEAR_GROUND_MARGIN = 0.5
# Fraction of a joint's or contact's position error left after one second. Box2D corrects
# position errors with dedicated position iterations every step; these biases make pymunk
# correct a comparable share per step.
JOINT_ERROR_BIAS = 1e-6
CONTACT_ERROR_BIAS = 1e-6

# Box2D accumulates a body's sleep time in float32 steps of DT; this is the number of resting
# steps after which it reaches TIME_TO_SLEEP and Gymnasium's episode ends.
_REST_STEPS = 0
_rest_time = np.float32(0.0)
while _rest_time < np.float32(C.TIME_TO_SLEEP):
    _rest_time = np.float32(_rest_time + np.float32(C.DT))
    _REST_STEPS += 1
REST_STEPS = _REST_STEPS
del _rest_time, _REST_STEPS

_DT = C.DT
_MAIN_REACH = C.MAIN_ENGINE_Y_LOCATION / C.SCALE
_SIDE_AWAY = C.SIDE_ENGINE_AWAY / C.SCALE
_SIDE_X_OFFSET = C.SIDE_ENGINE_X_OFFSET / C.SCALE
_SIDE_HEIGHT = C.SIDE_ENGINE_HEIGHT / C.SCALE
_MAIN_FORCE = C.MAIN_ENGINE_POWER / C.DT  # per unit throttle and metre of nozzle offset
_SIDE_FORCE = C.SIDE_ENGINE_POWER / C.DT
_OBS_X_SCALE, _OBS_Y_SCALE = C.OBS_X_SCALE, C.OBS_Y_SCALE
_OBS_VX_SCALE, _OBS_VY_SCALE, _OBS_W_SCALE = C.OBS_VX_SCALE, C.OBS_VY_SCALE, C.OBS_W_SCALE
_LINEAR_SLEEP_SQ = C.LINEAR_SLEEP_TOLERANCE**2
_ANGULAR_SLEEP_SQ = C.ANGULAR_SLEEP_TOLERANCE**2
_GRAVITY_MIN, _GRAVITY_MAX = -12.0, 0.0
_DISPERSION_BLOCK = 256  # engine dispersion draws made at once (two per step)
# (main throttle, side throttle, side direction) of the discrete actions.
_DISCRETE_THROTTLES = ((0.0, 0.0, 0), (0.0, 1.0, -1), (1.0, 0.0, 0), (0.0, 1.0, 1))

# Collision types and categories: the lander and its legs collide with the ground only. The
# ground keeps pymunk's default type and filter (category bits all set), which saves two
# attribute writes per terrain segment at every reset.
_GROUND, _BODY, _LEG_RIGHT, _LEG_LEFT = 0, 2, 3, 4
_LANDER_FILTER = pymunk.ShapeFilter(categories=0b010, mask=0b001)

# Gymnasium's observation bounds: position, velocity, angle, angular velocity, leg contacts.
_POSITION_LIMIT, _VELOCITY_LIMIT, _ANGLE_LIMIT = 2.5, 10.0, float(np.float32(2 * math.pi))
_OBS_HIGH = np.array(
    [_POSITION_LIMIT] * 2 + [_VELOCITY_LIMIT] * 2 + [_ANGLE_LIMIT, _VELOCITY_LIMIT, 1.0, 1.0],
    dtype=np.float32,
)
_OBS_LOW = np.concatenate([-_OBS_HIGH[:6], np.zeros(2, dtype=np.float32)])
# With ``observe_rest`` a ninth component, the share of the rest time served, in [0, 1].
_REST_OBS_LOW = np.append(_OBS_LOW, np.float32(0.0))
_REST_OBS_HIGH = np.append(_OBS_HIGH, np.float32(1.0))
# Clip limits for the six continuous components, as Python floats for the hot path.
_CLIP = tuple((float(lo), float(hi)) for lo, hi in zip(_OBS_LOW[:6], _OBS_HIGH[:6], strict=True))


def _potential_bounds() -> tuple[float, float]:
    """Lowest and highest value of the shaping potential over the (clipped) observation box."""
    lowest = (
        -100.0 * math.hypot(_CLIP[0][1], _CLIP[1][1])
        - 100.0 * math.hypot(_CLIP[2][1], _CLIP[3][1])
        - 100.0 * _CLIP[4][1]
    )
    return lowest, 20.0


_POTENTIAL_LOW, _POTENTIAL_HIGH = _potential_bounds()
SHAPING_BOUND = float(math.ceil(_POTENTIAL_HIGH - _POTENTIAL_LOW))
FUEL_BOUND = 0.3 + 0.03  # both engines at full throttle (continuous actions)


def _mass_properties(make_shape: Any, density: float) -> tuple[float, float, tuple[float, float]]:
    """Mass, moment about the centre of mass, and centre of mass of a sharp-cornered shape.

    Box2D's skin radius adds nothing to a body's mass, so mass comes from the bare polygon.
    """
    body = pymunk.Body()
    shape = make_shape(body)
    shape.density = density
    space = pymunk.Space()
    space.add(body, shape)  # pymunk accumulates a body's mass while its shapes are in a space
    return body.mass, body.moment, tuple(body.center_of_gravity)


_LANDER_VERTICES = tuple((x / C.SCALE, y / C.SCALE) for x, y in C.LANDER_POLY)
_LEG_SIZE = (2 * C.LEG_W / C.SCALE, 2 * C.LEG_H / C.SCALE)
LANDER_MASS, _LANDER_BOX2D_MOMENT, LANDER_COG = _mass_properties(
    lambda body: pymunk.Poly(body, _LANDER_VERTICES), C.LANDER_DENSITY
)
LEG_MASS, _LEG_BOX2D_MOMENT, _ = _mass_properties(
    lambda body: pymunk.Poly.create_box(body, _LEG_SIZE), C.LEG_DENSITY
)
# A leg is 70 times lighter than the body it carries, and pymunk's iterative solver converges
# slowly through such a light link between a heavy body and the ground: the lander keeps
# bouncing on its legs and never comes to rest. Raising the legs' own moment of inertia fixes
# the conditioning; the body's moment is lowered by the same amount, so the rigid lander (legs
# at their stops, as in flight) keeps Box2D's total moment of inertia.
LEG_MOMENT_FACTOR = 30.0
LEG_MOMENT = _LEG_BOX2D_MOMENT * LEG_MOMENT_FACTOR
LANDER_MOMENT = _LANDER_BOX2D_MOMENT - 2.0 * (LEG_MOMENT - _LEG_BOX2D_MOMENT)
assert 0.0 < LANDER_MASS < math.inf and 0.0 < LANDER_MOMENT and 0.0 < LEG_MASS and 0.0 < LEG_MOMENT


# The start pose: the body's origin at the top centre of the viewport, the legs on the stops
# the motors hold them at in flight. Per side (-1: the right leg, +1: the left leg), Gymnasium's
# mirrored hinge limits, the hinge point in the leg's frame, and the motor rate (pymunk's motor
# drives w_leg - w_body to -rate; Box2D's drives it to +speed).
_START_X, _START_Y = C.VIEWPORT_W_M / 2.0, C.VIEWPORT_H_M
_LEG_LIMITS = {
    -1: C.LEG_LIMITS_RIGHT,
    +1: (-C.LEG_LIMITS_RIGHT[1], -C.LEG_LIMITS_RIGHT[0]),
}
_LEG_ANCHORS = {side: (side * C.LEG_AWAY / C.SCALE, C.LEG_DOWN / C.SCALE) for side in (-1, +1)}
_LEG_MOTOR_RATES = {side: side * C.LEG_MOTOR_SPEED * -1.0 for side in (-1, +1)}


def _leg_start(side: int) -> tuple[float, float, float]:
    """(x, y, angle) of a leg at the start: on its flight stop, hinged to the body's origin."""
    low, high = _LEG_LIMITS[side]
    angle = low if side == -1 else high
    position = pymunk.Vec2d(_START_X, _START_Y) - pymunk.Vec2d(*_LEG_ANCHORS[side]).rotated(angle)
    return position.x, position.y, angle


_LEG_START = {side: _leg_start(side) for side in (-1, +1)}
_TERRAIN_FRICTION = math.sqrt(C.TERRAIN_FRICTION)
_NEAR_GROUND_CLEARANCE = _LANDER_REACH + _NEAR_GROUND_MARGIN
# Bound once for the per-step hot path (a global name is cheaper than an attribute lookup).
_COG_Y = LANDER_COG[1]  # the centre of mass lies on the body's axis
_LAST_SEGMENT = C.CHUNKS - 2
_PI = math.pi
_sin, _cos, _sqrt, _tanh = math.sin, math.cos, math.sqrt, math.tanh
_array, _FLOAT32 = np.array, np.float32


class InvalidActionError(gym.error.InvalidAction, ValueError):
    """An action that lies outside the lander's action space."""


class _World:
    """The env's pymunk space: terrain, lander body, two legs, and their contact counters.

    It is built once per env and put back, at every reset, into the state a freshly built space
    has (see ``reset``): building a new space costs several times more than the reset, and most
    random episodes last fewer than 100 steps.
    """

    def __init__(self) -> None:
        space = pymunk.Space()
        space.collision_slop = C.LINEAR_SLOP
        space.collision_bias = CONTACT_ERROR_BIAS
        self.space = space

        ground = space.static_body
        # The floor never changes. It is the first shape added (hash id 0) and stays in the space.
        floor = pymunk.Segment(ground, (0.0, 0.0), (C.VIEWPORT_W_M, 0.0), C.SKIN_RADIUS)
        floor.friction = math.sqrt(C.FLOOR_FRICTION)
        space.add(floor)
        # One segment per terrain chunk; reset() re-initialises them with the new surface.
        self.segments = [
            pymunk.Segment(ground, (float(i), 0.0), (float(i + 1), 0.0), C.SKIN_RADIUS)
            for i in range(C.CHUNKS - 1)
        ]
        space.add(*self.segments)

        lander = pymunk.Body(LANDER_MASS, LANDER_MOMENT)
        lander.center_of_gravity = LANDER_COG
        hull = pymunk.Poly(lander, _LANDER_VERTICES, radius=C.SKIN_RADIUS)
        hull.friction = math.sqrt(C.LANDER_FRICTION)
        hull.collision_type = _BODY
        hull.filter = _LANDER_FILTER
        self.lander = lander
        # legs[0] is the +x (right) leg, legs[1] the -x (left) leg, as in Gymnasium.
        self.legs: list[pymunk.Body] = []
        feet: list[pymunk.Shape] = []
        self.joints: list[pymunk.Constraint] = []
        for side, collision_type in ((-1, _LEG_RIGHT), (+1, _LEG_LEFT)):
            low, high = _LEG_LIMITS[side]
            leg = pymunk.Body(LEG_MASS, LEG_MOMENT)
            foot = pymunk.Poly.create_box(leg, _LEG_SIZE, radius=C.SKIN_RADIUS)
            foot.friction = math.sqrt(C.LEG_FRICTION)
            foot.collision_type = collision_type
            foot.filter = _LANDER_FILTER
            # The hinge joins the body's centre to the point (+-20, 18) px of the leg.
            hinge = pymunk.PivotJoint(lander, leg, (0.0, 0.0), _LEG_ANCHORS[side])
            limit = pymunk.RotaryLimitJoint(lander, leg, low, high)
            motor = pymunk.SimpleMotor(lander, leg, _LEG_MOTOR_RATES[side])
            self.legs.append(leg)
            feet.append(foot)
            self.joints.extend((hinge, limit, motor))
        # Bodies first, then shapes and joints in the order reset() re-adds them.
        space.add(lander, *self.legs, hull, *feet, *self.joints)

        # Contacts are counted per leg: a leg can touch two terrain segments at once.
        self.leg_contacts = [0, 0]
        self.crashed = False
        space.on_collision(_BODY, _GROUND, begin=self._on_crash)
        for index, collision_type in enumerate((_LEG_RIGHT, _LEG_LEFT)):
            space.on_collision(
                collision_type,
                _GROUND,
                begin=self._on_leg_begin,
                separate=self._on_leg_separate,
                data=index,
            )

        # Raw chipmunk handles: the hot paths bypass pymunk's properties, which build objects.
        self.space_ptr = space._space
        self.lander_ptr = lander._body
        self.leg_ptrs = (self.legs[0]._body, self.legs[1]._body)
        self._ground_ptr = ground._body
        self._segment_ptrs = [
            (_ffi.cast("cpSegmentShape *", segment._shape), segment._shape, segment._h)
            for segment in self.segments
        ]
        # The lander's shapes in the order a fresh world adds them: hull, right foot, left foot.
        self._lander_shape_ptrs = (hull._shape, feet[0]._shape, feet[1]._shape)
        self._joint_ptrs = [joint._constraint for joint in self.joints]
        self.iterations = SOLVER_ITERATIONS
        self.chunk_width = 1.0
        self.near_ground_y: list[float] = []
        self.obs_y_offset = 0.0

    def reset(self, terrain: Terrain, gravity: float) -> None:
        """Lay out ``terrain`` and put the lander at its start, as in a freshly built space.

        Chipmunk keeps state from step to step that would carry one episode into the next:
        cached contacts (arbiters) with their warm-start impulses, the joints' accumulated
        impulses, the bodies' bias velocities, and the spatial indexes, whose structure and hash
        ids fix the order in which contacts are solved. So every shape is taken out of the
        space and put back in a fresh world's order with a fresh world's hash ids, the joints
        are re-initialised, and the bodies are cleared and posed; the next episode is then
        bit-identical to one in a new space. (A new space's first step scales cached impulses
        by 0, a reused one's by 1; with every cached impulse zero, that changes nothing.)
        pymunk's own records are untouched: the same objects are in the space before and after.
        """
        cp = _cp
        space = self.space_ptr
        # Removing a shape drops its arbiters (leg contacts may call the separate callback).
        for shape in self._lander_shape_ptrs:
            cp.cpSpaceRemoveShape(space, shape)
        for joint in self._joint_ptrs:
            cp.cpSpaceRemoveConstraint(space, joint)
        for _, shape, _ in self._segment_ptrs:
            cp.cpSpaceRemoveShape(space, shape)

        # A fresh world adds the floor (hash id 0), the terrain, then the lander's shapes.
        cp.cpSpaceSetShapeIDCounter(space, 1)
        ground = self._ground_ptr
        friction = _TERRAIN_FRICTION
        radius = C.SKIN_RADIUS
        xs, ys = terrain.x.tolist(), terrain.y.tolist()
        for i, (segment, shape, handle) in enumerate(self._segment_ptrs):
            # Re-initialised rather than moved: cpSegmentShapeSetEndpoints flips the normal
            # relative to a new segment's, which would change the contacts' order.
            cp.cpSegmentShapeInit(segment, ground, (xs[i], ys[i]), (xs[i + 1], ys[i + 1]), radius)
            cp.cpShapeSetUserData(shape, handle)
            cp.cpShapeSetFriction(shape, friction)
            cp.cpSpaceAddShape(space, shape)

        for body, x, y, angle in (
            (self.lander_ptr, _START_X, _START_Y, 0.0),
            (self.leg_ptrs[0], *_LEG_START[-1]),
            (self.leg_ptrs[1], *_LEG_START[+1]),
        ):
            cp.cpBodyUpdatePosition(body, 0.0)  # clears the solver's bias velocities
            cp.cpBodySetAngle(body, angle)  # the angle first: the position depends on it
            cp.cpBodySetPosition(body, (x, y))
            cp.cpBodySetVelocity(body, (0.0, 0.0))
            cp.cpBodySetAngularVelocity(body, 0.0)
            cp.cpBodySetForce(body, (0.0, 0.0))
            cp.cpBodySetTorque(body, 0.0)

        lander = self.lander_ptr
        hull, right_foot, left_foot = self._lander_shape_ptrs
        cp.cpSpaceAddShape(space, hull)
        for foot, leg, side, joints in (
            (right_foot, self.leg_ptrs[0], -1, self._joint_ptrs[:3]),
            (left_foot, self.leg_ptrs[1], +1, self._joint_ptrs[3:]),
        ):
            cp.cpSpaceAddShape(space, foot)
            hinge, limit, motor = joints
            # Re-initialised joints start with zero accumulated impulse, as new ones do.
            low, high = _LEG_LIMITS[side]
            cp.cpPivotJointInit(
                _ffi.cast("cpPivotJoint *", hinge), lander, leg, (0.0, 0.0), _LEG_ANCHORS[side]
            )
            cp.cpConstraintSetErrorBias(hinge, JOINT_ERROR_BIAS)
            cp.cpRotaryLimitJointInit(
                _ffi.cast("cpRotaryLimitJoint *", limit), lander, leg, low, high
            )
            cp.cpConstraintSetErrorBias(limit, JOINT_ERROR_BIAS)
            cp.cpSimpleMotorInit(
                _ffi.cast("cpSimpleMotor *", motor), lander, leg, _LEG_MOTOR_RATES[side]
            )
            cp.cpConstraintSetMaxForce(motor, C.LEG_SPRING_TORQUE)
            for joint in joints:
                cp.cpSpaceAddConstraint(space, joint)

        cp.cpSpaceSetGravity(space, (0.0, gravity))
        cp.cpSpaceSetIterations(space, SOLVER_ITERATIONS)
        self.iterations = SOLVER_ITERATIONS
        self.leg_contacts[0] = self.leg_contacts[1] = 0
        self.crashed = False

        # Per terrain segment, the height of the lander's origin below which part of it may
        # reach the ground while it is over that segment (the lander spans less than a chunk
        # either side, so the neighbouring segments suffice).
        self.chunk_width = xs[1] - xs[0]
        self.near_ground_y = [
            max(ys[i - 1 if i else 0 : i + 3]) + _NEAR_GROUND_CLEARANCE for i in range(len(ys) - 1)
        ]
        self.obs_y_offset = terrain.pad_y + C.LEG_DOWN / C.SCALE

    def place(
        self, x: float, y: float, angle: float, vx: float, vy: float, angular_velocity: float
    ) -> None:
        """Move the lander, legs and all as one rigid piece (see ``MOLunarLander.place_lander``)."""
        lander = self.lander
        origin, turn = lander.position, angle - lander.angle
        target = pymunk.Vec2d(x, y)
        velocity = pymunk.Vec2d(vx, vy)
        for body in (lander, *self.legs):
            body.position = target + (body.position - origin).rotated(turn)
            body.angle = body.angle + turn
            # Velocities are rigid-body velocities about the lander's centre of mass.
            com = lander.local_to_world(LANDER_COG)
            offset = body.local_to_world(body.center_of_gravity) - com
            body.velocity = velocity + offset.perpendicular() * angular_velocity
            body.angular_velocity = angular_velocity
            self.space.reindex_shapes_for_body(body)

    def replay(self, log: list[tuple[float, ...]]) -> None:
        """Repeat an episode's operations on the space since its reset: steps, given as
        (force x, force y, torque, solver iterations), and placements, as ``place``'s six
        arguments. Chipmunk is deterministic, so the space ends bit-identical to the one that
        produced ``log``: contacts, warm-start impulses and spatial indexes included."""
        cp = _cp
        space, lander = self.space_ptr, self.lander_ptr
        for entry in log:
            if len(entry) != 4:
                self.place(*entry)
                continue
            force_x, force_y, torque, iterations = entry
            if force_x or force_y:
                cp.cpBodySetForce(lander, (force_x, force_y))
            if torque:
                cp.cpBodySetTorque(lander, torque)
            if iterations != self.iterations:
                cp.cpSpaceSetIterations(space, iterations)
                self.iterations = iterations
            cp.cpSpaceStep(space, _DT)

    def body_states(self) -> tuple[tuple[float, ...], ...]:
        """Position, angle and velocities of the three bodies; the contact counters, the crash
        flag and the solver's iteration count."""
        states = []
        for body in (self.lander_ptr, *self.leg_ptrs):
            position = _cp.cpBodyGetPosition(body)
            velocity = _cp.cpBodyGetVelocity(body)
            states.append(
                (
                    position.x,
                    position.y,
                    _cp.cpBodyGetAngle(body),
                    velocity.x,
                    velocity.y,
                    _cp.cpBodyGetAngularVelocity(body),
                )
            )
        states.append((*self.leg_contacts, self.crashed, self.iterations))
        return tuple(states)

    def _on_crash(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self.crashed = True

    def _on_leg_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: int) -> None:
        self.leg_contacts[data] += 1

    def _on_leg_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: int) -> None:
        self.leg_contacts[data] -= 1


class MOLunarLander(gym.Env):
    """Gymnasium's LunarLander-v3 on pymunk, with a 4-objective reward vector.

    Args:
        render_mode: ``None``, ``"rgb_array"`` (600 x 400 x 3 uint8 frames) or ``"human"``.
        continuous: ``Box(-1, 1, (2,))`` actions (main, lateral) instead of ``Discrete(4)``.
        gravity: in m/s^2, strictly between -12 and 0.
        enable_wind: apply Gymnasium's wind and turbulence while no leg touches the ground.
        wind_power: largest wind force (recommended 0 to 20).
        turbulence_power: largest turbulence torque (recommended 0 to 2).
        terminal_shaping_and_fuel: keep the shaping and fuel of the step that ends an episode
            in the reward vector, as MO-Gymnasium's lander does. By default they are 0 on that
            step, where Gymnasium's reward is exactly +-100, so that weights (1, 0, 1, 1) give
            Gymnasium's reward at every step.
        reward_layout: ``"morl"`` (the four objectives above) or ``"mo-gymnasium"``
            (MO-Gymnasium's lander reward, see the module docstring; it implies
            ``terminal_shaping_and_fuel``).
        observe_rest: append a ninth observation, the share of the rest time served so far
            (consecutive resting steps / REST_STEPS, in [0, 1]). The episode ends at rest after
            REST_STEPS quiet steps in a row, a count that Gymnasium's eight observations do not
            show; with this option the landing reward is a function of the observed state.
            Off by default: the observation is then Gymnasium's.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": C.FPS}
    objectives: tuple[str, ...] = OBJECTIVES
    reward_dim: int = len(OBJECTIVES)

    def episode_return_bounds(self, max_steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of an episode's return vector when episodes last at most ``max_steps``
        steps, for normalising returns: landing and leg-first pay at most once (+-100, +-1);
        the shaping rewards sum to the difference of two potentials, each in the potential's
        range over the clipped observation box (+-SHAPING_BOUND); fuel costs at most
        FUEL_BOUND a step (MO-Gymnasium's layout: each engine's cost at most 1 a step). The
        first two are attained; the last two are safe, not tight.
        """
        if self._mo_gymnasium_reward:
            steps = float(max_steps)
            return np.array([-100.0, -SHAPING_BOUND, -steps, -steps]), np.array(
                [100.0, SHAPING_BOUND, 0.0, 0.0]
            )
        low = np.array([-100.0, -1.0, -SHAPING_BOUND, -round(FUEL_BOUND * max_steps, 9)])
        high = np.array([100.0, 1.0, SHAPING_BOUND, 0.0])
        return low, high

    def __init__(
        self,
        render_mode: str | None = None,
        continuous: bool = False,
        gravity: float = C.GRAVITY,
        enable_wind: bool = False,
        wind_power: float = 15.0,
        turbulence_power: float = 1.5,
        terminal_shaping_and_fuel: bool = False,
        observe_rest: bool = False,
        reward_layout: str = "morl",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} is not supported; "
                f"allowed: None, {', '.join(map(repr, self.metadata['render_modes']))}"
            )
        for name, value in (
            ("gravity", gravity),
            ("wind_power", wind_power),
            ("turbulence_power", turbulence_power),
        ):
            # A string from a command line would otherwise fail deep inside a comparison.
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise ValueError(
                    f"{name}={value!r} is not a number (allowed: a finite number; gravity "
                    f"strictly between {_GRAVITY_MIN} and {_GRAVITY_MAX} m/s^2)"
                )
            if not np.isfinite(value):
                raise ValueError(f"{name}={value!r} is not allowed (allowed: a finite number)")
        if reward_layout not in REWARD_LAYOUTS:
            raise ValueError(
                f"reward_layout={reward_layout!r} is not a layout (allowed: "
                f"{', '.join(map(repr, REWARD_LAYOUTS))})"
            )
        if not _GRAVITY_MIN < gravity < _GRAVITY_MAX:
            raise ValueError(
                f"gravity={gravity!r} is out of range; it must lie strictly between "
                f"{_GRAVITY_MIN} and {_GRAVITY_MAX} m/s^2"
            )
        if not 0.0 <= wind_power <= 20.0:
            gym.logger.warn(f"wind_power={wind_power!r}: the recommended range is 0 to 20")
        if not 0.0 <= turbulence_power <= 2.0:
            gym.logger.warn(
                f"turbulence_power={turbulence_power!r}: the recommended range is 0 to 2"
            )
        self.render_mode = render_mode
        self.continuous = bool(continuous)
        self.gravity = float(gravity)
        self.enable_wind = bool(enable_wind)
        self.wind_power = float(wind_power)
        self.turbulence_power = float(turbulence_power)
        self.reward_layout = reward_layout
        self._mo_gymnasium_reward = reward_layout == "mo-gymnasium"
        # MO-Gymnasium keeps the terminal step's shaping and fuel.
        self.terminal_shaping_and_fuel = (
            bool(terminal_shaping_and_fuel) or self._mo_gymnasium_reward
        )
        self.observe_rest = bool(observe_rest)

        if self.observe_rest:
            self.observation_space = spaces.Box(_REST_OBS_LOW, _REST_OBS_HIGH, dtype=np.float32)
        else:
            self.observation_space = spaces.Box(_OBS_LOW, _OBS_HIGH, dtype=np.float32)
        if self.continuous:
            # (main, lateral): main < 0 is off, 0..1 maps to 50%..100% throttle; lateral in
            # (-0.5, 0.5) is off, beyond it the left (< -0.5) or right (> 0.5) engine fires at
            # 50%..100%.
            self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        else:
            # 0 noop, 1 left engine, 2 main engine, 3 right engine.
            self.action_space = spaces.Discrete(4)
        if self._mo_gymnasium_reward:
            self.objectives = MO_GYMNASIUM_OBJECTIVES
            low, high = [-100.0, -SHAPING_BOUND, -1.0, -1.0], [100.0, SHAPING_BOUND, 0.0, 0.0]
        else:
            low, high = (
                [-100.0, -1.0, -SHAPING_BOUND, -FUEL_BOUND],
                [100.0, 1.0, SHAPING_BOUND, 0.0],
            )
        self.reward_space = spaces.Box(
            low=np.array(low, dtype=np.float32),
            high=np.array(high, dtype=np.float32),
            dtype=np.float32,
        )

        self._world: _World | None = None
        self.terrain: Terrain | None = None
        self._renderer: Any = None
        self._dispersion: list[float] = []
        self._dispersion_index = _DISPERSION_BLOCK
        self._physics_log: list[tuple[float, ...]] = []
        if render_mode is not None:
            from morl.envs.rendering import LanderRenderer

            self._renderer = LanderRenderer()

    # ------------------------------------------------------------------ episode
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode over fresh terrain with a random push; return (obs, info)."""
        super().reset(seed=seed)
        rng = self.np_random
        # The draws follow Gymnasium's order: terrain, push, wind phases, then engine dispersion.
        self.terrain = generate_terrain(rng)
        if self._world is None:
            self._world = _World()
        self._world.reset(self.terrain, self.gravity)
        push = (
            rng.uniform(-C.INITIAL_RANDOM, C.INITIAL_RANDOM),
            rng.uniform(-C.INITIAL_RANDOM, C.INITIAL_RANDOM),
        )
        self._wind_index = self._torque_index = 0
        if self.enable_wind:
            self._wind_index = int(rng.integers(-9999, 9999))
            self._torque_index = int(rng.integers(-9999, 9999))
        self._dispersion = []
        self._dispersion_index = _DISPERSION_BLOCK  # drawn at the first step
        self._physics_log = []

        lander_ptr = self._world.lander_ptr
        position = _cp.cpBodyGetPosition(lander_ptr)
        self._x, self._y, self._angle = position.x, position.y, 0.0
        self._tip = (0.0, 1.0)  # (sin, cos) of the angle
        self._vy = 0.0
        self._prev_potential: float | None = None
        self._leg_first_given = False
        self._first_leg = ""
        self._rest_steps = 0
        self._contact = (False, False)
        if self._renderer is not None:
            self._renderer.reset()
        # Like Gymnasium, the first observation is that of one no-op step, during which the push
        # acts as a force at the centre of mass, added to the wind's.
        observation, _, _, _, info = self._advance(self._world, 0.0, 0.0, 0, *push)
        if self.render_mode == "human":
            self.render()
        return observation, info

    def step(self, action: Any) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:
        """Fire the engines the action asks for, advance 1/50 s, return the 5-tuple."""
        world = self._world
        if world is None:
            raise gym.error.ResetNeeded(
                "MOLunarLander.step() was called before reset(); call env.reset() first"
            )
        if type(action) is int and 0 <= action < 4 and not self.continuous:
            main, side, direction = _DISCRETE_THROTTLES[action]  # the common case, inlined
        else:
            main, side, direction = self._throttles(action)
        result = self._advance(world, main, side, direction)
        if self.render_mode == "human":
            self.render()
        return result

    def _throttles(self, action: Any) -> tuple[float, float, int]:
        """Validate an action and turn it into (main throttle, side throttle, side direction)."""
        if self.continuous:
            try:
                values = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                values = None
            if values is None or values.shape != (2,):
                raise InvalidActionError(
                    f"action {action!r} is not in the action space {self.action_space}: "
                    "expected 2 floats (main, lateral) in [-1, 1]"
                )
            main_cmd, lateral = float(values[0]), float(values[1])
            if not (-1.0 <= main_cmd <= 1.0 and -1.0 <= lateral <= 1.0):
                reason = "contains NaN" if math.isnan(main_cmd + lateral) else "is outside [-1, 1]"
                raise InvalidActionError(
                    f"action {action!r} {reason}; it must lie in the action space "
                    f"{self.action_space}"
                )
            main = (main_cmd + 1.0) * 0.5 if main_cmd > 0.0 else 0.0
            if lateral > 0.5:
                return main, lateral, 1
            if lateral < -0.5:
                return main, -lateral, -1
            return main, 0.0, 0
        if type(action) is int and 0 <= action < 4:
            return _DISCRETE_THROTTLES[action]
        if type(action) is not int:
            if isinstance(action, np.integer) or (
                isinstance(action, np.ndarray)
                and action.ndim == 0
                and np.issubdtype(action.dtype, np.integer)
            ):
                action = int(action)
            else:
                raise InvalidActionError(
                    f"action {action!r} ({type(action).__name__}) is not in the action space "
                    f"{self.action_space}: expected an integer 0 (noop), 1 (left engine), "
                    "2 (main engine) or 3 (right engine)"
                )
        if action == 0:
            return 0.0, 0.0, 0
        if action == 2:
            return 1.0, 0.0, 0
        if action == 1 or action == 3:
            return 0.0, 1.0, action - 2
        raise InvalidActionError(
            f"action {action!r} is not in the action space {self.action_space}: "
            "expected 0 (noop), 1 (left engine), 2 (main engine) or 3 (right engine)"
        )

    def _refill_dispersion(self) -> list[float]:
        """Draw the next block of engine dispersions, already divided by SCALE.

        Gymnasium draws two uniforms in [-1, 1) every step; block draws consume the generator
        exactly as those scalar draws would, and give the same values.
        """
        block = self.np_random.uniform(-1.0, 1.0, size=_DISPERSION_BLOCK) / C.SCALE
        self._dispersion = block.tolist()
        self._dispersion_index = 0
        return self._dispersion

    def _applied_force(
        self, main: float, side: float, direction: int, push_x: float, push_y: float
    ) -> tuple[float, float, float]:
        """The force and torque on the lander for this step (a helper of ``_advance``)."""
        # The initial push (reset's step only), engines, wind and turbulence add up to one force
        # and torque on the lander for this step, as Box2D accumulates ApplyForce calls (an
        # impulse J is a force J / dt); see the module notes on the integration order.
        force_x, force_y, torque = push_x, push_y, 0.0
        if self.enable_wind and not (self._contact[0] or self._contact[1]):
            wind = _tanh(_sin(0.02 * self._wind_index) + _sin(_PI * 0.01 * self._wind_index))
            turbulence = _tanh(
                _sin(0.02 * self._torque_index) + _sin(_PI * 0.01 * self._torque_index)
            )
            self._wind_index += 1
            self._torque_index += 1
            force_x += wind * self.wind_power
            torque += turbulence * self.turbulence_power

        # Gymnasium draws two dispersion values every step, whether an engine fires or not.
        dispersion, index = self._dispersion, self._dispersion_index
        if index >= _DISPERSION_BLOCK:
            dispersion, index = self._refill_dispersion(), 0
        self._dispersion_index = index + 2
        if main > 0.0 or side > 0.0:
            d0, d1 = dispersion[index], dispersion[index + 1]
            tip_x, tip_y = self._tip
            side_x, side_y = -tip_y, tip_x
            # The centre of mass, relative to the body's origin, for the engines' lever arms.
            com_x = -tip_x * _COG_Y
            com_y = tip_y * _COG_Y
            if main > 0.0:
                reach = _MAIN_REACH + 2.0 * d0
                ox = tip_x * reach + side_x * d1
                oy = -tip_y * reach - side_y * d1
                power = _MAIN_FORCE * main
                fx, fy = -ox * power, -oy * power
                force_x += fx
                force_y += fy
                torque += (ox - com_x) * fy - (oy - com_y) * fx
                if self._renderer is not None:
                    self._renderer.emit(
                        self._x + ox, self._y + oy, -fx * _DT, -fy * _DT, main, main=True
                    )
            if side > 0.0:
                reach = 3.0 * d1 + direction * _SIDE_AWAY
                ox = tip_x * d0 + side_x * reach
                oy = -tip_y * d0 - side_y * reach
                arm_x = ox - tip_x * _SIDE_X_OFFSET
                arm_y = oy + tip_y * _SIDE_HEIGHT
                power = _SIDE_FORCE * side
                fx, fy = -ox * power, -oy * power
                force_x += fx
                force_y += fy
                torque += (arm_x - com_x) * fy - (arm_y - com_y) * fx
                if self._renderer is not None:
                    self._renderer.emit(
                        self._x + arm_x, self._y + arm_y, -fx * _DT, -fy * _DT, side, main=False
                    )
        return force_x, force_y, torque

    def _advance(
        self,
        world: _World,
        main: float,
        side: float,
        direction: int,
        push_x: float = 0.0,
        push_y: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:
        # The per-step hot path: chipmunk's functions are called directly, module constants
        # and math functions are bound to globals, and no pymunk object is created. The force
        # and the legs' rest test are functions of their own; the pose, observation and rewards
        # stay here, sharing their locals (benchmarks/RESULTS.md, "_advance split").
        cp = _cp
        lander_ptr = world.lander_ptr

        force_x, force_y, torque = self._applied_force(main, side, direction, push_x, push_y)
        if force_x or force_y:
            cp.cpBodySetForce(lander_ptr, (force_x, force_y))
        if torque:
            cp.cpBodySetTorque(lander_ptr, torque)

        # Full solver iterations near the ground (or on it), fewer in free flight.
        segment = int(self._x / world.chunk_width)
        if segment < 0:
            segment = 0
        elif segment > _LAST_SEGMENT:
            segment = _LAST_SEGMENT
        if self._y + self._vy * _DT <= world.near_ground_y[segment]:
            iterations = SOLVER_ITERATIONS
        else:
            iterations = FLIGHT_SOLVER_ITERATIONS
        if iterations != world.iterations:
            cp.cpSpaceSetIterations(world.space_ptr, iterations)
            world.iterations = iterations

        # pymunk's Space.step wrapper costs as much as the simulation itself. It validates new
        # bodies' masses (ours are fixed constants) and guards against collision callbacks that
        # change the space (ours never do), so the simulation is stepped directly.
        cp.cpSpaceStep(world.space_ptr, _DT)
        # What a snapshot needs to rebuild this space (see __getstate__).
        self._physics_log.append((force_x, force_y, torque, iterations))

        # Box2D's pose: where pymunk's next position update puts the body (see _update_pose).
        position = cp.cpBodyGetPosition(lander_ptr)
        velocity = cp.cpBodyGetVelocity(lander_ptr)
        vx, vy = velocity.x, velocity.y
        spin = cp.cpBodyGetAngularVelocity(lander_ptr)
        old_angle = cp.cpBodyGetAngle(lander_ptr)
        angle = old_angle + spin * _DT
        tip_x, tip_y = _sin(angle), _cos(angle)
        x = position.x + vx * _DT + _COG_Y * (tip_x - _sin(old_angle))
        y = position.y + vy * _DT - _COG_Y * (tip_y - _cos(old_angle))
        self._x, self._y, self._angle, self._vy, self._tip = x, y, angle, vy, (tip_x, tip_y)

        # Box2D's sleep test over every body of the lander; it ends the episode "at rest".
        resting = vx * vx + vy * vy <= _LINEAR_SLEEP_SQ and spin * spin <= _ANGULAR_SLEEP_SQ
        if resting:
            resting = _legs_at_rest(world)
        self._rest_steps = self._rest_steps + 1 if resting else 0

        px = (x - _OBS_X_SCALE) / _OBS_X_SCALE
        py = (y - world.obs_y_offset) / _OBS_Y_SCALE
        pvx = vx * _OBS_VX_SCALE
        pvy = vy * _OBS_VY_SCALE
        pw = spin * _OBS_W_SCALE
        off_screen = abs(px) >= 1.0
        # States beyond the observation box occur only once the lander is lost; clipping keeps
        # observations and the shaping reward inside their spaces.
        if not (
            -_POSITION_LIMIT <= py <= _POSITION_LIMIT
            and -_VELOCITY_LIMIT <= pvx <= _VELOCITY_LIMIT
            and -_VELOCITY_LIMIT <= pvy <= _VELOCITY_LIMIT
            and -_ANGLE_LIMIT <= angle <= _ANGLE_LIMIT
            and -_VELOCITY_LIMIT <= pw <= _VELOCITY_LIMIT
            and -_POSITION_LIMIT <= px <= _POSITION_LIMIT
        ):
            px, py, pvx, pvy, angle, pw = (
                min(max(value, low), high)
                for value, (low, high) in zip((px, py, pvx, pvy, angle, pw), _CLIP, strict=True)
            )
        leg_contacts = world.leg_contacts
        right_contact = leg_contacts[0] > 0
        left_contact = leg_contacts[1] > 0
        self._contact = (right_contact, left_contact)
        legs_down = right_contact + left_contact

        potential = (
            -100.0 * _sqrt(px * px + py * py)
            - 100.0 * _sqrt(pvx * pvx + pvy * pvy)
            - 100.0 * abs(angle)
            + 10.0 * legs_down
        )
        previous = self._prev_potential
        shaping = 0.0 if previous is None else potential - previous
        self._prev_potential = potential
        fuel = -(0.30 * main + 0.03 * side)

        leg_first = 0.0
        if legs_down and not self._leg_first_given:
            self._leg_first_given = True
            if legs_down == 2:
                self._first_leg = "both"
            elif left_contact:
                self._first_leg, leg_first = "left", 1.0
            else:
                self._first_leg, leg_first = "right", -1.0

        terminated = False
        landing = 0.0
        gymnasium_reward = shaping + fuel
        if world.crashed or off_screen:
            terminated, landing = True, -100.0
        if self._rest_steps >= REST_STEPS:  # Gymnasium lets "at rest" win over a crash
            terminated, landing = True, 100.0
        if terminated:
            # Gymnasium replaces the whole reward of this step by +-100. Zeroing shaping and fuel
            # keeps weights (1, 0, 1, 1) equal to its reward; MO-Gymnasium keeps them.
            gymnasium_reward = landing
            if not self.terminal_shaping_and_fuel:
                shaping = fuel = 0.0

        features = (
            px,
            py,
            pvx,
            pvy,
            angle,
            pw,
            1.0 if right_contact else 0.0,
            1.0 if left_contact else 0.0,
        )
        if self.observe_rest:
            features = (*features, min(self._rest_steps, REST_STEPS) / REST_STEPS)
        observation = _array(features, _FLOAT32)
        if self._mo_gymnasium_reward:
            reward = _array((landing, shaping, -main, -side), _FLOAT32)
        else:
            reward = _array((landing, leg_first, shaping, fuel), _FLOAT32)
        info = {
            "main_throttle": main,
            "side_throttle": side,
            "legs_in_contact": legs_down,
            "left_leg_contact": left_contact,
            "right_leg_contact": right_contact,
            "first_leg": self._first_leg,
            "gymnasium_reward": gymnasium_reward,
        }
        return observation, reward, terminated, False, info

    def _update_pose(self, lander_ptr: Any) -> None:
        """Cache Box2D's pose of the lander (its origin, angle, and the angle's sine and cosine).

        pymunk's state lags Box2D's by one position update (see the module notes): Box2D's body
        is where pymunk's next position update will put it. ``_advance`` inlines the same sums.
        """
        position = _cp.cpBodyGetPosition(lander_ptr)
        velocity = _cp.cpBodyGetVelocity(lander_ptr)
        vx, vy = velocity.x, velocity.y
        spin = _cp.cpBodyGetAngularVelocity(lander_ptr)
        old_angle = _cp.cpBodyGetAngle(lander_ptr)
        angle = old_angle + spin * _DT
        tip_x, tip_y = _sin(angle), _cos(angle)
        self._x = position.x + vx * _DT + _COG_Y * (tip_x - _sin(old_angle))
        self._y = position.y + vy * _DT - _COG_Y * (tip_y - _cos(old_angle))
        self._angle = angle
        self._vy = vy
        self._tip = (tip_x, tip_y)

    def place_lander(
        self,
        x: float,
        y: float,
        angle: float = 0.0,
        velocity: tuple[float, float] = (0.0, 0.0),
        angular_velocity: float = 0.0,
    ) -> None:
        """Move the lander, legs and all as one rigid piece, to a pose in metres.

        For hand-built situations and custom start states: ``(x, y)`` is the body's origin in
        world metres (the pad spans ``terrain.pad_x1`` to ``pad_x2`` at ``terrain.pad_y``),
        ``angle`` in radians, ``velocity`` in m/s. The legs keep their hinge angles. The next
        step's shaping reward is 0, as after a reset.
        """
        if self._world is None:
            raise gym.error.ResetNeeded("place_lander() needs an episode; call env.reset() first")
        values = (x, y, angle, *velocity, angular_velocity)
        if len(velocity) != 2 or not all(math.isfinite(float(v)) for v in values):
            raise ValueError(
                f"place_lander needs finite x, y, angle, a 2-vector velocity and "
                f"angular_velocity, got x={x!r}, y={y!r}, angle={angle!r}, "
                f"velocity={velocity!r}, angular_velocity={angular_velocity!r}"
            )
        world = self._world
        placement = tuple(float(v) for v in values)
        world.place(*placement)
        self._physics_log.append(placement)
        # Box2D's pose is the pose pymunk's next position update produces (see the notes).
        lander_ptr = world.lander_ptr
        self._update_pose(lander_ptr)
        self._prev_potential = None
        self._rest_steps = 0

    # --------------------------------------------------------------- snapshots
    def __getstate__(self) -> dict[str, Any]:
        """The env's state for ``pickle`` and ``copy.deepcopy``.

        The pymunk space holds C objects that neither can copy, and rebuilding it from its
        bodies' poses would lose what chipmunk carries between steps (cached contacts with
        their warm-start impulses, the joints' accumulated impulses, the order of its spatial
        indexes), so the copy would drift from the original. Instead the state holds the
        episode's log of operations on the space since its reset; ``__setstate__`` builds a
        new space, resets it (bit-identical to any reset space) and replays the log, which
        gives a bit-identical space. Everything else (random generators, counters, the
        terrain) is copied as it is. Changes made to the space by hand, other than through
        ``place_lander``, are not in the log; ``__setstate__`` detects them and refuses.
        """
        state = self.__dict__.copy()
        world = state.pop("_world")
        state["_world_states"] = None if world is None else world.body_states()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the env from ``__getstate__``'s state (see there)."""
        state = dict(state)
        expected = state.pop("_world_states")
        self.__dict__.update(state)
        self._world = None
        if expected is None:
            return
        world = _World()
        world.reset(self.terrain, self.gravity)
        world.replay(self._physics_log)
        if world.body_states() != expected:
            raise RuntimeError(
                "the lander's snapshot does not reproduce its pymunk space: the space was "
                "changed outside step(), reset() and place_lander(), which a snapshot cannot "
                "record; make such changes through place_lander()"
            )
        self._world = world

    # ---------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        """Draw the current frame: an RGB array for "rgb_array"; a window update for "human"."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() was called without a render_mode; make the env with "
                'render_mode="rgb_array" or "human"'
            )
            return None
        if self._world is None:
            raise gym.error.ResetNeeded("render() needs an episode; call env.reset() first")
        if self._renderer is None:
            from morl.envs.rendering import LanderRenderer

            self._renderer = LanderRenderer()
        frame = self._renderer.draw(self)
        if self.render_mode == "human":
            self._renderer.show(frame, fps=self.metadata["render_fps"])
            return None
        return frame

    def close(self) -> None:
        """Release the display window, if one was opened."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -------------------------------------------------------------- inspection
    @property
    def lander(self) -> pymunk.Body:
        """The lander's main body (for inspection and hand-built situations)."""
        if self._world is None:
            raise gym.error.ResetNeeded("the lander exists once env.reset() has been called")
        return self._world.lander

    @property
    def legs(self) -> tuple[pymunk.Body, pymunk.Body]:
        """The (right, left) legs, in the observation's order."""
        if self._world is None:
            raise gym.error.ResetNeeded("the legs exist once env.reset() has been called")
        return self._world.legs[0], self._world.legs[1]

    @property
    def space(self) -> pymunk.Space:
        """The pymunk space: one per env, put back into a new space's state at every reset."""
        if self._world is None:
            raise gym.error.ResetNeeded("the space exists once env.reset() has been called")
        return self._world.space


def _legs_at_rest(world: _World) -> bool:
    """Whether both legs pass Box2D's sleep test (the body's own test passed already)."""
    for leg_ptr in world.leg_ptrs:
        leg_velocity = _cp.cpBodyGetVelocity(leg_ptr)
        leg_spin = _cp.cpBodyGetAngularVelocity(leg_ptr)
        if (
            leg_velocity.x * leg_velocity.x + leg_velocity.y * leg_velocity.y > _LINEAR_SLEEP_SQ
            or leg_spin * leg_spin > _ANGULAR_SLEEP_SQ
        ):
            return False
    return True
