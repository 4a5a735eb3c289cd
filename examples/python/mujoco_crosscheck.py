"""The robustness benchmark's trials in MuJoCo, with Saffron's controllers in the loop.

The scenario's robot (a whole-body scenario such as ``scenarios/biped_fall.toml``) is loaded
into MuJoCo from its URDF (``saffron_mujoco``) with the contact geometry of Saffron's rapier
backend: a box of the scenario's sole size, 2 cm thick, on each foot (the feet's own
collision shapes removed; centred at the scenario's ``sole_offset``), every other link its
URDF collision geometry (meshes as MuJoCo's convex hulls) or, with mass and none, the capsules
rapier fits to it (``saffron_mujoco.fitted_capsules``); friction 0.8 on every geom. The ground
is a plane at z = 0 that stops colliding at the scenario's break time, over a plane at
z = -drop.

Each trial's controller is ``saffron.TrialController``: the one ``saffron robustness`` builds
for that seed and trial (same gains and references; for ``rcf-switching`` and
``inverse-dynamics`` the same force-threshold contact detection, fed MuJoCo's normal force on
each foot). Each 1 ms step it computes the torques from MuJoCo's state converted to Saffron's
conventions. Every trial starts from the CLI's perturbed state and is judged by the CLI's
criterion.

    python examples/python/mujoco_crosscheck.py scenarios/biped_fall.toml --trials 4

prints, per controller, the stand-again share in MuJoCo next to ``saffron.robustness_trial``'s
(rapier) for the same trials, and writes per-trial rows with ``--csv``.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Dict, List, Optional

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import saffron_mujoco as smj  # noqa: E402

import saffron  # noqa: E402

#: The controllers compared by default: those of ``saffron robustness``.
CONTROLLERS = ["rcf", "rcf-switching", "inverse-dynamics", "joint-impedance"]
SOLE_THICKNESS = 0.02
FRICTION = 0.8
CRITERION = (
    "over the last second: trunk tilt < 10°, only the feet touch the ground, the CoM's "
    "ground projection inside the support polygon, |v_com| < 5 cm/s"
)


@dataclass
class Scenario:
    path: Path
    urdf: Path
    sole: tuple
    duration: float
    dt: float
    breaks_at: float
    friction: float

    @staticmethod
    def load(path: Path) -> "Scenario":
        table = tomllib.loads(Path(path).read_text())
        robot = table["robot"]
        ground = table.get("ground")
        if not ground:
            raise SystemExit(f"{path}: robustness needs a [ground] that breaks away")
        return Scenario(
            path=Path(path),
            urdf=(Path(path).parent / table["model"]).resolve(),
            sole=(float(robot["sole"]["length"]), float(robot["sole"]["width"])),
            duration=float(table.get("duration", 4.0)),
            dt=float(table.get("dt", 0.001)),
            breaks_at=float(ground["breaks_at"]),
            friction=float(robot.get("friction", FRICTION)),
        )


def effort_limits(urdf: Path) -> Dict[str, float]:
    root = ET.parse(urdf).getroot()
    out = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and "effort" in limit.attrib:
            out[joint.attrib["name"]] = float(limit.attrib["effort"])
    return out


class MujocoWorld:
    """The scenario's robot, soles and breaking ground in MuJoCo."""

    def __init__(self, sc: Scenario, model: saffron.Model, contact_frames: List[str],
                 drop: float, timeconst: Optional[float] = None) -> None:
        spec = smj.urdf_spec(sc.urdf, fuse_static=True)
        spec.option.timestep = sc.dt
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.gravity = list(model.gravity)
        d = model.data()
        q0 = model.neutral()
        geom = dict(contype=1, conaffinity=0, friction=[sc.friction, 0.005, 0.0001])
        # The MuJoCo body of each Saffron body: the one carrying the joint of that name.
        by_joint = {j.name: body for body in spec.bodies for j in body.joints}
        mj_body = [by_joint[j.name if i > 0 else "root"] for i, j in enumerate(model.joints)]
        for body in spec.bodies:
            for g in body.geoms:  # the URDF's collision shapes touch the ground only
                g.contype, g.conaffinity, g.friction = 1, 0, geom["friction"]
        foot_bodies = [model.frames[model.frame_id(f)].body for f in contact_frames]
        self.foot_mj_bodies = []
        for f, body in zip(contact_frames, foot_bodies):
            b = mj_body[body]
            for g in b.geoms:  # the feet touch through their sole boxes only, as in rapier
                g.contype, g.conaffinity = 0, 0
            R_b, p_b = _body_placement(model, d, q0, body)
            R_f, p_f = saffron.frame_placement(model, d, q0, f)
            R = R_b.T @ R_f
            centre = R_b.T @ (p_f - p_b) + R @ np.array([0, 0, SOLE_THICKNESS / 2])
            b.add_geom(
                name=f"{f}_box",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[sc.sole[0] / 2, sc.sole[1] / 2, SOLE_THICKNESS / 2],
                pos=centre,
                quat=_quat_wxyz(R),
                **geom,
            )
            self.foot_mj_bodies.append(b.name)
        # Capsules on every other body with mass and no collision geometry, as rapier's.
        bare = spec.compile()
        self.capsules = 0
        for body in range(len(model.joints)):
            b = mj_body[body]
            if body in foot_bodies or len(b.geoms) > 0:
                continue
            mj_id = mujoco.mj_name2id(bare, mujoco.mjtObj.mjOBJ_BODY, b.name)
            for centre, axis, radius, half in smj.fitted_capsules(bare, mj_id):
                b.add_geom(
                    type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    fromto=np.concatenate([centre - half * axis, centre + half * axis]),
                    size=[radius, 0, 0],
                    **geom,
                )
                self.capsules += 1
        for name, z in (("ground", 0.0), ("lower_ground", -drop)):
            spec.worldbody.add_geom(
                name=name,
                type=mujoco.mjtGeom.mjGEOM_PLANE,
                size=[0, 0, 1],
                pos=[0, 0, z],
                contype=0,
                conaffinity=1,
                friction=geom["friction"],
            )
        if timeconst is not None:  # stiffer (or softer) contacts than MuJoCo's default 0.02 s
            for body in spec.bodies:
                for g in body.geoms:
                    g.solref = [timeconst, 1.0]
        self.spec = spec
        self.mj = spec.compile()
        self.data = mujoco.MjData(self.mj)
        self.map = smj.StateMap(model, self.mj)
        self.ground = mujoco.mj_name2id(self.mj, mujoco.mjtObj.mjOBJ_GEOM, "ground")
        self.foot_ids = [
            mujoco.mj_name2id(self.mj, mujoco.mjtObj.mjOBJ_BODY, n) for n in self.foot_mj_bodies
        ]
        self.broken = False

    def break_ground(self) -> None:
        self.mj.geom_conaffinity[self.ground] = 0
        self.broken = True

    def contacts(self):
        """Per robot body in contact: the ground's vertical force on it (N)."""
        out: Dict[int, float] = {}
        f6 = np.zeros(6)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            b1, b2 = self.mj.geom_bodyid[c.geom1], self.mj.geom_bodyid[c.geom2]
            body = b2 if b1 == 0 else b1
            mujoco.mj_contactForce(self.mj, self.data, i, f6)
            frame = np.asarray(c.frame).reshape(3, 3)
            world = frame.T @ f6[:3]
            # The force is on geom2 from geom1 along the normal (from geom1 to geom2).
            fz = world[2] if b1 == 0 else -world[2]
            out[body] = out.get(body, 0.0) + fz
        return out


