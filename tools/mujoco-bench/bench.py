"""The simulator's step against MuJoCo's, on the same robot and scenario, in one run.

Rapier: ``saffron bench SCENARIO --json`` (the scenario's own run under its controller; the
median time of rapier's step, controller excluded). MuJoCo: the same run — the scenario's
robot loaded from its URDF with the contact geometry of Saffron's rapier backend (sole boxes,
every other link colliding; ``examples/python/mujoco_crosscheck.py``), started from the
scenario's unperturbed standing state, the same controller in the loop
(``saffron.TrialController``), the ground breaking at the scenario's time and dropping by its
``drop`` — with the median time of ``mujoco.mj_step``, the controller excluded too.

    python tools/mujoco-bench/bench.py scenarios/biped_fall.toml scenarios/g1_fall.toml

prints, per scenario, both medians and their ratio (rapier / MuJoCo), measured back to back by
one command. ``--json`` prints them as JSON. Needs the ``saffron`` Python package and
``mujoco`` (``pip install mujoco``), and a release ``saffron`` binary (``--saffron``, default
``target/release/saffron``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Dict, List

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "python"))
import mujoco_crosscheck as cc  # noqa: E402

import saffron  # noqa: E402


def quantile(sorted_values: List[float], p: float) -> float:
    """The `p`-quantile of sorted values, nearest rank (as ``saffron bench``)."""
    index = min(len(sorted_values) - 1, max(0, round(p * (len(sorted_values) - 1))))
    return sorted_values[index]


def mujoco_run(scenario: Path, duration: float | None = None) -> Dict[str, float]:
    """The scenario's run in MuJoCo under its controller: the median and p99 of `mj_step`'s
    time (µs), the controller's median, and whether the robot ended upright on its feet."""
    sc = cc.Scenario.load(scenario)
    table = tomllib.loads(scenario.read_text())
    kind = table.get("controller", {}).get("kind", "rcf")
    drop = float(table["ground"].get("drop", 0.0))
    ctrl = saffron.TrialController(str(scenario), kind, seed=0, trial=0, push=0.0)
    model = ctrl.model
    world = cc.MujocoWorld(sc, model, ctrl.contact_frames, drop)
    start = saffron.trial_initial_state(str(scenario), seed=0, trial=0, push=0.0)
    q, v = np.asarray(start["q_nominal"]), np.zeros(model.nv)
    world.map.set_mujoco_state(world.data, q, v)
    mujoco.mj_forward(world.mj, world.data)
    actuated = ctrl.actuated_dofs
    tau_full = np.zeros(model.nv)
    steps = round((duration or sc.duration) / sc.dt)
    step_us: List[float] = []
    cycle_us: List[float] = []
    for k in range(steps):
        t = k * sc.dt
        q, v = world.map.state_from_mujoco(world.data)
        forces = world.contacts()
        began = time.perf_counter_ns()
        tau = ctrl.compute(t, q, v, [forces.get(b, 0.0) for b in world.foot_ids])
        cycle_us.append((time.perf_counter_ns() - began) / 1e3)
        if not world.broken and t >= sc.breaks_at:
            world.break_ground()
        tau_full[actuated] = tau
        world.data.qfrc_applied[:] = world.map.forces_to_mujoco(tau_full)
        began = time.perf_counter_ns()
        mujoco.mj_step(world.mj, world.data)
        step_us.append((time.perf_counter_ns() - began) / 1e3)
    step_us.sort()
    cycle_us.sort()
    q, _ = world.map.state_from_mujoco(world.data)
    R = saffron_rotation(q)
    return {
        "mujoco_step_median_us": round(quantile(step_us, 0.5), 2),
        "mujoco_step_p99_us": round(quantile(step_us, 0.99), 2),
        "controller_in_python_median_us": round(quantile(cycle_us, 0.5), 2),
        "mujoco_trunk_upright_at_end": bool(R[2, 2] > np.cos(np.radians(10))),
        "mujoco_version": mujoco.__version__,
    }


def saffron_rotation(q: np.ndarray) -> np.ndarray:
    """The base rotation of a free-flyer configuration (Saffron's `[x y z qx qy qz qw ...]`)."""
    return cc.smj.quat_xyzw_to_matrix(q[3:7])


def rapier_run(scenario: Path, binary: Path) -> Dict[str, float]:
    """``saffron bench SCENARIO --json``'s simulation figures."""
    out = subprocess.run(
        [str(binary), "bench", str(scenario), "--json"], check=True, capture_output=True, text=True
    )
    report = json.loads(out.stdout)
    sim = report["simulation"]
    return {
        "rapier_substeps": sim["substeps"],
        "rapier_step_median_us": sim["rapier_step_median_us"],
        "rapier_step_p99_us": sim["rapier_step_p99_us"],
        "controller_cycle_median_us": report["cycle_median_us"],
        "robot": report["robot"],
        "nv": report["nv"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="*", type=Path,
                    default=[ROOT / "scenarios/biped_fall.toml", ROOT / "scenarios/g1_fall.toml"])
    ap.add_argument("--saffron", type=Path, default=ROOT / "target/release/saffron")
    ap.add_argument("--duration", type=float, default=None,
                    help="length of the MuJoCo run, s (default: the scenario's)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not args.saffron.is_file():
        print(f"{args.saffron}: no such binary (cargo build --release -p saffron-cli)", file=sys.stderr)
        return 2
    results = []
    for scenario in args.scenarios:
        if not scenario.is_file():
            print(f"{scenario}: no such scenario", file=sys.stderr)
            return 2
        row = {"scenario": str(scenario)}
        row.update(rapier_run(scenario, args.saffron))
        row.update(mujoco_run(scenario, args.duration))
        row["rapier_over_mujoco"] = round(row["rapier_step_median_us"] / row["mujoco_step_median_us"], 2)
        results.append(row)
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print(f"{'scenario':<28}{'nv':>4}{'rapier µs':>11}{'substeps':>9}{'MuJoCo µs':>11}{'ratio':>7}")
    for r in results:
        print(f"{Path(r['scenario']).name:<28}{r['nv']:>4}{r['rapier_step_median_us']:>11.1f}"
              f"{r['rapier_substeps']:>9}{r['mujoco_step_median_us']:>11.1f}{r['rapier_over_mujoco']:>7.2f}")
    print(f"medians of each simulator's step, controller excluded; MuJoCo {mujoco.__version__}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
