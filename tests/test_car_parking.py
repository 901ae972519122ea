"""Car parallel parking: the two-arc plan with a cusp, its timing, the slot clearance metric."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wmrsim.controllers.base import ControllerContext, Observation
from wmrsim.controllers.parking_car import CarParking, PlanError, TimedPlan, plan_parallel_parking
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.robots.base import Capabilities
from wmrsim.tasks.parking_slot import ParallelParkingTask


@pytest.mark.parametrize("start", [Pose(0.0, 0.45, 0.0), Pose(-0.2, 0.4, 0.0), Pose(1.5, -0.5, 0.0),
                                   Pose(2.0, 1.0, 0.3)])
def test_plan_reaches_the_goal_exactly_with_a_reversal(start):
    goal = Pose(0.5, 0.2, 0.3) if start.theta else Pose(0.0, 0.0, 0.0)
    segments = plan_parallel_parking(start, goal, radius=1.0)
    plan = TimedPlan(start, segments, speed=0.4, accel=0.5)
    np.testing.assert_allclose(plan.end, goal, atol=1e-12)
    assert any(seg.direction < 0 for seg in segments)
    arcs = [seg for seg in segments if seg.curvature]
    assert [abs(seg.curvature) for seg in arcs] == [1.0, 1.0] and arcs[0].curvature == -arcs[1].curvature
    # the timed reference is continuous, starts and ends at rest, and never exceeds the speed
    t = np.linspace(0.0, plan.duration, 4001)
    samples = [plan.sample(x) for x in t]
    xy = np.array([(s.x, s.y) for s in samples])
    assert np.abs(np.diff(xy, axis=0)).max() < 0.4 * plan.duration / 4000 * 1.01
    assert samples[0].v == 0.0 and samples[-1].v == 0.0
    assert max(abs(s.v) for s in samples) <= 0.4 + 1e-12
    # omega = mu v with mu = 0 on the run-up and |mu| = 1 / R on the arcs; the heading integrates omega
    assert all(min(abs(s.omega), abs(abs(s.omega) - abs(s.v))) < 1e-12 for s in samples)
    theta = np.unwrap([s.theta for s in samples])
    omega = np.array([s.omega for s in samples])
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
    np.testing.assert_allclose(theta - theta[0], integral, atol=2e-5)


def test_plan_refuses_a_start_it_does_not_cover():
    with pytest.raises(PlanError, match="heading"):
        plan_parallel_parking(Pose(1.0, 0.5, 0.5), Pose(0, 0, 0), radius=1.0)
    with pytest.raises(PlanError, match="lateral offset"):
        plan_parallel_parking(Pose(1.0, 2.5, 0.0), Pose(0, 0, 0), radius=1.0)


def test_plan_is_kept_until_replanned():
    ctrl = CarParking()
    caps = Capabilities(can_turn_in_place=False, min_turning_radius=0.74, wheelbase=0.33)
    ctrl.reset(ControllerContext(limits=CommandLimits(), start=Pose(0.0, 0.45, 0.0), goal=Pose(0, 0, 0), geometry=caps))
    plan = ctrl.plan
    obs = Observation(t=1.0, pose=Pose(0.3, 0.6, 0.1), twist=Twist(0.2, 0.0), goal=Pose(0, 0, 0))
    ctrl.command(obs, 1.0)
    assert ctrl.plan is plan  # a disturbed pose does not replan by itself
    ctrl.replan(Pose(0.3, 0.6, 0.0), t0=1.0)
    assert ctrl.plan is not plan and ctrl.t0 == 1.0


def test_clearance_is_the_distance_to_the_slot_and_negative_on_overlap():
    task = ParallelParkingTask(ParallelParkingTask.Params(
        goal=[0, 0, 0], boxes=[{"center": [1.0, 0.0], "size": [0.2, 0.2]}]))
    # footprint front edge at x + 0.405; the box's rear face at 0.9
    traj = SimpleNamespace(x=np.array([0.0, 0.495, 0.6]), y=np.zeros(3), theta=np.zeros(3))
    # overlapping: the deepest footprint point, the front edge 1.1 - 1.005 = 0.095 m inside the box
    np.testing.assert_allclose(task.clearances(traj), [0.9 - 0.405, 0.0, -0.095], atol=1e-12)
    # turned 90 degrees below the box: the front edge faces it; heading +x below it: the side does
    traj = SimpleNamespace(x=np.array([1.0, 0.8]), y=np.array([-0.6, -0.3]), theta=np.array([math.pi / 2, 0.0]))
    np.testing.assert_allclose(task.clearances(traj), [0.6 - 0.405 - 0.1, 0.3 - 0.1625 - 0.1], atol=1e-12)
