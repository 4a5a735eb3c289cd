#!/usr/bin/env python3
"""Generate Pinocchio reference fixtures for Saffron's Rust tests.

Pinocchio (PyPI package ``pin``) is used as a test oracle only.  For every robot
listed in ``ROBOTS`` this script

1. copies the URDF from the ``example-robot-data`` package into
   ``tests/fixtures/robots/<robot>/`` (byte for byte) together with a LICENSE
   note (SAFF is read from ``models/saff.urdf`` in place),
2. audits the URDF for features that matter to the Rust loader (urdf-rs 0.10),
3. loads the *repository copy* with Pinocchio (free-flyer root or fixed base,
   mimic joints as independent joints),
4. draws seeded random states and writes ``tests/fixtures/pinocchio/<robot>.json``
   with every quantity expressed in Saffron's conventions (see README.md),
5. sanity-checks the values it wrote (symmetry/positive-definiteness of M,
   rnea(aba(tau)) == tau, finite-difference checks of the frame Jacobians and
   bias accelerations, continuous-joint q conversions, ...).

Saffron vs Pinocchio layout difference: a continuous joint has ONE coordinate
(the angle) in Saffron but two, (cos, sin), in Pinocchio.  All q vectors in the
JSON use Saffron's layout; they are converted when calling Pinocchio.

Run from anywhere:  python tools/pinocchio/generate_fixtures.py
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import json
import math
import os
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

REPO = Path(__file__).resolve().parents[2]
ERD_ROBOTS = Path(md.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))

SEED = 20240611
DT = 0.01
N_STATES = 8

SOLO_LICENSE = """BSD 3-Clause License

Copyright (c) 2019, New York University and Max Planck Gesellshaft.
All rights reserved.

Redistribution and use in source and binary forms, with or without
modification, are permitted provided that the following conditions are met:

1. Redistributions of source code must retain the above copyright notice, this
   list of conditions and the following disclaimer.

2. Redistributions in binary form must reproduce the above copyright notice,
   this list of conditions and the following disclaimer in the documentation
   and/or other materials provided with the distribution.

3. Neither the name of the copyright holder nor the names of its
   contributors may be used to endorse or promote products derived from
   this software without specific prior written permission.

THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE
DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE
FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL
DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR
SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER
CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY,
OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE
OF THIS SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
"""

UNITREE_LICENSE = """BSD 3-Clause License

Copyright (c) 2016-2022 HangZhou YuShu TECHNOLOGY CO.,LTD. ("Unitree Robotics")
All rights reserved.

Redistribution and use in source and binary forms, with or without
modification, are permitted provided that the following conditions are met:

* Redistributions of source code must retain the above copyright notice, this
  list of conditions and the following disclaimer.

* Redistributions in binary form must reproduce the above copyright notice,
  this list of conditions and the following disclaimer in the documentation
  and/or other materials provided with the distribution.

* Neither the name of the copyright holder nor the names of its
  contributors may be used to endorse or promote products derived from
  this software without specific prior written permission.

THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE
DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE
FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL
DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR
SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER
CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY,
OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE
OF THIS SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
"""

# The BSD license header carried by pr2_description's own sources
# (pr2_common/pr2_description/test/test_urdf.cpp).
WILLOW_GARAGE_BSD = """Software License Agreement (BSD License)

Copyright (c) 2008, Willow Garage, Inc.
All rights reserved.

Redistribution and use in source and binary forms, with or without
modification, are permitted provided that the following conditions
are met:

  * Redistributions of source code must retain the above copyright
    notice, this list of conditions and the following disclaimer.
  * Redistributions in binary form must reproduce the above
    copyright notice, this list of conditions and the following
    disclaimer in the documentation and/or other materials provided
    with the distribution.
  * Neither the name of the Willow Garage nor the names of its
    contributors may be used to endorse or promote products derived
    from this software without specific prior written permission.

THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS
"AS IS" AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT
LIMITED TO, THE IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS
FOR A PARTICULAR PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE
COPYRIGHT OWNER OR CONTRIBUTORS BE LIABLE FOR ANY DIRECT, INDIRECT,
INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING,
BUT NOT LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR SERVICES;
LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER
CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT
LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN
ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
POSSIBILITY OF SUCH DAMAGE.
"""

# franka_ros's NOTICE file (Apache-2.0 section 4(d) asks redistributors to keep it).
FRANKA_NOTICE = """franka_ros