def _body_placement(model, d, q, body):
    """A body's placement: the frame named after its link (a frame on that body at its
    origin)."""
    for i, frame in enumerate(model.frames):
        if frame.body == body:
            return saffron.frame_placement(model, d, q, i)
    raise ValueError(body)


def _quat_wxyz(R):
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, R.reshape(9))
    return q


def support_contains(corners, x, y) -> bool:
    pts = sorted(set(corners))
    if len(pts) < 3:
        return False

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    hull: List[tuple] = []
    for seq in (pts, pts[::-1]):
        start = len(hull)
        for p in seq:
            while len(hull) >= start + 2 and cross(hull[-2], hull[-1], p) <= 0:
                hull.pop()
            hull.append(p)
        hull.pop()
    n = len(hull)
    if n < 3:
        return False
    return all(
        (hull[(i + 1) % n][0] - hull[i][0]) * (y - hull[i][1])
        - (hull[(i + 1) % n][1] - hull[i][1]) * (x - hull[i][0])
        >= 0
        for i in range(n)
    )


@dataclass
class Outcome:
    stands_again: bool
    tilt_deg: float
    com_speed: float
    peak_force_ratio: float
    saturated_s: float
    lowest_com: float
    settling_s: float


def run_trial(
    sc: Scenario,
    controller: str,
    drop: float,
    seed: int,
    trial: int,
    push: float,
    duration: Optional[float] = None,
    rows_out: Optional[list] = None,
    timeconst: Optional[float] = None,
) -> Outcome:
    ctrl = saffron.TrialController(str(sc.path), controller, seed=seed, trial=trial, push=push)
    model = ctrl.model
    d = model.data()
    q, v = ctrl.q, ctrl.v
    contact_frames = ctrl.contact_frames
    feet = [model.frame_id(f) for f in contact_frames]
    world = MujocoWorld(sc, model, contact_frames, drop, timeconst)
    world.map.set_mujoco_state(world.data, q, v)
    mujoco.mj_forward(world.mj, world.data)
    actuated = ctrl.actuated_dofs
    limits_by_name = effort_limits(sc.urdf)
    limits = np.full(model.nv, np.inf)
    for j in model.joints[1:]:
        limits[j.idx_v] = limits_by_name.get(j.name, np.inf)
    limits = limits[actuated]
    weight = model.total_mass * -model.gravity[2]
    duration = duration or sc.duration
    steps = round(duration / sc.dt)
    half_l, half_w = sc.sole[0] / 2, sc.sole[1] / 2
    rows = [] if rows_out is None else rows_out
    airborne, landing = False, None
    tau_full = np.zeros(model.nv)
    error = None
    for k in range(steps + 1):
        t = k * sc.dt
        q, v = world.map.state_from_mujoco(world.data)
        forces = world.contacts()
        foot_forces = [forces.get(b, 0.0) for b in world.foot_ids]
        try:
            tau = ctrl.compute(t, q, v, foot_forces)
        except ValueError as e:
            error = str(e)
            break
        R = smj.quat_xyzw_to_matrix(q[3:7])
        roll, pitch = math.atan2(R[2, 1], R[2, 2]), -math.asin(max(-1.0, min(1.0, R[2, 0])))
        com = saffron.center_of_mass(model, d, q)
        vcom = saffron.com_jacobian(model, d, q) @ v
        feet_in = sum(1 for b in world.foot_ids if b in forces)
        others = sum(1 for b in forces if b not in world.foot_ids)
        corners = []
        for i, f in enumerate(feet):
            if foot_forces[i] > 0.0:
                Rf, pf = saffron.frame_placement(model, d, q, f)
                for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
                    c = pf + Rf @ np.array([sx * half_l, sy * half_w, 0.0])
                    corners.append((c[0], c[1]))
        after_break = t > sc.breaks_at
        airborne |= after_break and feet_in == 0
        if airborne and landing is None and feet_in > 0:
            landing = t
        rows.append(
            dict(
                t=t, tilt=math.degrees(math.hypot(roll, pitch)), others=others, feet=feet_in,
                over=support_contains(corners, com[0], com[1]), vcom=float(np.linalg.norm(vcom)),
                force=sum(forces.values()), tau_ratio=float(np.max(np.abs(tau) / limits)),
                com_z=com[2],
            )
        )
        if not world.broken and t >= sc.breaks_at:
            world.break_ground()
        tau_full[actuated] = tau
        world.data.qfrc_applied[:] = world.map.forces_to_mujoco(tau_full)
        mujoco.mj_step(world.mj, world.data)
        if not np.all(np.isfinite(world.data.qpos)):
            error = f"MuJoCo state not finite at t = {t} s"
            break
    return judge(rows, error, sc.breaks_at, drop, weight, sc.dt, landing)


