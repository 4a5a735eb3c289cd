#!/usr/bin/env python3
"""Loads every URDF of PyPI's example-robot-data in Pinocchio and in Saffron (free-flyer root)
and compares, at the neutral configuration, the mass matrix, the gravity torques and the
centre of mass. Saffron's numbers come from the `dump_dynamics` example of saffron-multibody
(or any command printing the same JSON keys, e.g. `saffron inspect --root free-flyer --json`).

Usage: python3 tools/example_robot_data/check_all.py [--saffron CMD] [--venv DIR] [--json OUT]

Without pinocchio importable and example-robot-data's robots/ on sys.path, creates a virtual environment (--venv,
default ~/.cache/saffron-example-robot-data), installs `example-robot-data pin` there and runs
itself again with that interpreter. Exit code 0 when every URDF Pinocchio loads also loads in
Saffron and agrees within --tolerance.
"""

import argparse
import json
import os
import shlex
import subprocess
import sys
import venv
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DEFAULT_VENV = Path.home() / ".cache" / "saffron-example-robot-data"


def ensure_packages(venv_dir: Path) -> None:
    """Re-executes this script in a venv holding pinocchio and example-robot-data if needed."""
    try:
        import pinocchio  # noqa: F401

        if find_robots_dir() is not None:
            return
    except ImportError:
        pass
    python = venv_dir / "bin" / "python"
    if os.environ.get("SAFFRON_ERD_REEXEC"):
        sys.exit(f"pinocchio or example-robot-data still missing in {venv_dir}")
    if not python.exists():
        print(f"creating {venv_dir}", file=sys.stderr)
        venv.create(venv_dir, with_pip=True)
    subprocess.run(
        [str(python), "-m", "pip", "install", "-q", "example-robot-data", "pin"], check=True
    )
    env = dict(os.environ, SAFFRON_ERD_REEXEC="1")
    os.execve(str(python), [str(python), __file__, *sys.argv[1:]], env)


def find_robots_dir():
    """example-robot-data's robots/ (installed under cmeel.prefix), or None."""
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    return None


def pinocchio_numbers(urdf: Path):
    """(nv, joint name -> (idx_v, nv), M, g, com), or raises what Pinocchio raises."""
    import numpy as np
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    data = model.createData()
    q = pin.neutral(model)
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    gravity = pin.computeGeneralizedGravity(model, data, q)
    com = pin.centerOfMass(model, data, q)
    joints = {
        model.names[j]: (model.joints[j].idx_v, model.joints[j].nv)
        for j in range(1, model.njoints)
    }
    return model.nv, joints, mass, gravity, com


def saffron_numbers(saffron: list, urdf: Path):
    """(nv, joint name -> (idx_v, nv), M, g, com, warnings) or raises RuntimeError(stderr).
    `saffron` is the command, the URDF's path is appended to it."""
    import numpy as np

    run = subprocess.run([*saffron, str(urdf)], capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(run.stderr.strip())
    out = json.loads(run.stdout)
    joints = {j["name"]: (j["idx_v"], j["nv"]) for j in out["joints"]}
    warnings = out.get("warnings") or [line for line in run.stderr.splitlines() if line.strip()]
    return (
        out["nv"],
        joints,
        np.array(out["mass_matrix"]),
        np.array(out["gravity_torques"]),
        np.array(out["com"]),
        warnings,
    )


def permutation(pin_joints, saf_joints, nv):
    """perm[k] = Pinocchio's index of Saffron's degree of freedom k, matched by joint name."""
    if set(pin_joints) != set(saf_joints):
        only_pin = sorted(set(pin_joints) - set(saf_joints))
        only_saf = sorted(set(saf_joints) - set(pin_joints))
        raise ValueError(f"joint names differ: Pinocchio only {only_pin}, Saffron only {only_saf}")
    perm = [0] * nv
    for name, (saf_v, saf_nv) in saf_joints.items():
        pin_v, pin_nv = pin_joints[name]
        if pin_nv != saf_nv:
            raise ValueError(f"joint {name}: nv {pin_nv} in Pinocchio, {saf_nv} in Saffron")
        for k in range(saf_nv):
            perm[saf_v + k] = pin_v + k
    return perm


def relative_error(a, b):
    import numpy as np

    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(a)))


def compare(urdf: Path, saffron: list, tolerance: float) -> dict:
    result = {"urdf": str(urdf)}
    try:
        pin_nv, pin_joints, pin_m, pin_g, pin_com = pinocchio_numbers(urdf)
    except Exception as e:  # Pinocchio refuses the file: not Saffron's to load.
        result.update(status="pinocchio refuses", reason=str(e).strip().splitlines()[0][:200])
        return result
    try:
        saf_nv, saf_joints, saf_m, saf_g, saf_com, warnings = saffron_numbers(saffron, urdf)
    except RuntimeError as e:
        result.update(status="saffron refuses", reason=str(e))
        return result
    result["warnings"] = warnings
    if saf_nv != pin_nv:
        result.update(status="differs", reason=f"nv {saf_nv} (Saffron) vs {pin_nv} (Pinocchio)")
        return result
    try:
        perm = permutation(pin_joints, saf_joints, saf_nv)
    except ValueError as e:
        result.update(status="differs", reason=str(e))
        return result
    errors = {
        "mass_matrix": relative_error(pin_m[perm][:, perm], saf_m),
        "gravity_torques": relative_error(pin_g[perm], saf_g),
        "com": relative_error(pin_com, saf_com),
    }
    result["errors"] = errors
    worst = max(errors, key=errors.get)
    if errors[worst] > tolerance:
        result.update(status="differs", reason=f"{worst} relative error {errors[worst]:.3e}")
    else:
        result["status"] = "agrees"
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--saffron",
        default=str(REPO / "target" / "debug" / "examples" / "dump_dynamics"),
        help="command printing Saffron's JSON for the URDF path appended to it",
    )
    parser.add_argument("--venv", type=Path, default=DEFAULT_VENV)
    parser.add_argument("--tolerance", type=float, default=1e-9)
    parser.add_argument("--json", type=Path, help="write every result to this file")
    args = parser.parse_args()
    ensure_packages(args.venv)
    saffron = shlex.split(args.saffron)
    if not Path(saffron[0]).exists():
        sys.exit(
            f"{saffron[0]} not found: build it with "
            "`cargo build -p saffron-multibody --example dump_dynamics`"
        )
    import pinocchio

    root = find_robots_dir()
    urdfs = sorted(root.rglob("*.urdf"))
    print(f"Pinocchio {pinocchio.__version__}, {len(urdfs)} URDFs under {root}")
    results = [compare(urdf, saffron, args.tolerance) for urdf in urdfs]
    for r in results:
        name = Path(r["urdf"]).relative_to(root)
        detail = r.get("reason", "")
        if r["status"] == "agrees" and r.get("warnings"):
            detail = "; ".join(w.split(": ", 1)[-1] for w in r["warnings"])
        print(f"{r['status']:18} {name}  {detail}")
    counts = {}
    for r in results:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    print(", ".join(f"{n} {status}" for status, n in sorted(counts.items())))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    failed = counts.get("saffron refuses", 0) + counts.get("differs", 0)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
