"""Physical and geometric constants of the lander, in Gymnasium LunarLander-v3's units.

Lengths given in pixels are divided by ``SCALE`` (pixels per metre) before they reach the physics.
"""

from __future__ import annotations

import math

FPS = 50
DT = 1.0 / FPS
SCALE = 30.0  # pixels per metre

VIEWPORT_W = 600  # pixels
VIEWPORT_H = 400
VIEWPORT_W_M = VIEWPORT_W / SCALE  # metres
VIEWPORT_H_M = VIEWPORT_H / SCALE

GRAVITY = -10.0
CHUNKS = 11

MAIN_ENGINE_POWER = 13.0
SIDE_ENGINE_POWER = 0.6
INITIAL_RANDOM = 1000.0  # the largest component of the initial push (a force, applied one step)

LANDER_POLY = ((-14, +17), (-17, 0), (-17, -10), (+17, -10), (+17, 0), (+14, +17))  # pixels
LANDER_DENSITY = 5.0
LEG_AWAY = 20  # pixels from the body's centre to the hinge point on the leg
LEG_DOWN = 18
LEG_W, LEG_H = 2, 8  # half-extents, pixels
LEG_DENSITY = 1.0
LEG_SPRING_TORQUE = 40.0
LEG_MOTOR_SPEED = 0.3  # rad/s, towards the leg's outer limit
# Hinge limits of (leg angle - body angle) for the leg on the +x side; the -x leg mirrors them.
# Gymnasium sets the joint limits (0.4, 0.9), but Box2D measures a joint's angle from the pose the
# bodies had when the joint was made, and the leg starts turned by 0.05 rad, so the limits sit at
# (0.35, 0.85) of the physical angle. The motor then holds the leg slightly past either stop: in
# LunarLander-v3 the leg settles at 0.348 rad on the lower stop (in flight and at rest) and at
# 0.852 rad on the upper one (its motor reversed, at its own speed). These effective stops are
# used, so that the lander stands as high as Gymnasium's and its legs fold as far.
LEG_LIMITS_RIGHT = (0.348, 0.852)

SIDE_ENGINE_HEIGHT = 14
SIDE_ENGINE_AWAY = 12
# Gymnasium offsets the side engines' impulse point by 17 px along the body's axis in x, but
# by SIDE_ENGINE_HEIGHT (14 px) in y; the resulting orientation-dependent torque is part of its
# dynamics, so it is kept.
SIDE_ENGINE_X_OFFSET = 17
MAIN_ENGINE_Y_LOCATION = 4

# Box2D-compatible surface properties. Box2D mixes friction as sqrt(f_a * f_b); pymunk multiplies,
# so every shape gets the square root of its Box2D friction.
LANDER_FRICTION = 0.1
LEG_FRICTION = 0.2  # Box2D's default fixture friction
TERRAIN_FRICTION = 0.1
FLOOR_FRICTION = 0.2
# Box2D's polygon skin (2 * linear slop) and its allowed penetration.
SKIN_RADIUS = 0.01
LINEAR_SLOP = 0.005

# Box2D's sleep rule, which ends Gymnasium's episodes "at rest": every body of the lander stays
# below these speeds for TIME_TO_SLEEP seconds.
LINEAR_SLEEP_TOLERANCE = 0.01  # m/s
ANGULAR_SLEEP_TOLERANCE = 2.0 / 180.0 * math.pi  # rad/s
TIME_TO_SLEEP = 0.5  # s

# Observation normalisation (Gymnasium's).
OBS_X_SCALE = VIEWPORT_W_M / 2.0
OBS_Y_SCALE = VIEWPORT_H_M / 2.0
OBS_VX_SCALE = (VIEWPORT_W_M / 2.0) / FPS
OBS_VY_SCALE = (VIEWPORT_H_M / 2.0) / FPS
OBS_W_SCALE = 20.0 / FPS
