"""The goal-seeking law of click to go (a1studio/goal.py), in closed form and on a kinematic robot."""

import math

import pytest

from a1studio.goal import Goal, GoalDrive, GoalLaw, Pose2, goal_command, to_odometry
from a1studio.params import defaults

LAW = GoalLaw.from_values(defaults())


def test_the_registry_defaults_are_the_laws_own():
    assert GoalLaw.from_values(defaults()) == GoalLaw()


def test_far_ahead_it_walks_straight_at_the_gaits_limit():
    step = goal_command(Pose2(0, 0, 0), Goal(1.0, 0.0), LAW, "walk")
    assert step.phase == "walk" and step.gait == "walk"
    assert step.vx_mps == pytest.approx(LAW.walk_speed_mps) and step.vy_mps == 0.0 and step.wz_radps == 0.0
    trot = goal_command(Pose2(0, 0, 0), Goal(1.0, 0.0), LAW, "trot")
    assert trot.vx_mps == pytest.approx(LAW.trot_speed_mps) and trot.gait == "trot"


def test_a_goal_given_while_standing_walks_and_the_goal_reached_stands():
    assert goal_command(Pose2(0, 0, 0), Goal(1.0, 0.0), LAW, "stand").gait == "walk"
    reached = goal_command(Pose2(0, 0, 0), Goal(0.01, 0.0), LAW, "walk")
    assert reached.phase == "reached" and reached.gait == "stand"
    assert (reached.vx_mps, reached.vy_mps, reached.wz_radps) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("yaw_rad", [0.0, 2.0, -2.5])
def test_it_turns_toward_the_goal_the_short_way_before_walking(yaw_rad):
    # The goal 1 m to the robot's left (trunk frame), wherever it faces: turn counter-clockwise in place.
    left = Goal(-math.sin(yaw_rad), math.cos(yaw_rad))
    step = goal_command(Pose2(0, 0, yaw_rad), left, LAW, "walk")
    assert step.phase == "turn" and step.vx_mps == 0.0 and step.vy_mps == 0.0
    assert step.wz_radps == pytest.approx(LAW.yaw_rate_radps)
    right = goal_command(Pose2(0, 0, yaw_rad), Goal(math.sin(yaw_rad), -math.cos(yaw_rad)), LAW, "walk")
    assert right.wz_radps == pytest.approx(-LAW.yaw_rate_radps)
    # Slightly off to the left (10 deg): walk and turn left a little, k_yaw times the bearing.
    ahead = Goal(math.cos(yaw_rad + 0.1745), math.sin(yaw_rad + 0.1745))
    walk = goal_command(Pose2(0, 0, yaw_rad), ahead, LAW, "walk")
    assert walk.phase == "walk" and walk.vx_mps > 0
    assert walk.wz_radps == pytest.approx(min(LAW.yaw_gain_per_s * 0.1745, LAW.yaw_rate_radps), rel=1e-3)


def test_it_slows_down_in_proportion_to_the_distance_left():
    speeds = [goal_command(Pose2(0, 0, 0), Goal(d, 0.0), LAW, "walk").vx_mps for d in (0.2, 0.1, 0.05)]
    assert speeds == pytest.approx([LAW.speed_gain_per_s * d for d in (0.2, 0.1, 0.05)])


def test_near_the_goal_it_steps_straight_there_within_the_limits_keeping_the_direction():
    step = goal_command(Pose2(0, 0, 0), Goal(0.1, 0.2), LAW, "walk")
    assert step.phase == "near" and step.wz_radps == 0.0
    assert step.vy_mps == pytest.approx(LAW.lateral_speed_mps)
    assert step.vy_mps / step.vx_mps == pytest.approx(2.0)


def test_it_stops_inside_the_tolerance_and_not_outside():
    tol = LAW.position_tol_m
    assert goal_command(Pose2(0, 0, 0), Goal(0.0, 0.99 * tol), LAW, "walk").phase == "reached"
    outside = goal_command(Pose2(0, 0, 0), Goal(0.0, 1.01 * tol), LAW, "walk")
    assert outside.phase == "near" and outside.vy_mps > 0


def test_at_the_spot_it_turns_to_the_goal_yaw_in_place_then_stops():
    step = goal_command(Pose2(0, 0, 0.0), Goal(0.0, 0.0, math.radians(-20)), LAW, "walk")
    assert step.phase == "align" and step.wz_radps == pytest.approx(
        -min(LAW.yaw_gain_per_s * math.radians(20), LAW.yaw_rate_radps)
    )
    assert step.vx_mps == step.vy_mps == 0.0
    # Across the +-pi seam: from 179 deg to -179 deg is 2 deg counter-clockwise, within the tolerance.
    assert goal_command(Pose2(0, 0, math.radians(179)), Goal(0, 0, math.radians(-179)), LAW, "walk").phase == "reached"
    across = goal_command(Pose2(0, 0, math.radians(175)), Goal(0, 0, math.radians(-175)), LAW, "walk")
    assert across.phase == "align" and across.wz_radps > 0