Copyright 2023 Franka Robotics GmbH

Licensed under the Apache License, Version 2.0 (the "License");
you may not use this file except in compliance with the License.
You may obtain a copy of the License at

    http://www.apache.org/licenses/LICENSE-2.0

Unless required by applicable law or agreed to in writing, software
distributed under the License is distributed on an "AS IS" BASIS,
WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
See the License for the specific language governing permissions and
limitations under the License.
"""

# name, source URDF (relative to example-robot-data's robots/ dir, or None for an
# in-repo file), repo path of the URDF, root type, license info.
#
# `seed` is the second word of the robot's RNG seed [SEED, seed]; it is fixed per robot
# (not the list position) so that adding/removing a robot leaves the other fixtures
# byte-identical.  Seed 0 belonged to Talos (talos_data/robots/talos_full_v2.urdf,
# free-flyer), removed because that URDF's own header licenses it under CC BY-NC-ND 3.0,
# which cannot be redistributed in this Apache-2.0 repository.  Do not reuse seed 0.
ROBOTS = [
    dict(
        # Unitree G1, 29-DoF body (rev 1.0) + two 7-DoF Dex3-1 hands: nv = 6 + 43 = 49.
        name="humanoid",
        src="g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf",
        root="free-flyer",
        seed=6,
        license=dict(
            spdx="BSD-3-Clause",
            upstream="https://github.com/unitreerobotics/unitree_ros/tree/master/robots/g1_description",
            text_from=None,
            text_inline=UNITREE_LICENSE,
            text_note=(
                "example-robot-data ships no license file for this robot; its robots/g1_description/README.md\n"
                "and package.xml declare BSD-3-Clause (upstream g1_description/package.xml says 'BSD').  The\n"
                "text below is Unitree Robotics' BSD-3-Clause license as distributed with the unitree_ros G1\n"
                "descriptions (e.g. by newton-physics/newton-assets unitree_g1/LICENSE; MuJoCo Menagerie's\n"
                "unitree_g1, derived from the same files, is likewise BSD-3-Clause).\n"
            ),
        ),
    ),
    dict(
        name="anymal_c",
        src="anymal_c_simple_description/urdf/anymal.urdf",
        root="free-flyer",
        seed=1,
        license=dict(
            spdx="BSD-3-Clause",
            upstream="https://github.com/ANYbotics/anymal_c_simple_description",
            text_from="anymal_c_simple_description/LICENSE",
        ),
    ),
    dict(
        name="solo12",
        src="solo_description/robots/solo12.urdf",
        root="free-flyer",
        seed=2,
        license=dict(
            spdx="BSD-3-Clause",
            upstream="https://github.com/open-dynamic-robot-initiative/robot_properties_solo",
            text_from=None,
            text_inline=SOLO_LICENSE,
            text_note=(
                "example-robot-data ships no license file for this robot; the text below is the upstream\n"
                "repository's license.txt.\n"
            ),
        ),
    ),
    dict(
        name="panda",
        src="panda_description/urdf/panda.urdf",
        root="fixed",
        seed=3,
        license=dict(
            spdx="Apache-2.0",
            upstream="https://github.com/frankaemika/franka_ros/tree/noetic-devel/franka_description",
            text_from="panda_description/LICENSE",
            notice=FRANKA_NOTICE,
            notice_note="Upstream franka_ros also ships this NOTICE file:\n",
        ),
    ),
    dict(
        name="pr2",
        src="pr2_description/urdf/pr2.urdf",
        root="fixed",
        seed=4,
        license=dict(
            spdx="BSD-3-Clause (declared as 'BSD' by example-robot-data's pr2_description/README.md and by upstream pr2_description/package.xml)",
            upstream="https://github.com/PR2/pr2_common (pr2_description)",
            text_from=None,
            text_inline=WILLOW_GARAGE_BSD,
            text_note=(
                "Neither example-robot-data nor upstream pr2_description ships a license file; the package\n"
                "only declares <license>BSD</license> (authors John Hsu, Eric Berger, Austin Hendrix, Willow\n"
                "Garage).  The text below is the BSD license header carried by pr2_description's own sources\n"
                "(pr2_description/test/test_urdf.cpp).\n"
            ),
        ),
    ),
    dict(name="saff", src=None, urdf="models/saff.urdf", root="fixed", seed=5, license=None),
]

assert len({r["seed"] for r in ROBOTS}) == len(ROBOTS) and all(r["seed"] != 0 for r in ROBOTS)


# --------------------------------------------------------------------------- #
# Joint layout (Saffron) and q conversions
# --------------------------------------------------------------------------- #


def joint_type(jm) -> str:
    s = jm.shortname()
    if s == "JointModelFreeFlyer":
        return "free-flyer"
    if s in ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"):
        return "revolute"
    if s in ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"):
        return "continuous"
    if s in ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"):
        return "prismatic"
    raise ValueError(f"joint model {s} is not supported by Saffron")


SAFFRON_NQ = {"free-flyer": 7, "revolute": 1, "continuous": 1, "prismatic": 1}


def saffron_layout(model):
    """List of dicts (one per joint except universe) in Saffron's q layout."""
    joints = []
    iq = 0
    for j in range(1, model.njoints):
        jm = model.joints[j]
        t = joint_type(jm)
        nq = SAFFRON_NQ[t]
        assert jm.nv == (6 if t == "free-flyer" else 1)
        joints.append(
            dict(
                name=model.names[j],
                type=t,
                idx_q=iq,
                nq=nq,
                idx_v=jm.idx_v,
                nv=jm.nv,
                # private, stripped before writing
                _pin_idx_q=jm.idx_q,
                _pin_nq=jm.nq,
            )
        )
        iq += nq
    return joints, iq


