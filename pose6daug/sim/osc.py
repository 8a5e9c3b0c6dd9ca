"""robosuite's operational-space arm controller as one compiled function, for replays that step MuJoCo directly.

robosuite computes its OSC_POSE torque (``controllers/parts/arm/osc.py: run_controller``, with
``utils/control_utils.py``) through some thirty Python calls at every physics step, and a replay of an episode spends
most of its time there (about 6 of 7 CPU seconds).  :func:`osc_torques` is the same math, fixed impedance and position
and orientation uncoupled, in one numba kernel of the state that MuJoCo gives; :class:`CompiledArm` keeps robosuite's
controller for what happens once per control step (the goal from the command, the gripper's mapping) and runs the
kernel at every physics step.  ``tests/test_replay.py`` checks its torques against robosuite's own.
"""

from __future__ import annotations

import numba
import numpy as np

NULLSPACE_KP = 10.0  # robosuite's nullspace_torques(joint_kp=10)


@numba.njit(cache=True)
def osc_torques(kp, kd, goal_pos, goal_ori, pos, ori, vel, base_vel, J, M, bias, q_init, q, qd, lo, hi):
    """The arm's clipped joint torques ``(n,)``: robosuite's OSC_POSE (uncoupled, fixed impedance) towards the world
    goal ``goal_pos (3,)``, ``goal_ori (3, 3)``, from the controlled site's ``pos (3,)``, ``ori (3, 3)``, velocity
    ``vel (6,)`` (linear, angular) and the base's ``base_vel (6,)``; ``J (6, n)`` the site's Jacobian at the arm's
    joints, ``M (n, n)`` their mass matrix, ``bias (n,)`` MuJoCo's ``qfrc_bias``, ``q_init`` the nullspace's posture,
    ``q``, ``qd`` the joints' state, ``lo``, ``hi`` the actuators' limits."""
    # orientation_error(desired, current)
    ori_error = 0.5 * (
        np.cross(ori[:, 0], goal_ori[:, 0])
        + np.cross(ori[:, 1], goal_ori[:, 1])
        + np.cross(ori[:, 2], goal_ori[:, 2])
    )
    force = (goal_pos - pos) * kp[:3] - (vel[:3] - base_vel[:3]) * kd[:3]
    torque = ori_error * kp[3:] - (vel[3:] - base_vel[3:]) * kd[3:]
    # opspace_matrices(mass_matrix, J_full, J_pos, J_ori)
    M_inv = np.linalg.inv(M)
    J_pos, J_ori = J[:3].copy(), J[3:].copy()
    lambda_full = np.linalg.pinv(J @ M_inv @ J.T)
    lambda_pos = np.linalg.pinv(J_pos @ M_inv @ J_pos.T)
    lambda_ori = np.linalg.pinv(J_ori @ M_inv @ J_ori.T)
    J_bar = (M_inv @ J.T) @ lambda_full
    nullspace = np.eye(J.shape[1]) - J_bar @ J
    wrench = np.concatenate((lambda_pos @ force, lambda_ori @ torque))
    out = J.T @ wrench + bias
    # nullspace_torques(mass_matrix, nullspace_matrix, initial_joint, joint_pos, joint_vel)
    posture = M @ (NULLSPACE_KP * (q_init - q) - 2.0 * np.sqrt(NULLSPACE_KP) * qd)
    out = out + nullspace.T @ posture
    return np.minimum(np.maximum(out, lo), hi)


@numba.njit(cache=True)
def osc_step(kp, kd, goal_pos, goal_ori, site_xpos, site_xmat, jac, base_jac, M_full, qpos, qvel, qfrc_bias,
             qpos_index, qvel_index, q_init, lo, hi):  # fmt: skip
    """:func:`osc_torques` from MuJoCo's arrays as they are (the site's ``site_xpos (3,)``, ``site_xmat (9,)``, its
    and the base's Jacobians ``(6, nv)``, the full mass matrix ``(nv, nv)``, ``qpos``, ``qvel``, ``qfrc_bias``), the
    arm's joints picked by ``qpos_index``, ``qvel_index``: one call per physics step."""
    n = len(qvel_index)
    J = np.empty((6, n))
    M = np.empty((n, n))
    for j in range(n):
        J[:, j] = jac[:, qvel_index[j]]
        for i in range(n):
            M[i, j] = M_full[qvel_index[i], qvel_index[j]]
    q, qd, bias = qpos[qpos_index], qvel[qvel_index], qfrc_bias[qvel_index]
    return osc_torques(kp, kd, goal_pos, goal_ori, site_xpos, site_xmat.reshape(3, 3), jac @ qvel, base_jac @ qvel,
                       J, M, bias, q_init, q, qd, lo, hi)  # fmt: skip


