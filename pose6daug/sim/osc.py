"""``env.step`` for the project's robosuite environments, as far as the physics goes, without robosuite's per-step
overhead: for replays and rollouts, where stepping the scene was most of the time.

robosuite runs its operational-space arm controller (OSC_POSE) at every physics step through some thirty Python
calls (``controllers/parts/arm/osc.py: run_controller`` and the ``update`` before it: site and Jacobian lookups by
name, property chains, copies), updates every observable at every physics step and builds an observation dictionary
at every control step.  :class:`LeanArm` computes the same torque with the same operations in the same order
(robosuite's own numba functions ``opspace_matrices``, ``orientation_error`` and ``nullspace_torques``, the same
numpy calls on arrays of the same shapes), so its floats are robosuite's bit for bit; :func:`env_step` steps MuJoCo
with it and leaves the observables and rewards out.  ``tests/test_replay.py`` holds it to ``env.step``.
"""

from __future__ import annotations

import numpy as np


class LeanArm:
    """The control of a robosuite environment's single fixed-base arm (OSC_POSE: fixed impedance, delta commands in
    the base frame, position and orientation uncoupled, no interpolation) and its gripper, as ``env.step`` applies
    it: :meth:`command` once per control step (robosuite's own goal and gripper mapping), :meth:`torques` before
    each physics step.  :meth:`supported` says whether an environment's controller is this one."""

    def __init__(self, env):
        import mujoco
        from robosuite.utils.control_utils import nullspace_torques, opspace_matrices, orientation_error

        self._opspace, self._ori_error, self._nullspace = opspace_matrices, orientation_error, nullspace_torques
        self._jac_site, self._full_m = mujoco.mj_jacSite, mujoco.mj_fullM  # bound once: called every physics step
        self.m, self.d = env.sim.model._model, env.sim.data._data
        self.robot = robot = env.robots[0]
        self.arm = arm = robot.part_controllers["right"]
        self.composite = robot.composite_controller
        self.site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, arm.ref_name)
        center = f"{arm.naming_prefix}{arm.part_name}_center"
        self.center = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, center)
        self.qpos, self.qvel = np.asarray(arm.qpos_index), np.asarray(arm.qvel_index)
        self.actuators = np.asarray(robot._ref_actuators_indexes_dict["right"])
        self.lo, self.hi = (
            self.m.actuator_ctrlrange[self.actuators, 0],
            self.m.actuator_ctrlrange[self.actuators, 1],
        )
        self.others = {p: on for p, on in robot._enabled_parts.items() if p != "right"}
        nv = self.m.nv
        self._jacp, self._jacr = np.zeros((3, nv)), np.zeros((3, nv))
        self._cjacp, self._cjacr = np.zeros((3, nv)), np.zeros((3, nv))
        self._M = np.ndarray(shape=(nv, nv), dtype=np.float64, order="C")
        self._commanded = self._stale = False

    @staticmethod
    def supported(env) -> bool:
        from robosuite.controllers.parts.arm.osc import OperationalSpaceController
        from robosuite.robots.fixed_base_robot import FixedBaseRobot

        if len(env.robots) != 1 or not isinstance(env.robots[0], FixedBaseRobot) or not env.lite_physics:
            return False
        parts = env.robots[0].part_controllers
        arm = parts.get("right")
        return (
            isinstance(arm, OperationalSpaceController)
            and set(parts) == {"right", "right_gripper"}
            and (arm.impedance_mode, arm.input_type, arm.input_ref_frame) == ("fixed", "delta", "base")
            and arm.use_ori
            and arm.uncoupling
            and arm.interpolator_pos is None
            and arm.interpolator_ori is None
        )

    def command(self, action: np.ndarray) -> None:
        """A control step's command, after the physics step's first half (where ``robot.control`` sets it): the
        arm's goal, and the other parts' (the gripper's) actuators, clipped as ``robot.control`` clips them."""
        arm = self.arm
        self.composite.update_state()
        if self._commanded:
            arm.new_update = True  # set by robosuite's run_controller, which ran at the physics steps before
        # right after a reset robosuite's controller still holds the state it read there, and its first torque
        # comes from it (Controller.update refreshes only after a run_controller)
        self._stale, self._commanded = not arm.new_update, True
        self.composite.set_goal(action)
        self.goal_pos = arm.origin_pos + np.dot(arm.origin_ori, arm.goal_pos)
        self.goal_ori = np.dot(arm.origin_ori, arm.goal_ori)
        for part, applied in self.composite.run_controller(self.others).items():
            idx = self.robot._ref_actuators_indexes_dict[part]
            self.d.ctrl[idx] = np.clip(
                applied, self.m.actuator_ctrlrange[idx, 0], self.m.actuator_ctrlrange[idx, 1]
            )

    def _state(self):
        """What robosuite's ``Controller.update`` reads: the site's pose, velocity and Jacobians at the arm's
        joints, the arm's mass matrix and joints; the controller's own copy where it would not read anew."""
        arm = self.arm
        if self._stale:
            self._stale = False
            return (arm.ref_pos, arm.ref_ori_mat, arm.ref_pos_vel, arm.ref_ori_vel, arm.J_pos, arm.J_ori,
                    arm.J_full, arm.mass_matrix, arm.joint_pos, arm.joint_vel)  # fmt: skip
        m, d, v, jacp, jacr = self.m, self.d, self.qvel, self._jacp, self._jacr
        self._jac_site(m, d, jacp, jacr, self.site)
        self._full_m(m, self._M, d.qM)
        J_pos, J_ori = (
            np.ascontiguousarray(jacp[:, v]),
            np.ascontiguousarray(jacr[:, v]),
        )  # as robosuite stores them
        return (np.array(d.site_xpos[self.site]), np.array(d.site_xmat[self.site].reshape([3, 3])),
                np.dot(jacp, d.qvel), np.dot(jacr, d.qvel), J_pos, J_ori, np.vstack([J_pos, J_ori]),
                self._M[v, :][:, v], np.array(d.qpos[self.qpos]), np.array(d.qvel[v]))  # fmt: skip

    def torques(self) -> None:
        """The arm's actuators for the coming physics step: robosuite's ``run_controller``, operation for
        operation, from the state after the step's first half."""
        m, d, arm, v, cjacp, cjacr = self.m, self.d, self.arm, self.qvel, self._cjacp, self._cjacr
        ref_pos, ref_ori, ref_vp, ref_vr, J_pos, J_ori, J_full, M, q, qd = self._state()
        self._jac_site(m, d, cjacp, cjacr, self.center)
        ori_error = self._ori_error(self.goal_ori, ref_ori)
        position_error = self.goal_pos - ref_pos
        vel_pos_error = -(ref_vp - np.dot(cjacp, d.qvel))
        desired_force = np.multiply(position_error, arm.kp[0:3]) + np.multiply(vel_pos_error, arm.kd[0:3])
        vel_ori_error = -(ref_vr - np.dot(cjacr, d.qvel))
        desired_torque = np.multiply(ori_error, arm.kp[3:6]) + np.multiply(vel_ori_error, arm.kd[3:6])
        _, lambda_pos, lambda_ori, nullspace = self._opspace(M, J_full, J_pos, J_ori)
        wrench = np.concatenate([np.dot(lambda_pos, desired_force), np.dot(lambda_ori, desired_torque)])
        torques = np.dot(J_full.T, wrench) + d.qfrc_bias[v]
        torques += self._nullspace(M, nullspace, arm.initial_joint, q, qd)
        d.ctrl[self.actuators] = np.minimum(np.maximum(torques, self.lo), self.hi)  # np.clip's values, sooner


def env_step(env):
    """A function ``step(action)`` that advances ``env`` as ``env.step(action)`` does, as far as the physics goes,
    with :class:`LeanArm` where :meth:`LeanArm.supported` (else it is ``env.step`` itself).  It keeps no
    observables, rewards or robosuite's step counters.  robosuite makes new controllers at every ``env.reset()``:
    make a new one after each."""
    import mujoco

    if not LeanArm.supported(env):
        return env.step
    arm, m, d = LeanArm(env), env.sim.model._model, env.sim.data._data
    substeps = int(env.control_timestep / env.model_timestep)  # as env.step counts them

    def step(action) -> None:
        for k in range(substeps):
            mujoco.mj_step1(m, d)
            if k == 0:
                arm.command(np.asarray(action))
            arm.torques()
            mujoco.mj_step2(m, d)

    return step