def to_pin_q(model, joints, q_s):
    q_p = np.zeros(model.nq)
    for j in joints:
        a, b = j["idx_q"], j["_pin_idx_q"]
        if j["type"] == "continuous":
            th = q_s[a]
            q_p[b] = math.cos(th)
            q_p[b + 1] = math.sin(th)
        else:
            q_p[b : b + j["nq"]] = q_s[a : a + j["nq"]]
    return q_p


def to_saffron_q(joints, nq_s, q_p):
    q_s = np.zeros(nq_s)
    for j in joints:
        a, b = j["idx_q"], j["_pin_idx_q"]
        if j["type"] == "continuous":
            q_s[a] = math.atan2(q_p[b + 1], q_p[b])
        else:
            q_s[a : a + j["nq"]] = q_p[b : b + j["nq"]]
    return q_s


# --------------------------------------------------------------------------- #
# URDF parsing helpers (limits, mimic, audit)
# --------------------------------------------------------------------------- #


def _floats(s, default):
    if s is None:
        return list(default)
    return [float(x) for x in s.split()]


def rpy_to_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def parse_urdf(path: Path):
    root = ET.parse(path).getroot()
    links = [l for l in root.findall("link")]
    joints = [j for j in root.findall("joint")]
    return root, links, joints


def urdf_limits(joints_xml):
    lim = {}
    for j in joints_xml:
        l = j.find("limit")
        if l is None:
            lim[j.get("name")] = (None, None)
        else:
            lo = l.get("lower")
            up = l.get("upper")
            lim[j.get("name")] = (float(lo) if lo is not None else None, float(up) if up is not None else None)
    return lim


