#!/usr/bin/env python3
"""Whole-body RCF on the humanoids of example-robot-data: Talos (reduced and full), Romeo and
iCub, standing and falling.

Their URDFs are not shipped with Saffron (their licences differ from its own), so this script
finds them in an installed example-robot-data (PyPI), writes two scenarios per robot into
`--out` (default `target/humanoids/`): `ROBOT_stand.toml` (firm ground, 3 s) and
`ROBOT_fall.toml` (the ground breaks away at 1 s and drops 0.3 m, 4 s), runs both with
`saffron run`, then `saffron robustness ROBOT_fall.toml --drops 0.3` on perturbed trials, and
prints one table: which robot stands, and in how many trials it stands again after the drop.

Each scenario is derived from the robot's own files, by a rule:
- the initial posture is the SRDF's `half_sitting` state;
- the feet are the URDF's sole frames; the sole rectangle is measured from the collision mesh
  of the link carrying the sole frame (the bounding box, in the sole frame, of the mesh
  vertices within 5 mm of its lowest point), and its centre becomes `sole_offset`;
- Romeo's fingers, thumbs and hands are locked (they move no mass the controller can use);
- everything else is the scenario defaults: RCF, gains and sampling caps designed at load.

    python3 tools/example_robot_data/humanoids.py                 # needs PyPI the first time
    python3 tools/example_robot_data/humanoids.py --trials 10 --saffron target/release/saffron

Without example-robot-data importable, it makes a virtual environment (`--venv`, default
`~/.cache/saffron-example-robot-data`, the same as check_all.py), installs it there and runs
again inside it. Not part of CI: it needs PyPI and some minutes.
"""

import argparse
import json
import math
import os
import re
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from check_all import find_robots_dir  # noqa: E402

ROBOTS = {
    "talos": {
        "urdf": "talos_data/robots/talos_reduced.urdf",
        "srdf": "talos_data/srdf/talos.srdf",
        "feet": ["left_sole_link", "right_sole_link"],
        "locked": [],
    },
    "talos_full": {
        "urdf": "talos_data/robots/talos_full_v2.urdf",
        "srdf": "talos_data/srdf/talos.srdf",
        "feet": ["left_sole_link", "right_sole_link"],
        "locked": [],
    },
    "romeo": {
        "urdf": "romeo_description/urdf/romeo.urdf",
        "srdf": "romeo_description/srdf/romeo.srdf",
        "feet": ["l_sole", "r_sole"],
        "locked": ["*Finger*", "*Thumb*", "LHand", "RHand"],
    },
    "icub": {
        "urdf": "icub_description/robots/icub_reduced.urdf",
        "srdf": "icub_description/srdf/icub.srdf",
        "feet": ["l_sole", "r_sole"],
        "locked": [],
    },
}

DROP = 0.3


def ensure_example_robot_data(venv_dir: Path) -> None:
    """Re-runs this script inside a virtual environment holding example-robot-data."""
    if find_robots_dir() is not None:
        return
    python = venv_dir / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv_dir)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "-q", "example-robot-data"], check=True)
    os.execv(str(python), [str(python), *sys.argv])


# --- rotations and poses -------------------------------------------------------------------

def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def apply(rotation, translation, point):
    return [sum(rotation[i][k] * point[k] for k in range(3)) + translation[i] for i in range(3)]


def apply_inverse(rotation, translation, point):
    d = [point[i] - translation[i] for i in range(3)]
    return [sum(rotation[k][i] * d[k] for k in range(3)) for i in range(3)]