def test_no_command_ever_exceeds_what_the_gait_holds():
    for gait in ("stand", "walk", "trot"):
        limits = LAW.limits(gait)
        for i in range(400):
            angle, distance = 0.37 * i, 0.004 * i
            step = goal_command(
                Pose2(0.1, -0.2, 0.11 * i),
                Goal(0.1 + distance * math.cos(angle), -0.2 + distance * math.sin(angle), 0.05 * i),
                LAW,
                gait,
            )
            assert abs(step.vx_mps) <= limits.speed_mps + 1e-12
            assert abs(step.vy_mps) <= limits.lateral_mps + 1e-12
            assert abs(step.wz_radps) <= limits.yaw_rate_radps + 1e-12


def _drive_a_kinematic_robot(start: Pose2, goal: Goal, seconds: float = 60.0, dt_s: float = 0.03) -> Pose2:
    """A robot that does exactly what it is told (heading-frame velocity), steered by `GoalDrive`."""
    drive = GoalDrive(LAW)
    drive.set(goal, start, start)
    pose = start
    for _ in range(int(seconds / dt_s)):
        step = drive.step(pose, "walk")
        if step is None:
            return pose
        c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
        pose = Pose2(
            pose.x_m + (c * step.vx_mps - s * step.vy_mps) * dt_s,
            pose.y_m + (s * step.vx_mps + c * step.vy_mps) * dt_s,
            pose.yaw_rad + step.wz_radps * dt_s,
        )
    raise AssertionError(f"not reached in {seconds} s: {pose}")


@pytest.mark.parametrize(
    "start, goal",
    [
        (Pose2(0, 0, 0), Goal(1.0, 0.5)),
        (Pose2(0, 0, 0), Goal(-0.5, -0.5, math.radians(90))),
        (Pose2(1, 2, 3.0), Goal(-1.0, 0.0, math.radians(-170))),
        (Pose2(0, 0, 0), Goal(0.0, 0.1)),
    ],
)
def test_a_robot_that_follows_the_command_stops_within_the_tolerances(start, goal):
    end = _drive_a_kinematic_robot(start, goal)
    assert math.hypot(goal.x_m - end.x_m, goal.y_m - end.y_m) <= LAW.position_tol_m
    if goal.yaw_rad is not None:
        error = (goal.yaw_rad - end.yaw_rad + math.pi) % (2 * math.pi) - math.pi
        assert abs(error) <= math.radians(LAW.yaw_tol_deg)


def test_a_goal_is_moved_into_the_estimates_frame_once_by_the_offset_between_the_two_poses():
    # Shown at (2, 1) facing +y; the estimate has the same robot at the origin facing +x.
    goal = Goal(2.0, 2.0, math.radians(90))  # 1 m ahead of the shown robot, facing the way it faces
    moved = to_odometry(goal, Pose2(2.0, 1.0, math.radians(90)), Pose2(0.0, 0.0, 0.0))
    assert (moved.x_m, moved.y_m) == pytest.approx((1.0, 0.0)) and moved.yaw_rad == pytest.approx(0.0)
    drive = GoalDrive(LAW)
    drive.set(goal, Pose2(2.0, 1.0, math.radians(90)), Pose2(0.0, 0.0, 0.0))
    assert drive.goal == goal and drive.active
    step = drive.step(Pose2(0.0, 0.0, 0.0), "walk")
    assert step is not None and step.phase == "walk" and step.wz_radps == pytest.approx(0.0, abs=1e-9)  # no turn
    drive.cancel()
    assert not drive.active and drive.step(Pose2(0.0, 0.0, 0.0), "walk") is None


@pytest.mark.parametrize("text, goal", [("1,0.5", Goal(1.0, 0.5)), (" -1 , 2 , 90 ", Goal(-1.0, 2.0, math.pi / 2))])
def test_a_goal_reads_x_y_and_an_optional_yaw_in_degrees(text, goal):
    assert Goal.parse(text) == goal
    assert Goal.from_list(goal.to_list()) == goal


@pytest.mark.parametrize("text", ["1", "1,2,3,4", "1,b", "nan,0", "1,inf", "", "1;2", "5,5,"])
def test_a_malformed_goal_is_refused_with_a_message(text):
    with pytest.raises(ValueError, match="X,Y"):
        Goal.parse(text)