def audit_urdf(path: Path):
    """Findings relevant to the Rust URDF loader and to dynamics."""
    _, links, joints = parse_urdf(path)
    f = {
        "n_links": len(links),
        "n_joints": len(joints),
        "joint_types": {},
        "planar_or_floating_joints": [],
        "limit_without_velocity": [],
        "limit_without_effort": [],
        "limit_missing_lower_or_upper": [],  # revolute/prismatic only
        "revolute_or_prismatic_without_limit": [],
        "degenerate_limits_lower_ge_upper": [],
        "continuous_with_limit_tag": [],
        "mimic": [],
        "non_unit_or_missing_axis": [],
        "links_without_inertial": [],
        "zero_mass_with_nonzero_inertia": [],
        "positive_mass_zero_inertia": [],
        "non_psd_inertia": [],
        "singular_nonzero_inertia": [],  # PSD but rank-deficient
        "inertia_violating_triangle_inequality": [],
        "inertial_origin_with_rotation": [],
        "multiple_inertial_or_missing_mass": [],
        "zero_mass_links_on_moving_joints_leaf": [],
        "massless_links_count": 0,  # no <inertial> or mass 0
    }
    child_of = {}
    for j in joints:
        t = j.get("type")
        name = j.get("name")
        f["joint_types"][t] = f["joint_types"].get(t, 0) + 1
        child_of[j.find("child").get("link")] = j
        if t in ("planar", "floating"):
            f["planar_or_floating_joints"].append(f"{name} ({t})")
        l = j.find("limit")
        if l is not None:
            if l.get("velocity") is None:
                f["limit_without_velocity"].append(name)
            if l.get("effort") is None:
                f["limit_without_effort"].append(name)
            if t in ("revolute", "prismatic"):
                if l.get("lower") is None or l.get("upper") is None:
                    f["limit_missing_lower_or_upper"].append(name)
                lo, up = float(l.get("lower", 0)), float(l.get("upper", 0))
                if not lo < up:
                    f["degenerate_limits_lower_ge_upper"].append(f"{name} [{lo}, {up}]")
            if t == "continuous":
                f["continuous_with_limit_tag"].append(name)
        elif t in ("revolute", "prismatic"):
            f["revolute_or_prismatic_without_limit"].append(name)
        m = j.find("mimic")
        if m is not None:
            f["mimic"].append(
                dict(
                    joint=name,
                    mimics=m.get("joint"),
                    multiplier=float(m.get("multiplier", 1.0)),
                    offset=float(m.get("offset", 0.0)),
                )
            )
        if t not in ("fixed", "floating", "planar"):
            ax = j.find("axis")
            if ax is None:
                f["non_unit_or_missing_axis"].append(f"{name} (no <axis>, defaults to 1 0 0)")
            else:
                a = np.array(_floats(ax.get("xyz"), (1, 0, 0)))
                if abs(np.linalg.norm(a) - 1.0) > 1e-9:
                    f["non_unit_or_missing_axis"].append(f"{name} axis={a.tolist()} |a|={np.linalg.norm(a):.6g}")
    parents = {j.find("parent").get("link") for j in joints}
    for l in links:
        name = l.get("name")
        ins = l.findall("inertial")
        if not ins:
            f["links_without_inertial"].append(name)
            f["massless_links_count"] += 1
            continue
        if len(ins) > 1 or ins[0].find("mass") is None:
            f["multiple_inertial_or_missing_mass"].append(name)
        i = ins[0]
        mass = float(i.find("mass").get("value")) if i.find("mass") is not None else 0.0
        it = i.find("inertia")
        g = (lambda k: float(it.get(k, 0.0))) if it is not None else (lambda k: 0.0)
        I = np.array(
            [
                [g("ixx"), g("ixy"), g("ixz")],
                [g("ixy"), g("iyy"), g("iyz")],
                [g("ixz"), g("iyz"), g("izz")],
            ]
        )
        o = i.find("origin")
        if o is not None and any(abs(x) > 0 for x in _floats(o.get("rpy"), (0, 0, 0))):
            f["inertial_origin_with_rotation"].append(f"{name} rpy={_floats(o.get('rpy'), (0, 0, 0))}")
        nz = np.any(I != 0.0)
        if mass == 0.0:
            f["massless_links_count"] += 1
        if mass == 0.0 and nz:
            f["zero_mass_with_nonzero_inertia"].append(name)
        if mass > 0.0 and not nz:
            f["positive_mass_zero_inertia"].append(f"{name} (m={mass})")
        ev = np.linalg.eigvalsh(I)
        if ev.min() < -1e-12 * max(1.0, abs(ev).max()):
            f["non_psd_inertia"].append(f"{name} eig={ev.tolist()}")
        elif nz:
            if ev.min() <= 1e-12 * abs(ev).max():
                f["singular_nonzero_inertia"].append(f"{name} eig={ev.tolist()}")
            a, b, c = ev
            if a + b < c * (1 - 1e-9) - 1e-15:
                f["inertia_violating_triangle_inequality"].append(f"{name} principal={ev.tolist()}")
        if mass == 0.0 and name not in parents and name in child_of:
            if child_of[name].get("type") not in ("fixed",):
                f["zero_mass_links_on_moving_joints_leaf"].append(name)
    return f


# --------------------------------------------------------------------------- #
# Random states
# --------------------------------------------------------------------------- #


