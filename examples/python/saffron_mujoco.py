"""A Saffron model in MuJoCo, and the state conversion between the two.

MuJoCo's URDF compiler loads the same URDF (collision geometry only, fixed-joint links kept as
their own bodies, inertias exactly as written), a free joint is added to the root link, and
:class:`StateMap` converts states and mass matrices:

- configuration: Saffron ``q = [x, y, z, qx, qy, qz, qw, joints in Saffron's order]``,
  MuJoCo ``qpos = [x, y, z, qw, qx, qy, qz, joints in MuJoCo's body order]``;
- velocity: Saffron ``v = [Rᵀ ṗ, ω_base, q̇_joints]`` (the base's linear and angular velocity
  in the base frame, Pinocchio's convention), MuJoCo ``qvel = [ṗ (world), ω_base (base
  frame), q̇_joints]``, so ``qvel = T v`` with ``T = diag(R, I₃, P)``, ``R`` the base
  rotation and ``P`` the joint permutation;
- mass matrix: the kinetic energy is the same, so ``M_saffron = Tᵀ M_mujoco T``.

MuJoCo is not a dependency of Saffron; ``pip install mujoco`` for this module.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import mujoco
import numpy as np

import saffron

#: What is injected into the URDF for MuJoCo's compiler: no visuals, every link its own body
#: (the sole, hand and head frames stay bodies), inertias as written (no balancing, none
#: inferred from geometry).
COMPILER = (
    '<mujoco><compiler discardvisual="true" fusestatic="{fuse}" '
    'balanceinertia="false" inertiafromgeom="false"/></mujoco>'
)

#: Bounds of the capsules fitted to links without geometry, as in Saffron's rapier backend
#: (``saffron_sim::rapier::link_shapes``).
CAPSULE_RADIUS_MIN = 0.01
CAPSULE_RADIUS_MAX = 0.1
CAPSULE_MIN_SEGMENT = 0.01


def urdf_spec(urdf: Path, fuse_static: bool = False) -> mujoco.MjSpec:
    """MuJoCo's spec of ``urdf`` with a free joint (named ``root``) on its root link.
    ``fuse_static``: merge links on fixed joints into their parents, as Saffron's model does
    (for simulation; the mass matrix is the same either way)."""
    text = Path(urdf).read_text()
    text = re.sub(
        r'(<mesh\b[^>]*\bfilename=")([^"]+)(")',
        lambda m: m.group(1) + resolve_mesh(m.group(2), Path(urdf).parent) + m.group(3),
        text,
    )
    compiler = COMPILER.format(fuse="true" if fuse_static else "false")
    text, n = re.subn(r"(<robot\b[^>]*>)", lambda m: m.group(1) + compiler, text, count=1)
    if n != 1:
        raise ValueError(f"{urdf}: no <robot> element")
    spec = mujoco.MjSpec.from_string(text)
    spec.meshdir = str(Path(urdf).parent)
    root = spec.worldbody.first_body()
    root.add_freejoint(name="root")
    return spec


def resolve_mesh(filename: str, urdf_dir: Path) -> str:
    """The file a URDF mesh ``filename`` names, as Saffron's rapier backend finds it
    (``saffron_sim::rapier::resolve_mesh_path``, without a package path): for
    ``package://pkg/rest``, ``rest`` and each of its tails relative to the URDF's directory and
    to its parent; a ``file://`` or plain path as given (relative to the URDF's directory).
    Unresolved names are returned as written (MuJoCo then names the missing file)."""
    if filename.startswith("package://"):
        rest = Path(filename[len("package://"):]).parts[1:]
        for base in (urdf_dir, urdf_dir.parent):
            for k in range(len(rest)):
                candidate = base.joinpath(*rest[k:])
                if candidate.is_file():
                    return str(candidate.resolve())
        return filename
    path = Path(filename[len("file://"):] if filename.startswith("file://") else filename)
    return str(path if path.is_absolute() else (urdf_dir / path).resolve())


def quat_xyzw_to_matrix(quat: Sequence[float]) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``[x, y, z, w]``."""
    x, y, z, w = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


