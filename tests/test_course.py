"""The goal beacon, course keeping and the course measures (progress, displacement, turn, heading error)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flocke.behavior.course import CourseKeeping
from flocke.body.goal import Beacon, GoalObservation, velocity_made_good
from flocke.body.legs import QUADRUPED
from flocke.config import CourseConfig, GoalConfig
from flocke.course_track import CourseTrack, course_summary
from flocke.experiments.paired import metric_value

DT = 0.005


def _feed(track: CourseTrack, poses, goal: Beacon | None = None) -> None:
    """Feeds a synthetic path of (x, y, heading) poses (the first is the start) as environment infos."""

    def info(x, y, h):
        out = {"x": x, "y": y, "heading": math.atan2(math.sin(h), math.cos(h))}
        if goal is not None:
            goal.sense(x, y, h)
            goal.add_info(out)
        return out

    x, y, h = poses[0]
    if goal is not None:
        goal.reset(x, y, h)
    track.start(info(x, y, h))
    for x, y, h in poses[1:]:
        track.update(info(x, y, h))


def test_progress_of_a_straight_path_toward_the_goal_is_its_speed():
    v, n = 0.5, 2000
    poses = [(v * DT * k, 0.0, 0.0) for k in range(n + 1)]
    track = CourseTrack(1000, DT)
    _feed(track, poses, Beacon(GoalConfig(enabled=True, distance=1000.0)))
    w = track.window(0, 2000)
    assert w["progress_mps"] == pytest.approx(0.5, abs=2e-5)
    assert w["displacement_mps"] == pytest.approx(0.5, abs=2e-5)
    assert w["turn_rate"] == pytest.approx(0.0, abs=1e-9)
    assert w["heading_error"] == pytest.approx(0.0, abs=1e-9)


def test_a_circle_makes_no_progress_and_turns_its_full_angle():
    # two full circles of radius 1 m in 10 s: 4π rad; back at the start
    r, n, turns = 1.0, 2000, 2
    poses = []
    for k in range(n + 1):
        a = 2 * math.pi * turns * k / n
        poses.append((r * math.sin(a), r * (1 - math.cos(a)), a))
    track = CourseTrack(1000, DT)
    _feed(track, poses)  # no goal: progress along the initial heading (+x)
    w = track.window(0, 2000)
    assert w["progress_mps"] == pytest.approx(0.0, abs=1e-9)
    assert w["displacement_mps"] == pytest.approx(0.0, abs=1e-9)
    assert w["turn_rate"] == pytest.approx(4 * math.pi / 10.0, rel=1e-5)
    # a uniform circle: the mean |heading error| over whole turns is π/2
    assert w["heading_error"] == pytest.approx(math.pi / 2, rel=2e-3)


def test_a_reversal_scores_negative_progress_and_positive_displacement():
    # 5 s toward the goal at 0.4 m/s, a turn on the spot, 5 s away at 0.4 m/s
    poses = [(0.4 * DT * k, 0.0, 0.0) for k in range(1001)]
    x = poses[-1][0]
    poses += [(x - 0.4 * DT * k, 0.0, math.pi) for k in range(1, 1001)]
    track = CourseTrack(1000, DT)
    goal = Beacon(GoalConfig(enabled=True, distance=500.0))
    _feed(track, poses, goal)
    first, second = track.window(0, 1000), track.window(1000, 2000)
    assert first["progress_mps"] == pytest.approx(0.4, abs=2e-5)
    assert second["progress_mps"] == pytest.approx(-0.4, abs=2e-5)
    assert second["displacement_mps"] == pytest.approx(0.4, abs=2e-5)
    assert second["heading_error"] == pytest.approx(math.pi, abs=2e-5)
    whole = track.window(0, 2000)
    assert whole["progress_mps"] == pytest.approx(0.0, abs=2e-5)
    assert whole["turn_rate"] == pytest.approx(math.pi / 10.0, rel=1e-5)


def test_sideways_walking_makes_no_progress_toward_a_goal_ahead():
    poses = [(0.0, 0.3 * DT * k, 0.0) for k in range(1001)]
    track = CourseTrack(1000, DT)
    _feed(track, poses, Beacon(GoalConfig(enabled=True, distance=1e5)))
    w = track.window(0, 1000)
    assert w["progress_mps"] == pytest.approx(0.0, abs=1e-5)
    assert w["displacement_mps"] == pytest.approx(0.3, abs=2e-5)


def test_windows_off_the_samples_are_refused_and_summary_windows_read_the_track():
    poses = [(0.5 * DT * k, 0.0, 0.0) for k in range(3001)]
    track = CourseTrack(1000, DT)
    _feed(track, poses)
    assert track.window(500, 2000) is None
    assert track.window(0, 4000) is None
    curve = {"window": 1000, "dt": DT, **track.curve()}
    assert curve["progress"] == pytest.approx([0.5, 0.5, 0.5], abs=1e-4)
    summary = {"learning_curve": curve}
    assert metric_value(summary, "progress@1000-3000") == pytest.approx(0.5, abs=1e-4)
    assert metric_value(summary, "displacement@0-3000") == pytest.approx(0.5, abs=1e-4)
    assert metric_value(summary, "turn@0-3000") == pytest.approx(0.0, abs=1e-9)
    assert metric_value(summary, "progress@500-3000") is None
    out = course_summary(track, 3000, 1000, 1000, 1000)
    assert out["progress_recovery"] == pytest.approx(1.0, abs=1e-3)


def test_the_track_resumes_exactly_from_its_state():
    poses = [(0.5 * DT * k, 0.01 * k * DT, 0.002 * k) for k in range(2001)]
    a = CourseTrack(500, DT)
    _feed(a, poses)
    b = CourseTrack(500, DT)
    _feed(b, poses[:1201])
    c = CourseTrack(500, DT)
    c.load_state_dict(b.state_dict())
    for x, y, h in poses[1201:]:
        c.update({"x": x, "y": y, "heading": math.atan2(math.sin(h), math.cos(h))})
    assert c.state_dict() == a.state_dict()


@pytest.mark.parametrize(
    ("bearing", "x", "y", "heading", "expected"),
    [
        (0.0, 0.0, 0.0, 0.0, 0.0),  # straight ahead
        (0.0, 0.0, 0.0, 0.5, -0.5),  # turned left: the goal is to the right
        (1.0, 0.0, 0.0, 0.0, 1.0),  # placed to the left
        (0.0, 0.0, 0.0, math.pi, math.pi),  # turned round: behind
    ],
)
def test_the_goals_bearing_is_in_the_body_frame(bearing, x, y, heading, expected):
    g = Beacon(GoalConfig(enabled=True, bearing=bearing, distance=100.0))
    g.reset(0.0, 0.0, 0.0)
    g.sense(x, y, heading)
    assert math.atan2(math.sin(g.bearing - expected), math.cos(g.bearing - expected)) == pytest.approx(0.0, abs=1e-9)
    out = np.zeros(GoalObservation.size)
    g.write_observation(out, 0)
    assert out[GoalObservation.bearing_sin] == pytest.approx(math.sin(expected), abs=1e-9)
    assert out[GoalObservation.bearing_cos] == pytest.approx(math.cos(expected), abs=1e-9)


def test_velocity_made_good_is_the_velocity_along_the_goal():
    assert velocity_made_good(1.0, 0.0, 0.0, 0.0, 10.0, 0.0) == pytest.approx(1.0)
    assert velocity_made_good(0.0, 1.0, 0.0, 0.0, 10.0, 0.0) == pytest.approx(0.0)
    assert velocity_made_good(-1.0, 0.0, 0.0, 0.0, 10.0, 0.0) == pytest.approx(-1.0)
    assert velocity_made_good(1.0, 1.0, 0.0, 0.0, 5.0, 5.0) == pytest.approx(math.sqrt(2))


def test_course_keeping_turns_toward_the_goal_with_the_steering_pattern():
    ck = CourseKeeping(CourseConfig(gain=0.2, full_bearing=math.pi / 2), QUADRUPED)
    dm = ck.step(math.pi / 4).copy()  # the goal 45° to the left: half the full signal
    assert ck.signal == pytest.approx(0.5)
    for leg, lever in enumerate(QUADRUPED.x):
        assert dm[3 * leg] == pytest.approx(-lever * 0.2 * 0.5)  # front hips −, hind hips +: a left turn
        assert dm[3 * leg + 1] == 0.0 and dm[3 * leg + 2] == 0.0
    right = ck.step(-3.0).copy()
    assert np.all(right == -ck.step(3.0))  # saturated and antisymmetric
    assert ck.signal == pytest.approx(1.0)
    assert not ck.step(0.4, locomotion=0.0).any()  # standing: no bend


def test_env_with_a_goal_reports_it_and_rewards_progress():
    from flocke.body.env import LeggedEnv

    plain = LeggedEnv(body="go2")
    env = LeggedEnv(body="go2", goal=GoalConfig(enabled=True, bearing=math.pi / 2, distance=50.0))
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + GoalObservation.size
    obs, info = env.reset(seed=1)
    assert info["goal_bearing"] == pytest.approx(math.pi / 2, abs=2e-5)
    assert obs[-2] == pytest.approx(1.0, abs=2e-5)  # sin of the bearing
    obs, reward, *_, info = env.step(np.zeros(env.action_space.shape))
    v_max = env.morphology.v_max
    assert reward == pytest.approx(0.8 * max(-1, min(1, info["v_goal"] / v_max)) + 0.2 * info["upright"], abs=2e-5)
    state = env.get_state()
    env2 = LeggedEnv(body="go2", goal=GoalConfig(enabled=True, bearing=math.pi / 2, distance=50.0))
    env2.reset(seed=2)
    env2.set_state(state)
    assert env2.goal.x == pytest.approx(env.goal.x) and env2.goal.y == pytest.approx(env.goal.y)
    assert "goal" not in plain.get_state()