def random_q(rng, joints, nq_s, limits):
    q = np.zeros(nq_s)
    fallback = []
    for j in joints:
        a = j["idx_q"]
        t = j["type"]
        if t == "free-flyer":
            q[a : a + 3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[a + 3 : a + 7] = quat / np.linalg.norm(quat)  # (x, y, z, w)
        elif t == "continuous":
            q[a] = rng.uniform(-math.pi, math.pi)
        else:
            lo, up = limits.get(j["name"], (None, None))
            if lo is not None and up is not None and math.isfinite(lo) and math.isfinite(up) and up > lo:
                q[a] = rng.uniform(lo, up)
            else:
                fallback.append(j["name"])
                q[a] = rng.uniform(-math.pi, math.pi) if t == "revolute" else rng.uniform(-1.0, 1.0)
    return q, fallback


def neutral_q(joints, nq_s):
    q = np.zeros(nq_s)
    for j in joints:
        if j["type"] == "free-flyer":
            q[j["idx_q"] + 6] = 1.0
    return q


# --------------------------------------------------------------------------- #
# Quantities
# --------------------------------------------------------------------------- #

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def body_frames(model):
    return [(fid, fr.name) for fid, fr in enumerate(model.frames) if fr.type == pin.FrameType.BODY]


def compute_state(model, joints, nq_s, frames, q_s, v, a, tau):
    qp = to_pin_q(model, joints, q_s)
    nv = model.nv
    z = np.zeros(nv)
    d = model.createData()

    M = pin.crba(model, d, qp).copy()
    M = np.triu(M) + np.triu(M, 1).T
    nle = pin.nonLinearEffects(model, model.createData(), qp, v).copy()
    g = pin.computeGeneralizedGravity(model, model.createData(), qp).copy()
    rnea = pin.rnea(model, model.createData(), qp, v, a).copy()
    aba = pin.aba(model, model.createData(), qp, v, tau).copy()
    ke = float(pin.computeKineticEnergy(model, model.createData(), qp, v))

    dc = model.createData()
    com = pin.centerOfMass(model, dc, qp).copy()
    Jcom = pin.jacobianCenterOfMass(model, model.createData(), qp).copy()
    dca = model.createData()
    pin.centerOfMass(model, dca, qp, v, z)
    acom = dca.acom[0].copy()
    Ag = pin.computeCentroidalMap(model, model.createData(), qp).copy()

    dj = model.createData()
    pin.computeJointJacobians(model, dj, qp)
    pin.updateFramePlacements(model, dj)
    da = model.createData()
    pin.forwardKinematics(model, da, qp, v, z)
    pin.updateFramePlacements(model, da)
    fr_out = {}
    for fid, name in frames:
        oMf = dj.oMf[fid]
        J = pin.getFrameJacobian(model, dj, fid, LWA).copy()
        lin = pin.getFrameClassicalAcceleration(model, da, fid, LWA).linear.copy()
        ang = pin.getFrameAcceleration(model, da, fid, LWA).angular.copy()
        assert np.allclose(oMf.homogeneous, da.oMf[fid].homogeneous, rtol=0, atol=1e-13)
        assert name not in fr_out, f"duplicate frame name {name}"
        fr_out[name] = dict(
            translation=oMf.translation.copy(),
            rotation=oMf.rotation.copy(),
            jacobian=J,
            bias_acceleration=np.concatenate([lin, ang]),
        )

    q_next_p = pin.integrate(model, qp, v * DT)
    q_next = to_saffron_q(joints, nq_s, q_next_p)

    return dict(
        q=q_s,
        v=v,
        a=a,
        tau=tau,
        mass_matrix=M,
        nonlinear_effects=nle,
        gravity_torques=g,
        inverse_dynamics=rnea,
        forward_dynamics=aba,
        kinetic_energy=ke,
        com=com,
        com_jacobian=Jcom,
        com_bias_acceleration=acom,
        centroidal_momentum_matrix=Ag,
        frames=fr_out,
        integrate=dict(dt=DT, q_next=q_next),
    )


# --------------------------------------------------------------------------- #
# Sanity checks
# --------------------------------------------------------------------------- #


class Checker:
    def __init__(self, robot):
        self.robot = robot
        self.failures = []
        self.worst = {}

    def close(self, what, got, want, rtol=1e-9, atol=1e-9):
        got = np.asarray(got, dtype=float)
        want = np.asarray(want, dtype=float)
        err = np.max(np.abs(got - want)) if got.size else 0.0
        scale = max(1.0, float(np.max(np.abs(want))) if want.size else 1.0)
        rel = err / scale
        self.worst[what] = max(self.worst.get(what, 0.0), rel)
        if not (err <= atol + rtol * scale):
            self.failures.append(f"{self.robot}: {what}: max err {err:.3e} (scale {scale:.3e})")

    def true(self, what, cond):
        if not cond:
            self.failures.append(f"{self.robot}: {what}")


def frame_fd_check(ck, model, joints, nq_s, frames, q_s, v, st, h=1e-4):
    """Finite-difference along q(t) = integrate(q, v t): checks J (LOCAL_WORLD_ALIGNED,
    linear rows first), the classical bias acceleration, and the frame placements."""
    qp = to_pin_q(model, joints, q_s)

    def placements(t):
        d = model.createData()
        pin.framesForwardKinematics(model, d, pin.integrate(model, qp, v * t))
        return [(d.oMf[fid].translation.copy(), d.oMf[fid].rotation.copy()) for fid, _ in frames]

    pm2, pm1, p0, pp1, pp2 = (placements(t) for t in (-2 * h, -h, 0.0, h, 2 * h))
    for k, (fid, name) in enumerate(frames):
        F = st["frames"][name]
        ck.close("frame translation", p0[k][0], F["translation"], atol=1e-12)
        ck.close("frame rotation", p0[k][1], F["rotation"], atol=1e-12)
        Jv = F["jacobian"] @ v
        # linear velocity (4th-order central difference)
        vel = (-pp2[k][0] + 8 * pp1[k][0] - 8 * pm1[k][0] + pm2[k][0]) / (12 * h)
        ck.close("FD frame linear velocity vs J v", vel, Jv[:3], rtol=1e-6, atol=1e-6)
        # angular velocity, world axes: omega^ = Rdot R^T
        Rdot = (-pp2[k][1] + 8 * pp1[k][1] - 8 * pm1[k][1] + pm2[k][1]) / (12 * h)
        W = Rdot @ p0[k][1].T
        w = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
        ck.close("FD frame angular velocity vs J v", w, Jv[3:], rtol=1e-6, atol=1e-6)
        # classical linear acceleration (a = 0 along this path since v is constant)
        acc = (pp1[k][0] - 2 * p0[k][0] + pm1[k][0]) / (h * h)
        ck.close("FD frame classical linear bias acceleration", acc, F["bias_acceleration"][:3], rtol=1e-4, atol=1e-4)


def check_state(ck, model, joints, nq_s, frames, st, total_mass, fd=True):
    q_s, v, a, tau = st["q"], st["v"], st["a"], st["tau"]
    qp = to_pin_q(model, joints, q_s)
    M = st["mass_matrix"]
    ck.close("M symmetric", M, M.T, atol=0, rtol=0)
    ev = np.linalg.eigvalsh(M)
    ck.true(f"M positive definite (min eig {ev.min():.3e})", ev.min() > 0)
    ck.worst["min eig(M)"] = min(ck.worst.get("min eig(M)", np.inf), ev.min())
    ck.worst["cond(M)"] = max(ck.worst.get("cond(M)", 0.0), ev.max() / ev.min())
    ck.close("rnea(q,v,aba(q,v,tau)) == tau", pin.rnea(model, model.createData(), qp, v, st["forward_dynamics"]), tau)
    ck.close("M a + nle == rnea", M @ a + st["nonlinear_effects"], st["inverse_dynamics"])
    ck.close("aba == M^-1 (tau - nle)", st["forward_dynamics"], np.linalg.solve(M, tau - st["nonlinear_effects"]), rtol=1e-8)
    ck.close("rnea(q,v,0) == nle", pin.rnea(model, model.createData(), qp, v, np.zeros(model.nv)), st["nonlinear_effects"])
    ck.close("rnea(q,0,0) == g", pin.rnea(model, model.createData(), qp, np.zeros(model.nv), np.zeros(model.nv)), st["gravity_torques"])
    ck.close("KE == v'Mv/2", 0.5 * v @ M @ v, st["kinetic_energy"])
    ck.close("Ag linear rows == m Jcom", st["centroidal_momentum_matrix"][:3], total_mass * st["com_jacobian"])
    # acom(q, v, a) = Jcom a + bias
    d = model.createData()
    pin.centerOfMass(model, d, qp, v, a)
    ck.close("acom(a) == Jcom a + com_bias", d.acom[0], st["com_jacobian"] @ a + st["com_bias_acceleration"])
    # frame bias: classical accel(a) == J a + bias
    d = model.createData()
    pin.forwardKinematics(model, d, qp, v, a)
    pin.updateFramePlacements(model, d)
    for fid, name in frames[:: max(1, len(frames) // 10)]:
        F = st["frames"][name]
        lin = pin.getFrameClassicalAcceleration(model, d, fid, LWA).linear
        ang = pin.getFrameAcceleration(model, d, fid, LWA).angular
        ck.close("frame accel(a) == J a + bias", np.concatenate([lin, ang]), F["jacobian"] @ a + F["bias_acceleration"])
    # q conversions
    ck.close("saffron->pin->saffron q", to_saffron_q(joints, nq_s, qp), q_s, atol=1e-15, rtol=1e-15)
    # integrate: non-base joints are q + v dt (mod 2 pi for continuous)
    qn = st["integrate"]["q_next"]
    for j in joints:
        i, iv = j["idx_q"], j["idx_v"]
        if j["type"] in ("revolute", "prismatic"):
            ck.close("integrate 1-dof joint", qn[i], q_s[i] + v[iv] * DT, atol=1e-15)
        elif j["type"] == "continuous":
            dth = (qn[i] - (q_s[i] + v[iv] * DT) + math.pi) % (2 * math.pi) - math.pi
            ck.close("integrate continuous joint (mod 2pi)", dth, 0.0, atol=1e-14)
            ck.true("continuous q_next in [-pi, pi]", -math.pi <= qn[i] <= math.pi)
            if abs(qn[i] - (q_s[i] + v[iv] * DT)) > 1.0:
                ck.worst["continuous q_next wrapped"] = ck.worst.get("continuous q_next wrapped", 0) + 1
        else:
            quat = qn[i + 3 : i + 7]
            ck.close("integrate quaternion unit", np.linalg.norm(quat), 1.0, atol=1e-14)
    ck.close("integrate back to pin q", pin.integrate(model, qp, v * DT), to_pin_q(model, joints, qn), atol=1e-14)
    if fd:
        frame_fd_check(ck, model, joints, nq_s, frames, q_s, v, st)


# --------------------------------------------------------------------------- #
# Main
# --------------------------------------------------------------------------- #


def to_json(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, dict):
        return {k: to_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_json(v) for v in x]
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def write_license(robot, dest_dir: Path):
    lic = robot["license"]
    parts = [
        f"This directory holds an unmodified copy of {Path(robot['src']).name} from the PyPI package\n"
        f"example-robot-data {md.version('example-robot-data')} "
        f"(robots/{robot['src']}), used only as test input.\n",
        f"Upstream: {lic['upstream']}\n",
        f"License: {lic['spdx']}\n",
        "example-robot-data itself is BSD-2-Clause; the robot descriptions keep their upstream licenses.\n",
    ]
    if lic.get("conflicts"):
        parts.append("\n" + lic["conflicts"])
    if lic.get("text_from"):
        parts.append(
            f"\nThe license text below is copied from example-robot-data's robots/{lic['text_from']}.\n"
            + "-" * 78
            + "\n\n"
            + (ERD_ROBOTS / lic["text_from"]).read_text()
        )
    elif lic.get("text_inline"):
        parts.append("\n" + lic["text_note"] + "-" * 78 + "\n\n" + lic["text_inline"])
    else:
        parts.append(
            "\nexample-robot-data ships no license file for this robot, only the identifier above\n"
            "(robots/" + str(Path(robot["src"]).parts[0]) + "/README.md); see the upstream repository for the full text.\n"
        )
    if lic.get("notice"):
        parts.append("\n" + "-" * 78 + "\n" + lic["notice_note"] + "-" * 78 + "\n\n" + lic["notice"])
    (dest_dir / "LICENSE").write_text("".join(parts))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out-dir", default=str(REPO / "tests" / "fixtures" / "pinocchio"), help="where to write <robot>.json")
    ap.add_argument("--no-copy", action="store_true", help="do not (re)copy URDFs/LICENSEs into tests/fixtures/robots")
    ap.add_argument("--robots", nargs="*", help="subset of robot names")
    ap.add_argument("--audit-json", default=None, help="also write the URDF audit to this file")
    args = ap.parse_args()

    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    versions = {
        "pin": md.version("pin"),
        "pinocchio": pin.__version__,
        "example-robot-data": md.version("example-robot-data"),
        "numpy": np.__version__,
        "python": sys.version.split()[0],
    }
    all_failures = []
    audits = {}
    for robot in ROBOTS:
        name = robot["name"]
        if args.robots and name not in args.robots:
            continue
        if robot["src"] is not None:
            rel = Path("tests/fixtures/robots") / name / Path(robot["src"]).name
            dest = REPO / rel
            if not args.no_copy:
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(ERD_ROBOTS / robot["src"], dest)
                write_license(robot, dest.parent)
            assert dest.read_bytes() == (ERD_ROBOTS / robot["src"]).read_bytes(), f"{dest} differs from example-robot-data"
        else:
            rel = Path(robot["urdf"])
            dest = REPO / rel
        urdf_path = str(dest)

        if robot["root"] == "free-flyer":
            model = pin.buildModelFromUrdf(urdf_path, pin.JointModelFreeFlyer(), mimic=False)
        else:
            model = pin.buildModelFromUrdf(urdf_path, mimic=False)
        assert np.allclose(model.gravity.linear, [0, 0, -9.81]) and np.allclose(model.gravity.angular, 0)

        joints, nq_s = saffron_layout(model)
        assert nq_s + sum(1 for j in joints if j["type"] == "continuous") == model.nq
        frames = body_frames(model)

        _, links_xml, joints_xml = parse_urdf(dest)
        link_names = [l.get("name") for l in links_xml]
        assert sorted(link_names) == sorted(n for _, n in frames), f"{name}: BODY frames != URDF links"
        mimic = [j.get("name") for j in joints_xml if j.find("mimic") is not None]
        limits = urdf_limits(joints_xml)
        audit = audit_urdf(dest)
        audits[name] = audit

        rng = np.random.default_rng([SEED, robot["seed"]])
        total_mass = float(pin.computeTotalMass(model))
        states = []
        ck = Checker(name)
        fallbacks = set()
        for k in range(N_STATES):
            if k == 0:
                q = neutral_q(joints, nq_s)
                v = np.zeros(model.nv)
            else:
                q, fb = random_q(rng, joints, nq_s, limits)
                fallbacks.update(fb)
                v = rng.uniform(-2.0, 2.0, model.nv)
            a = rng.uniform(-2.0, 2.0, model.nv)
            tau = rng.uniform(-20.0, 20.0, model.nv)
            st = compute_state(model, joints, nq_s, frames, q, v, a, tau)
            check_state(ck, model, joints, nq_s, frames, st, total_mass)
            states.append(st)
        all_failures += ck.failures

        doc = {
            "robot": name,
            "urdf": rel.as_posix(),
            "root": robot["root"],
            "pinocchio_version": pin.__version__,
            "versions": versions,
            "generator": "tools/pinocchio/generate_fixtures.py",
            "seed": [SEED, robot["seed"]],
            "gravity": model.gravity.linear.copy(),
            "nq": nq_s,
            "nv": model.nv,
            "total_mass": total_mass,
            "joints": [{k: v for k, v in j.items() if not k.startswith("_")} for j in joints],
            "mimic_joints": mimic,
            "states": states,
        }
        out = out_dir / f"{name}.json"
        with open(out, "w") as fh:
            json.dump(to_json(doc), fh, allow_nan=False, separators=(",", ":"))
            fh.write("\n")
        # re-read to make sure the file round-trips exactly
        back = json.loads(out.read_text())
        assert back["states"][-1]["mass_matrix"] == to_json(states[-1]["mass_matrix"])
        size = out.stat().st_size
        print(
            f"{name:9s} root={robot['root']:10s} nq={nq_s:3d} (pin {model.nq:3d}) nv={model.nv:3d} "
            f"frames={len(frames):3d} mimic={len(mimic):2d} continuous={sum(j['type']=='continuous' for j in joints)} "
            f"mass={total_mass:.4f} states={len(states)} size={size/1e6:.2f} MB -> {out.relative_to(REPO) if out.is_relative_to(REPO) else out}"
        )
        if fallbacks:
            print(f"          joints without finite URDF limits (sampled in fallback range): {sorted(fallbacks)}")
        worst = ", ".join(f"{k}={v:.2e}" if isinstance(v, float) else f"{k}={v}" for k, v in ck.worst.items())
        print(f"          checks: {'OK' if not ck.failures else str(len(ck.failures)) + ' FAILURES'}; worst: {worst}")

    if args.audit_json:
        Path(args.audit_json).write_text(json.dumps(audits, indent=1))
    for k, a in audits.items():
        print(f"\n== URDF audit: {k}")
        for key, val in a.items():
            if val:
                print(f"   {key}: {val}")
    if all_failures:
        print("\nSANITY CHECK FAILURES:")
        for f_ in all_failures[:50]:
            print("  ", f_)
        sys.exit(1)


if __name__ == "__main__":
    main()