def warm() -> None:
    """Compile (or load from numba's cache) the kernels now: before any OpenGL context (pose6daug.sim.jit)."""
    nv, n = 9, 7
    eye, v3, v6 = np.eye(3), np.zeros(3), np.zeros(6)
    idx, vn = np.arange(n), np.zeros(n)
    jac = np.hstack([np.eye(6), np.zeros((6, nv - 6))])
    osc_step(v6 + 1, v6 + 1, v3, eye, v3, eye.ravel(), jac, jac, np.eye(nv), np.zeros(nv), np.zeros(nv),
             np.zeros(nv), idx, idx, vn, vn - 1, vn + 1)  # fmt: skip


class CompiledArm:
    """The control of a robosuite environment's single fixed-base arm with an OSC_POSE controller and a gripper, as
    ``env.step`` applies it, with :func:`osc_torques` at every physics step: :meth:`command` once per control step
    (robosuite's own goal and gripper mapping), then :meth:`torques` before each physics step.
    :func:`supported` says whether an environment's controller is the one the kernel implements."""

    def __init__(self, env):
        import mujoco

        self.env, self.m, self.d = env, env.sim.model._model, env.sim.data._data
        self.robot = robot = env.robots[0]
        self.arm = robot.part_controllers["right"]
        self.composite = robot.composite_controller
        self.site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, self.arm.ref_name)
        base = f"{self.arm.naming_prefix}{self.arm.part_name}_center"
        self.base_site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, base)
        self.qpos, self.qvel = (np.asarray(i, np.int64) for i in (self.arm.qpos_index, self.arm.qvel_index))
        self.actuators = np.asarray(robot._ref_actuators_indexes_dict["right"])
        self.lo, self.hi = self.m.actuator_ctrlrange[self.actuators].T.copy()
        self.others = {p: on for p, on in robot._enabled_parts.items() if p != "right"}
        self._jac = np.zeros((6, self.m.nv))
        self._base_jac = np.zeros((6, self.m.nv))
        self._M = np.zeros((self.m.nv, self.m.nv))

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
        """A control step's command (after the physics step's first half, as robosuite sets it): the arm's goal in
        the world, and the other parts' (the gripper's) actuators, each clipped as ``robot.control`` clips."""
        arm = self.arm
        self.composite.update_state()
        arm.new_update = True  # robosuite's own run_controller would have set it: the goal reads the state now
        self.composite.set_goal(action)
        self.goal_pos = arm.origin_pos + arm.origin_ori @ arm.goal_pos
        self.goal_ori = arm.origin_ori @ arm.goal_ori
        self.q_init = np.asarray(arm.initial_joint, np.float64)
        self.kp, self.kd = np.asarray(arm.kp, np.float64), np.asarray(arm.kd, np.float64)
        for part, applied in self.composite.run_controller(self.others).items():
            idx = self.robot._ref_actuators_indexes_dict[part]
            self.d.ctrl[idx] = np.clip(applied, *self.m.actuator_ctrlrange[idx].T)

    def torques(self) -> None:
        """The arm's actuators for the coming physics step, from the state after its first half."""
        import mujoco

        m, d, jac, base_jac = self.m, self.d, self._jac, self._base_jac
        mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self.site)
        mujoco.mj_jacSite(m, d, base_jac[:3], base_jac[3:], self.base_site)
        mujoco.mj_fullM(m, self._M, d.qM)
        d.ctrl[self.actuators] = osc_step(
            self.kp, self.kd, self.goal_pos, self.goal_ori, d.site_xpos[self.site], d.site_xmat[self.site], jac,
            base_jac, self._M, d.qpos, d.qvel, d.qfrc_bias, self.qpos, self.qvel, self.q_init, self.lo, self.hi,
        )  # fmt: skip


def env_step(env):
    """A function ``step(action)`` that advances ``env`` as ``env.step(action)`` does, as far as the physics goes, with
    the arm's torque from :func:`osc_torques` at every physics step where :meth:`CompiledArm.supported` (else
    ``env.step`` itself).  It keeps no observables, rewards or robosuite's step counters.  robosuite makes new
    controllers at every ``env.reset()``: make a new one after each."""
    import mujoco

    if not CompiledArm.supported(env):
        return env.step
    arm, m, d = CompiledArm(env), env.sim.model._model, env.sim.data._data
    substeps = int(round(env.control_timestep / env.model_timestep))

    def step(action) -> None:
        for k in range(substeps):
            mujoco.mj_step1(m, d)
            if k == 0:
                arm.command(np.asarray(action, np.float64))
            arm.torques()
            mujoco.mj_step2(m, d)

    return step