def origin_of(element):
    """(rotation, translation) of an element's <origin> (identity when absent)."""
    origin = element.find("origin") if element is not None else None
    xyz = [float(x) for x in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    rpy = [float(x) for x in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    return rpy_matrix(*rpy), xyz


# --- mesh vertices (what the rapier backend reads: STL, COLLADA with node transforms) --------

def stl_vertices(path: Path):
    data = path.read_bytes()
    count = struct.unpack("<I", data[80:84])[0]
    if len(data) == 84 + 50 * count:
        out = []
        for i in range(count):
            v = struct.unpack("<12f", data[84 + 50 * i: 84 + 50 * i + 48])
            out += [list(v[3:6]), list(v[6:9]), list(v[9:12])]
        return out
    return [[float(x) for x in line.split()[1:4]]
            for line in data.decode(errors="replace").splitlines() if line.strip().startswith("vertex")]


def local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def collada_vertices(path: Path):
    root = ET.parse(path).getroot()
    unit = next((float(e.get("meter")) for e in root.iter() if local(e.tag) == "unit" and e.get("meter")), 1.0)
    positions = {}
    for geometry in (e for e in root.iter() if local(e.tag) == "geometry"):
        for array in (e for e in geometry.iter() if local(e.tag) == "float_array"):
            if "position" in array.get("id", "").lower():
                numbers = [float(x) for x in array.text.split()]
                positions.setdefault(geometry.get("id"), []).extend(
                    numbers[i:i + 3] for i in range(0, len(numbers) - 2, 3))

    def matmul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]

    def step(element):
        n = [float(x) for x in element.text.split()]
        kind = local(element.tag)
        m = [[float(i == j) for j in range(4)] for i in range(4)]
        if kind == "translate":
            for i in range(3):
                m[i][3] = n[i]
        elif kind == "scale":
            for i in range(3):
                m[i][i] = n[i]
        elif kind == "rotate":
            x, y, z, degrees = n
            norm = math.sqrt(x * x + y * y + z * z) or 1.0
            x, y, z, a = x / norm, y / norm, z / norm, math.radians(degrees)
            c, s, t = math.cos(a), math.sin(a), 1 - math.cos(a)
            m[:3] = [[t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0],
                     [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0],
                     [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0]]
        elif kind == "matrix":
            m = [n[4 * i:4 * i + 4] for i in range(4)]
        return m

    placed = []

    def walk(node, transform):
        for child in node:
            if local(child.tag) in ("translate", "rotate", "scale", "matrix"):
                transform = matmul(transform, step(child))
        for child in node:
            kind = local(child.tag)
            if kind == "instance_geometry":
                for p in positions.get(child.get("url", "").lstrip("#"), []):
                    placed.append([sum(transform[i][k] * p[k] for k in range(3)) + transform[i][3]
                                   for i in range(3)])
            elif kind == "node":
                walk(child, transform)

    identity = [[float(i == j) for j in range(4)] for i in range(4)]
    for scene in (e for e in root.iter() if local(e.tag) == "visual_scene"):
        walk(scene, identity)
    vertices = placed or [p for points in positions.values() for p in points]
    return [[unit * x for x in p] for p in vertices]


def mesh_file(filename: str, share: Path, urdf: Path) -> Path:
    if filename.startswith("package://"):
        return share / filename[len("package://"):]
    return urdf.parent / filename


# --- the scenario of one robot ---------------------------------------------------------------

def half_sitting(srdf: Path, joints: set, locked_names: set) -> dict:
    root = ET.parse(srdf).getroot()
    for state in root.iter("group_state"):
        if state.get("name") == "half_sitting":
            return {j.get("name"): float(j.get("value")) for j in state.iter("joint")
                    if j.get("name") in joints and j.get("name") not in locked_names
                    and " " not in j.get("value").strip() and float(j.get("value")) != 0.0}
    raise SystemExit(f"{srdf}: no half_sitting group_state")


def sole_rectangle(urdf_root, urdf: Path, share: Path, sole: str):
    """(length, width, centre) of the sole, measured in the sole frame from the collision mesh of
    the link the sole frame is fixed to."""
    joint = next(j for j in urdf_root.findall("joint") if j.find("child").get("link") == sole)
    parent = joint.find("parent").get("link")
    link = next(l for l in urdf_root.findall("link") if l.get("name") == parent)
    joint_r, joint_t = origin_of(joint)
    points = []
    for collision in link.iter("collision"):
        mesh = collision.find("geometry/mesh")
        if mesh is None:
            continue
        path = mesh_file(mesh.get("filename"), share, urdf)
        vertices = stl_vertices(path) if path.suffix.lower() == ".stl" else collada_vertices(path)
        scale = [float(x) for x in mesh.get("scale", "1 1 1").split()]
        c_r, c_t = origin_of(collision)
        for v in vertices:
            in_link = apply(c_r, c_t, [v[i] * scale[i] for i in range(3)])
            points.append(apply_inverse(joint_r, joint_t, in_link))
    if not points:
        raise SystemExit(f"{urdf}: link '{parent}' has no collision mesh to measure the sole from")
    bottom = min(p[2] for p in points)
    near = [p for p in points if p[2] <= bottom + 0.005]
    xs, ys = [p[0] for p in near], [p[1] for p in near]
    length, width = max(xs) - min(xs), max(ys) - min(ys)
    centre = [(max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2, bottom]
    return length, width, centre


def toml_value(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return repr(round(value, 6))


def scenario_text(name: str, spec: dict, robots: Path, duration: float, ground: bool) -> str:
    urdf = robots / spec["urdf"]
    share = robots.parents[1]
    urdf_root = ET.parse(urdf).getroot()
    joints = {j.get("name") for j in urdf_root.findall("joint")}
    locked = {j for j in joints if any(re.fullmatch(p.replace("*", ".*"), j) for p in spec["locked"])}
    soles = [sole_rectangle(urdf_root, urdf, share, foot) for foot in spec["feet"]]
    length, width = max(s[0] for s in soles), max(s[1] for s in soles)
    centres = [s[2] for s in soles]
    # One offset serves every foot: the feet's common centre, its lateral part only when the
    # feet agree on it (frames not mirrored), else 0 (mirrored feet, centred on their frames).
    centre = [sum(c[i] for c in centres) / len(centres) for i in range(3)]
    if max(c[1] for c in centres) - min(c[1] for c in centres) > 0.002:
        centre[1] = 0.0
    posture = half_sitting(robots / spec["srdf"], joints, locked)
    lines = [
        f"# {name} from example-robot-data under whole-body RCF, written by",
        "# tools/example_robot_data/humanoids.py: posture = the SRDF's half_sitting; sole measured",
        f"# from the feet's collision meshes ({length:.3f} x {width:.3f} m; lateral centres "
        + ", ".join(f"{c[1]:+.4f}" for c in centres) + " m).",
        'kind = "whole-body"',
        f"model = {toml_value(str(urdf))}",
        'root = "free-flyer"',
        'simulator = "rapier"',
        f"duration = {duration}",
        "dt = 0.001",
        "[robot]",
        f"feet = {toml_value(spec['feet'])}",
        f"sole = {{ length = {length:.4f}, width = {width:.4f} }}",
        f"sole_offset = [{centre[0]:.4f}, {centre[1]:.4f}, {centre[2]:.4f}]",
        "friction = 0.8",
        f"package_path = {toml_value([str(share)])}",
    ]
    if spec["locked"]:
        lines.append(f"locked_joints = {toml_value(spec['locked'])}")
    lines.append("[robot.initial_posture]")
    lines += [f"{joint} = {value}" for joint, value in posture.items()]
    lines += ["[controller]", 'kind = "rcf"']
    if ground:
        lines += ["[ground]", "breaks_at = 1.0", f"drop = {DROP}"]
    return "\n".join(lines) + "\n"


# --- running them ----------------------------------------------------------------------------

def final_line(stdout: str) -> str:
    lines = [line for line in stdout.splitlines() if line.startswith("final:")]
    return lines[-1][len("final: "):] if lines else ""


def run(saffron: list, *args) -> subprocess.CompletedProcess:
    return subprocess.run([*saffron, *args], capture_output=True, text=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--saffron", default=None, help="the saffron binary (default: cargo run --release)")
    parser.add_argument("--out", type=Path, default=REPO / "target" / "humanoids")
    parser.add_argument("--trials", type=int, default=5, help="perturbed trials of the 0.3 m drop")
    parser.add_argument("--robots", default=",".join(ROBOTS), help="comma-separated: " + ", ".join(ROBOTS))
    parser.add_argument("--venv", type=Path, default=Path.home() / ".cache" / "saffron-example-robot-data")
    args = parser.parse_args()
    ensure_example_robot_data(args.venv)
    robots = find_robots_dir()
    saffron = [args.saffron] if args.saffron else [
        "cargo", "run", "--quiet", "--release", "--manifest-path", str(REPO / "Cargo.toml"),
        "-p", "saffron-cli", "--"]
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.robots.split(","):
        spec = ROBOTS[name]
        stand, fall = args.out / f"{name}_stand.toml", args.out / f"{name}_fall.toml"
        stand.write_text(scenario_text(name, spec, robots, 3.0, ground=False))
        fall.write_text(scenario_text(name, spec, robots, 4.0, ground=True))
        standing = run(saffron, "run", str(stand))
        falling = run(saffron, "run", str(fall))
        trials = run(saffron, "robustness", str(fall), "--drops", str(DROP), "--trials", str(args.trials),
                     "--controllers", "rcf", "--duration", "4", "--json")
        if trials.returncode == 0:
            cell = json.loads(trials.stdout)["controllers"]["rcf"][str(DROP)]
            again = f"{cell['stood']}/{cell['trials']}"
        else:
            again = "error: " + trials.stderr.strip().splitlines()[-1]
        describe = lambda p: final_line(p.stdout) if p.returncode == 0 else p.stderr.strip().splitlines()[-1]
        rows.append((name, describe(standing), describe(falling), again))
        print(f"{name}: stand: {rows[-1][1]}\n  fall {DROP} m: {rows[-1][2]}\n  stands again: {again}", flush=True)
    table = ["| robot | standing, at 3 s | unperturbed 0.3 m fall, at 4 s | stands again after 0.3 m (perturbed trials) |",
             "|---|---|---|---|"]
    table += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} |" for r in rows]
    report = "\n".join(table)
    (args.out / "report.md").write_text(report + "\n")
    print("\n" + report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
