"""Frames, animations and the ``morl rollout`` demo."""

from __future__ import annotations

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest

import morl.envs  # noqa: F401  (registers the ids)
from morl.cli import main
from morl.envs import DISCRETE_ID, OBJECTIVES, MOLunarLander
from morl.envs import rendering as R
from morl.envs.video import record_episode, write_animation


def count(frame: np.ndarray, color: tuple[int, int, int]) -> int:
    return int(np.all(frame == np.array(color, dtype=np.uint8), axis=-1).sum())


def test_rgb_array_frame_shows_terrain_flags_lander_and_flames():
    env = MOLunarLander(render_mode="rgb_array")
    env.reset(seed=2)
    for _ in range(20):
        env.step(0)
    idle = env.render()
    assert idle.shape == (400, 600, 3) and idle.dtype == np.uint8
    assert count(idle, R.MOON) > 10_000  # the surface
    assert count(idle, R.FLAG) > 50  # two pad flags
    assert count(idle, R.HULL_FILL) > 300  # body and legs
    for _ in range(3):
        env.step(2)
    firing = env.render()
    flame = np.all(firing == R.SKY, axis=-1) | np.all(firing == R.MOON, axis=-1)
    flame |= np.all(firing == R.HULL_FILL, axis=-1) | np.all(firing == R.HULL_EDGE, axis=-1)
    flame |= np.all(firing == R.FLAG, axis=-1) | np.all(firing == R.FLAG_POLE, axis=-1)
    assert (~flame).sum() > 10  # flame particles have their own colours
    idle_other = ~(
        np.all(idle == R.SKY, axis=-1)
        | np.all(idle == R.MOON, axis=-1)
        | np.all(idle == R.HULL_FILL, axis=-1)
        | np.all(idle == R.HULL_EDGE, axis=-1)
        | np.all(idle == R.FLAG, axis=-1)
        | np.all(idle == R.FLAG_POLE, axis=-1)
    )
    assert idle_other.sum() == 0


def test_write_animation_gif_round_trip(tmp_path):
    frames = [np.full((40, 60, 3), value, dtype=np.uint8) for value in (0, 120, 250)]
    path = write_animation(frames, tmp_path / "clip.gif", fps=25)
    assert path.exists()
    back = iio.imread(path, index=None)
    assert back.shape[0] == 3 and back.shape[1:3] == (40, 60)


def test_write_animation_rejects_bad_input(tmp_path):
    frame = np.zeros((4, 4, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="suffix"):
        write_animation([frame], tmp_path / "clip.avi")
    with pytest.raises(ValueError, match="no frames"):
        write_animation([], tmp_path / "clip.gif")
    assert not list(tmp_path.iterdir())


def test_mp4_keeps_the_frame_size(tmp_path):
    frames = [np.full((400, 600, 3), 40 * i, dtype=np.uint8) for i in range(5)]
    path = write_animation(frames, tmp_path / "clip.mp4", fps=50)
    back = iio.imread(path, index=None)
    assert back.shape == (5, 400, 600, 3)
    assert [p.name for p in tmp_path.iterdir()] == ["clip.mp4"]


def test_record_episode_returns_the_vector_return(tmp_path):
    env = gym.make(DISCRETE_ID, render_mode="rgb_array", disable_env_checker=True)
    total = record_episode(env, lambda observation: 0, tmp_path / "episode.gif", seed=4)
    replay = gym.make(DISCRETE_ID, disable_env_checker=True)
    replay.reset(seed=4)
    expected = np.zeros(4)
    frames = 1
    while True:
        _, reward, terminated, truncated, _ = replay.step(0)
        expected += reward
        frames += 1
        if terminated or truncated:
            break
    np.testing.assert_array_equal(total, expected)
    assert iio.imread(tmp_path / "episode.gif", index=None).shape[0] == frames


def test_record_episode_needs_rgb_array(tmp_path):
    env = gym.make(DISCRETE_ID, disable_env_checker=True)
    with pytest.raises(ValueError, match="rgb_array"):
        record_episode(env, lambda observation: 0, tmp_path / "episode.gif")


def test_rollout_command_prints_objectives_and_writes_animation(tmp_path, capsys):
    animation = tmp_path / "demo.gif"
    status = main(["rollout", "--episodes", "2", "--seed", "3", "--animation", str(animation)])
    assert status == 0
    assert animation.exists() and animation.stat().st_size > 0
    printed = capsys.readouterr().out
    for name in OBJECTIVES:
        assert name in printed


def test_human_mode_opens_a_window_and_closes_it(monkeypatch):
    import pygame  # installed with the dev extras (through mo-gymnasium)

    # SDL's dummy video driver stands in for a display on headless machines.
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = MOLunarLander(render_mode="human")
    env.reset(seed=0)
    for _ in range(3):
        assert env.step(2)[0].shape == (8,)
    assert pygame.display.get_init() and pygame.display.get_surface().get_size() == (600, 400)
    env.close()
    assert not pygame.display.get_init()
