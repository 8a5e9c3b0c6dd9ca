import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pose6daug.core.settings import SceneParams
from pose6daug.sim.episode import simulate
from pose6daug.sim.expert import ScriptedExpert
from pose6daug.sim.scene import make_env


def _put_object(env, xyz, yaw=0.0):
    q_xyzw = Rotation.from_euler("z", yaw).as_quat()
    env.sim.data.set_joint_qpos(env.obj.joints[0], np.concatenate([xyz, np.roll(q_xyzw, 1)]))
    env.sim.forward()


@pytest.fixture(scope="module")
def env(object_dir):
    e = make_env(object_dir, seed=0)
    e.reset()
    return e


def test_success_rule_follows_robocasa(env):
    p = env.scene
    lo, hi = p.interior_lo_hi
    open_gripper = np.array([0, 0, 0, 0, 0, 0, -1.0])
    env.reset()
    assert not env.is_success()  # on the counter
    inside = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + 0.001])
    _put_object(env, inside)
    for _ in range(10):
        env.step(open_gripper)
    assert env.object_in_cabinet() and env.gripper_far() and env.is_success()
    # Half out of the opening: the bounding box leaves the interior.
    _put_object(env, np.array([lo[0] - 0.03, inside[1], lo[2] + 0.001]))
    env.step(open_gripper)
    assert not env.object_in_cabinet() and not env.is_success()


def test_same_seed_same_trajectory(object_dir):
    runs = []
    for _ in range(2):
        e = make_env(object_dir, seed=7)
        e.reset()
        ex = ScriptedExpert()
        ex.reset(e)
        traj, _ = simulate(e, ex, horizon=120)
        runs.append(traj)
    a, b = runs
    np.testing.assert_array_equal(np.stack(a["sim_state"].to_numpy()), np.stack(b["sim_state"].to_numpy()))
    np.testing.assert_array_equal(np.stack(a["action"].to_numpy()), np.stack(b["action"].to_numpy()))


def test_placement_is_seeded_and_inside_the_region(object_dir):
    p = SceneParams()
    poses = []
    for seed in (1, 1, 2):
        e = make_env(object_dir, seed=seed)
        e.reset()
        poses.append(e.T_world_obj())
    np.testing.assert_array_equal(poses[0], poses[1])
    assert not np.allclose(poses[0], poses[2])
    for T in poses:
        assert p.region_x[0] <= T[0, 3] <= p.region_x[1] and p.region_y[0] <= T[1, 3] <= p.region_y[1]
        assert abs(T[2, 3] - p.counter_height) < 0.002 and T[2, 2] > 0.999  # upright on the counter


def test_unknown_scene_key_is_named():
    with pytest.raises(ValueError, match=r"scene\.geometry: unknown keys \['cabinet_colour'\]"):
        SceneParams.from_dict({"cabinet_colour": "red"})


def test_task_progress_sees_every_stage_of_the_expert_and_none_of_a_still_robot(object_dir):
    from pose6daug.learn.rollout import TaskProgress

    env = make_env(object_dir, seed=5)
    env.reset()
    expert = ScriptedExpert()
    expert.reset(env)
    progress, grasp_steps = TaskProgress(env), 0
    for _ in range(600):
        env.step(expert.act(env))
        progress.update(env)
        grasp_steps += env.is_grasped()
        if env.is_success():
            break
    rec = progress.record()
    assert env.is_success() and rec["grasped"] and rec["lifted"] and rec["reached_cabinet"], rec
    assert rec["max_lift_m"] > 0.05 and grasp_steps > 50  # held through the carry, not a touch
    env.reset()
    still = TaskProgress(env)
    for _ in range(50):
        env.step(np.zeros(env.action_dim))
        still.update(env)
    assert not any(still.record()[k] for k in ("grasped", "lifted", "reached_cabinet")), still.record()


def test_the_experts_grasp_of_a_bottle_counts_as_a_grasp(tmp_path):
    """The procedural bottle_0 is held with one finger's body, not its pad: the grasp test sees both fingers."""
    from pose6daug.learn.rollout import TaskProgress
    from pose6daug.objects.library import build_object, library_specs
    from pose6daug.plan.config import validate_config

    build_object(library_specs(validate_config({})["objects"])["bottle_0"], tmp_path / "bottle_0")
    env = make_env(tmp_path / "bottle_0", seed=0)
    env.reset()
    expert = ScriptedExpert()
    expert.reset(env)
    progress = TaskProgress(env)
    for _ in range(400):
        env.step(expert.act(env))
        progress.update(env)
        if env.is_success():
            break
    assert env.is_success() and progress.record()["grasped"] and progress.record()["lifted"]
