"""Model error: the inner loop's perturbed model (MJCF copy and closed form) against the truth."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import yaml

import wmrsim
from wmrsim.dynamics.computed_torque import ComputedTorque, ComputedTorqueParams, reduced_dynamics_mjcf
from wmrsim.dynamics.model_error import ModelError
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots import ROBOTS
from wmrsim.scenario import ScenarioError
from wmrsim.world import build_world


def _world(name: str):
    return build_world(ROBOTS.get(name)(), Pose(0.3, -0.2, 0.4), timestep=0.001)


ERRORS = {
    "diffdrive": {"mass": 1.2, "yaw_inertia": {"factor": 0.8}, "com_offset": {"value": 0.06},
                  "wheel_radius": {"value": 0.095}, "track": 1.05, "friction": 2.0},
    "carlike": {"mass": 0.75, "yaw_inertia": 1.3, "com_offset": {"value": 0.15}, "wheel_radius": 1.04,
                "track": 0.95, "wheelbase": {"value": 0.34}},
}


@pytest.mark.parametrize("name", ["diffdrive", "carlike"])
def test_perturbed_parameters_are_the_ones_asked_for_and_the_plant_stays_true(name):
    world = _world(name)
    robot, model = world.robot, world.model
    true = robot.model_parameters()
    masses = model.body_mass.copy()
    error = ModelError.model_validate(ERRORS[name])
    _, wrong = robot.perturbed(model, error)
    got = wrong.model_parameters()
    expected = {"diffdrive": {"mass": 1.2 * true["mass"], "yaw_inertia": 0.8 * true["yaw_inertia"],
                              "com_offset": 0.06, "wheel_radius": 0.095, "track": 1.05 * true["track"],
                              "friction": 2.0 * true["friction"]},
                "carlike": {"mass": 0.75 * true["mass"], "yaw_inertia": 1.3 * true["yaw_inertia"],
                            "com_offset": 0.15, "wheel_radius": 1.04 * true["wheel_radius"],
                            "track": 0.95 * true["track"], "wheelbase": 0.34, "friction": true["friction"]}}[name]
    assert got == pytest.approx(expected, rel=1e-9)
    np.testing.assert_array_equal(model.body_mass, masses)  # the plant's model is untouched
    assert robot.model_parameters() == true


@pytest.mark.parametrize("change, key", [({"mass": 1.3}, "mass"), ({"yaw_inertia": 0.7}, "yaw_inertia"),
                                         ({"com_offset": {"value": 0.0}}, "com_offset")])
def test_each_parameter_changes_alone(change, key):
    world = _world("diffdrive")
    true = world.robot.model_parameters()
    _, wrong = world.robot.perturbed(world.model, ModelError.model_validate(change))
    got = wrong.model_parameters()
    for name, value in true.items():
        if name != key:
            assert got[name] == pytest.approx(value, rel=1e-9), name
    assert got[key] != pytest.approx(true[key], rel=1e-3)


@pytest.mark.parametrize("name", ["diffdrive", "carlike"])
def test_perturbed_mjcf_and_perturbed_closed_form_agree(name):
    """The perturbed MjModel copy and the closed form with the perturbed parameters give one model."""
    world = _world(name)
    robot, model, data = world.robot, world.model, world.data
    wrong_model, wrong = robot.perturbed(model, ModelError.model_validate(ERRORS[name]))
    wrong_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    wrong_data = mujoco.MjData(wrong_model)
    rng = np.random.default_rng(3)
    for _ in range(10):
        robot.set_pose(data, Pose(*rng.uniform(-2, 2, 2), rng.uniform(-3, 3)))
        twist = Twist(rng.uniform(-1, 1), rng.uniform(-1, 1) if name == "diffdrive" else 0.0)
        if name == "carlike":
            robot.set_steering(data, rng.uniform(-0.3, 0.3))
        robot.set_twist(data, twist)
        nu = robot.pseudo_velocity(data, robot.twist(data))
        # the state as the model sees it: its own S (wrong wheel radius and track) maps nu to qvel
        wrong_data.qpos[:] = data.qpos
        mujoco.mj_kinematics(wrong_model, wrong_data)
        wrong_data.qvel[:] = wrong.velocity_map(wrong_data) @ nu
        mujoco.mj_forward(wrong_model, wrong_data)
        M_mj, bias_mj, B_mj = reduced_dynamics_mjcf(wrong_model, wrong_data, wrong, nu)
        M_an, bias_an, B_an = wrong.reduced_model(wrong_data, nu)
        np.testing.assert_allclose(M_an, M_mj, rtol=1e-5, atol=1e-6 * np.abs(M_mj).max())
        np.testing.assert_allclose(B_an, B_mj, rtol=1e-9, atol=1e-12)
        if name == "diffdrive":  # the car's closed form leaves out its Coriolis terms (documented)
            np.testing.assert_allclose(bias_an, bias_mj, rtol=1e-5, atol=1e-6 * np.abs(bias_mj).max())
        true_M, _, _ = reduced_dynamics_mjcf(model, data, robot, nu)
        assert not np.allclose(true_M, M_mj, rtol=1e-3)  # and it differs from the truth


def test_unit_factors_give_the_true_torques():
    """model_error with every factor 1 evaluates the copy: the same torques as no model error."""
    world = _world("diffdrive")
    robot, model, data = world.robot, world.model, world.data
    robot.set_twist(data, Twist(0.4, 0.9))
    mujoco.mj_forward(model, data)
    loops = [ComputedTorque(ComputedTorqueParams()),
             ComputedTorque(ComputedTorqueParams(model_error=ModelError(mass=1.0, track=1.0, wheel_radius=1.0)))]
    out = []
    for loop in loops:
        loop.reset(model, data, robot)
        out.append(loop.inputs(Twist(0.5, 1.0), Twist(0.2, -0.3), robot.twist(data), robot.pose(data)))
    np.testing.assert_allclose(out[1], out[0], rtol=1e-9, atol=1e-12)
    wrong = ComputedTorque(ComputedTorqueParams(model_error=ModelError(mass=1.3)))
    wrong.reset(model, data, robot)
    tau = wrong.inputs(Twist(0.5, 1.0), Twist(0.2, -0.3), robot.twist(data), robot.pose(data))
    assert np.abs(tau - out[0]).max() > 0.01


def test_empty_model_error_is_no_model_error():
    loop = ComputedTorque(ComputedTorqueParams(model_error=ModelError()))
    world = _world("diffdrive")
    loop.reset(world.model, world.data, world.robot)
    assert loop._model_model is world.model


@pytest.mark.parametrize("bad, where", [
    ({"mass": -1.0}, "mass"), ({"mass": {"factor": 0}}, "factor"), ({"masss": 1.2}, "masss"),
    ({"wheel_radius": {"value": -0.1}}, "wheel_radius"),
])
def test_bad_model_error_names_the_key(bad, where):
    raw = {**SCENARIO, "inner_loop": {"type": "computed_torque", "model_error": bad}}
    with pytest.raises(ScenarioError) as err:
        wmrsim.load_scenario(raw)
    assert "inner_loop.model_error" in str(err.value) and where in str(err.value)


def test_a_diff_drive_has_no_wheelbase_to_get_wrong(tmp_path, capsys):
    world = _world("diffdrive")
    with pytest.raises(ValueError, match="no wheelbase"):
        world.robot.perturbed(world.model, ModelError(wheelbase=1.1))
    # refused when the scenario loads (exit 2, the key named), not in the middle of a run
    from wmrsim.cli import main

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({**SCENARIO, "inner_loop": {"type": "computed_torque",
                                                               "model_error": {"wheelbase": 1.1}}}))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "inner_loop" in err and "no wheelbase" in err and str(path) in err


SCENARIO = {
    "name": "model-error", "description": "", "robot": "diffdrive", "duration": 4.0, "timestep": 0.001,
    "control_period": 0.01, "start": [[1.0, 0.5, 0.0]], "task": {"type": "pose", "goal": [0.0, 0.0, 0.0]},
    "controller": {"type": "polar_pose", "k_rho": 3.0, "k_alpha": 8.0, "k_beta": -1.5},
    "limits": {"v_max": 0.5, "omega_max": 1.5},
}


def test_model_error_slows_velocity_tracking_in_closed_loop():
    """A 30% lighter model with low gains tracks v_c worse than the true model: the error is real."""
    def run(inner):
        return wmrsim.run(wmrsim.load_scenario({**SCENARIO, "inner_loop": inner})).metrics

    true = run({"type": "computed_torque", "k_v": 5.0, "k_omega": 5.0})
    wrong = run({"type": "computed_torque", "k_v": 5.0, "k_omega": 5.0,
                 "model_error": {"mass": 0.7, "yaw_inertia": 0.7}})
    assert wrong["rms_v_tracking_error"] > 3.0 * true["rms_v_tracking_error"]
    assert wrong["rms_omega_tracking_error"] > 3.0 * true["rms_omega_tracking_error"]