class StateMap:
    """Index maps between a Saffron free-flyer model and a MuJoCo model of the same URDF
    (joints matched by name)."""

    def __init__(self, model: saffron.Model, mj: mujoco.MjModel) -> None:
        if model.nv != mj.nv or model.nq != mj.nq:
            raise ValueError(f"nq/nv differ: Saffron {model.nq}/{model.nv}, MuJoCo {mj.nq}/{mj.nv}")
        root = model.joints[0]
        if root.type != "free-flyer" and root.nv != 6:
            raise ValueError("the Saffron model needs a free-flyer root")
        if mj.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError("the MuJoCo model's first joint must be free")
        self.nq, self.nv = model.nq, model.nv
        # Saffron coordinate index -> MuJoCo coordinate index, for the joints after the base.
        self.q_index = np.zeros(model.nq, dtype=int)
        self.v_index = np.zeros(model.nv, dtype=int)
        self.q_index[:7] = [0, 1, 2, 4, 5, 6, 3]  # [x y z qx qy qz qw] <- [x y z qw qx qy qz]
        self.v_index[:6] = np.arange(6)
        for joint in model.joints[1:]:
            j = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, joint.name)
            if j < 0:
                raise ValueError(f"MuJoCo model: no joint named '{joint.name}'")
            if joint.nq != 1 or joint.nv != 1:
                raise ValueError(f"joint '{joint.name}': only one-DoF joints are mapped")
            self.q_index[joint.idx_q] = mj.jnt_qposadr[j]
            self.v_index[joint.idx_v] = mj.jnt_dofadr[j]
        if sorted(self.v_index) != list(range(self.nv)):
            raise ValueError("the joints do not map one to one")

    def q_from_mujoco(self, qpos: np.ndarray) -> np.ndarray:
        return np.asarray(qpos, dtype=float)[self.q_index]

    def qpos_from_saffron(self, q: np.ndarray) -> np.ndarray:
        qpos = np.empty(self.nq)
        qpos[self.q_index] = q
        return qpos

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``T`` with ``qvel = T v`` at Saffron's configuration ``q``."""
        t = np.zeros((self.nv, self.nv))
        t[self.v_index, np.arange(self.nv)] = 1.0
        t[:3, :3] = quat_xyzw_to_matrix(q[3:7])
        return t

    def v_from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        q = self.q_from_mujoco(qpos)
        v = np.asarray(qvel, dtype=float)[self.v_index]
        v[:3] = quat_xyzw_to_matrix(q[3:7]).T @ np.asarray(qvel[:3], dtype=float)
        return v

    def qvel_from_saffron(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return self.velocity_map(q) @ np.asarray(v, dtype=float)

    def state_from_mujoco(self, data: mujoco.MjData) -> Tuple[np.ndarray, np.ndarray]:
        return self.q_from_mujoco(data.qpos), self.v_from_mujoco(data.qpos, data.qvel)

    def set_mujoco_state(self, data: mujoco.MjData, q: np.ndarray, v: np.ndarray) -> None:
        data.qpos[:] = self.qpos_from_saffron(q)
        data.qvel[:] = self.qvel_from_saffron(q, v)

    def forces_to_mujoco(self, tau: np.ndarray) -> np.ndarray:
        """Saffron generalized forces (nv, dual of ``v``) as MuJoCo's ``qfrc`` (dual of
        ``qvel``): joint torques permuted. (The base rows are not rotated: give τ with zero
        base rows, as a controller's actuated torques are.)"""
        out = np.zeros(self.nv)
        out[self.v_index] = tau
        if np.any(tau[:6] != 0.0):
            raise ValueError("base generalized forces are not mapped")
        return out

    def mass_matrix_to_saffron(self, q: np.ndarray, m_mujoco: np.ndarray) -> np.ndarray:
        t = self.velocity_map(q)
        return t.T @ m_mujoco @ t


def full_mass_matrix(mj: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's dense joint-space inertia at ``data.qpos`` (``mj_fullM`` after ``mj_forward``'s
    position stages)."""
    mujoco.mj_fwdPosition(mj, data)
    m = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, data, m)
    return m


def fitted_capsules(mj: mujoco.MjModel, body: int) -> List[Tuple[np.ndarray, np.ndarray, float, float]]:
    """The capsules Saffron's rapier backend fits to a body with mass and no geometry, as
    ``(centre, axis, radius, half_height)`` in the body frame (``half_height`` of the
    cylinder part), from MuJoCo's compiled inertia of the body (fused with its static
    children, as Saffron merges links on fixed joints) and its child bodies' origins:
    one capsule from the origin to each child at least 1 cm away, of radius
    ``√(2 aᵀ I a / m)``; a body without such a child gets one at its centre of mass along its
    axis of least moment."""
    mass = float(mj.body_mass[body])
    if not mass > 0.0:
        return []
    axes = np.zeros(9)
    mujoco.mju_quat2Mat(axes, mj.body_iquat[body])
    axes = axes.reshape(3, 3)  # columns: principal axes in the body frame
    moments = np.array(mj.body_inertia[body], dtype=float)
    rotational = axes @ np.diag(moments) @ axes.T

    def radius_about(a):
        r = math.sqrt(max(2.0 * a @ rotational @ a, 0.0) / mass)
        return min(max(r, CAPSULE_RADIUS_MIN), CAPSULE_RADIUS_MAX)

    children = [
        np.array(mj.body_pos[c], dtype=float)
        for c in range(mj.nbody)
        if c != body and mj.body_parentid[c] == body
    ]
    segments = [p for p in children if np.linalg.norm(p) >= CAPSULE_MIN_SEGMENT]
    if segments:
        out = []
        for p in segments:
            length = float(np.linalg.norm(p))
            axis = p / length
            out.append((0.5 * p, axis, radius_about(axis), 0.5 * length))
        return out
    least = int(np.argmin(moments))
    axis = axes[:, least]
    m = np.maximum(moments, 0.0)
    transverse = 0.5 * (m.sum() - m[least])
    radius = min(max(math.sqrt(2.0 * m[least] / mass), CAPSULE_RADIUS_MIN), CAPSULE_RADIUS_MAX)
    length = math.sqrt(max(12.0 * transverse / mass - 3.0 * radius * radius, 0.0))
    com = np.array(mj.body_ipos[body], dtype=float)
    return [(com, axis, radius, max(0.5 * length - radius, 0.0))]


def load(urdf: Path, spec: Optional[mujoco.MjSpec] = None):
    """``(saffron_model, mj_model, state_map)`` of ``urdf`` (or of a spec built from it)."""
    model = saffron.Model.from_urdf(str(urdf), root="free-flyer")
    mj = (spec or urdf_spec(urdf)).compile()
    return model, mj, StateMap(model, mj)