def judge(rows, error, breaks_at, drop, weight, dt, landing) -> Outcome:
    """``saffron::sim::robustness::outcome`` on these rows."""
    if not rows:
        return Outcome(False, 0, 0, 0, 0, 0, math.nan)

    def upright(r):
        return r["tilt"] < 10 and r["others"] == 0 and r["feet"] > 0 and r["over"] and r["vcom"] < 0.05

    last = rows[-1]["t"]
    tail = [r for r in rows if r["t"] > last - 1.0]
    ground = -drop
    bad = [i for i, r in enumerate(rows) if not upright(r)]
    if not bad:
        settled_from = 0.0
    else:
        i = bad[-1]
        settled_from = rows[i + 1]["t"] if i + 1 < len(rows) else math.nan
    land = landing if landing is not None else breaks_at
    return Outcome(
        stands_again=error is None and all(upright(r) for r in tail),
        tilt_deg=max([r["tilt"] for r in tail] + [0.0]),
        com_speed=max([r["vcom"] for r in tail] + [0.0]),
        peak_force_ratio=max([r["force"] / weight for r in rows if r["t"] > breaks_at] + [0.0]),
        saturated_s=sum(1 for r in rows if r["tau_ratio"] >= 0.999) * dt,
        lowest_com=min(r["com_z"] - ground for r in rows),
        settling_s=max(settled_from - land, 0.0) if not math.isnan(settled_from) else math.nan,
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", default=str(Path(__file__).resolve().parents[2] / "scenarios/biped_fall.toml"))
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--drops", default="0.4", help="comma-separated drops, m")
    ap.add_argument("--trials", type=int, default=4)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--push", type=float, default=0.1)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--no-rapier", action="store_true", help="skip the rapier column")
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--contact-timeconst", type=float, default=None,
                    help="MuJoCo contact time constant, s (default MuJoCo's 0.02; at least 2 dt)")
    ap.add_argument("--first-trial", type=int, default=0)
    args = ap.parse_args(argv)
    sc = Scenario.load(Path(args.scenario))
    controllers = args.controllers.split(",")
    drops = [float(x) for x in args.drops.split(",")]
    records = []
    start = time.time()
    for controller in controllers:
        for drop in drops:
            for trial in range(args.first_trial, args.first_trial + args.trials):
                mj = run_trial(sc, controller, drop, args.seed, trial, args.push, args.duration,
                               timeconst=args.contact_timeconst)
                row = dict(controller=controller, drop=drop, trial=trial, simulator="mujoco", **asdict(mj))
                records.append(row)
                print(f"{controller:16} drop {drop:.2f} trial {trial}: mujoco {'stands again' if mj.stands_again else 'does not   '} "
                      f"(tilt {mj.tilt_deg:.1f}°, |v_com| {mj.com_speed:.3f}, peak {mj.peak_force_ratio:.1f} mg)", end="")
                if not args.no_rapier:
                    ra = saffron.robustness_trial(str(sc.path), controller=controller, drop=drop, seed=args.seed,
                                                  trial=trial, push=args.push, duration=args.duration)
                    ra = {k: ra[k] for k in asdict(mj)}
                    records.append(dict(controller=controller, drop=drop, trial=trial, simulator="rapier", **ra))
                    print(f"; rapier {'stands again' if ra['stands_again'] else 'does not   '} (tilt {ra['tilt_deg']:.1f}°, peak {ra['peak_force_ratio']:.1f} mg)", end="")
                print(flush=True)
    print(f"\nstands again ({CRITERION}); seed {args.seed}, {args.trials} trials, {time.time() - start:.0f} s")
    print(f"{'controller':16} {'drop':>5} {'mujoco':>8} {'rapier':>8}")
    for controller in controllers:
        for drop in drops:
            def share(sim):
                rs = [r for r in records if r["controller"] == controller and r["drop"] == drop and r["simulator"] == sim]
                return f"{sum(r['stands_again'] for r in rs)}/{len(rs)}" if rs else "-"
            print(f"{controller:16} {drop:5.2f} {share('mujoco'):>8} {share('rapier'):>8}")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(records[0]))
            w.writeheader()
            w.writerows(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
