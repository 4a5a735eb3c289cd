"""What crossing the Python boundary costs a control cycle.

Times `WholeBodyController.compute(q, v)` called from a Python loop against the same cycle
run in a Rust loop inside the extension (`time_rust_cycles`), on the biped standing, in the
same process, interleaved in rounds so that both see the same machine load. Prints the
medians and their ratio.

    python crates/python/bench/boundary_overhead.py [--cycles 2000] [--rounds 5]
"""

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import saffron

REPO = Path(__file__).resolve().parents[3]


def biped():
    m = saffron.Model.from_urdf(REPO / "models/biped.urdf")
    q = m.neutral()
    for side in ("left", "right"):
        for joint, angle in (("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)):
            q[m.joints[m.joint_id(f"{side}_{joint}_joint")].idx_q] = angle
    q0 = saffron.stand_on_ground(m, q, "left_sole")
    c = saffron.WholeBodyController(m, feet=["left_sole", "right_sole"], sole=(0.2, 0.12), q=q0)
    return m, q0, c


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    m, q0, c = biped()
    # A state near the stance, as a loop sees it.
    v = 0.01 * np.sin(np.arange(m.nv, dtype=np.float64))
    q = m.integrate(q0, v, 0.01)
    python_ns, rust_ns = [], []
    clock = time.perf_counter_ns
    compute = c.compute
    for _ in range(3):
        compute(q, v)
    for _ in range(args.rounds):
        rust_ns += c.time_rust_cycles(q, v, args.cycles)
        for _ in range(args.cycles):
            start = clock()
            compute(q, v)
            python_ns.append(clock() - start)
    status = c.status["allocation"]
    rust = statistics.median(rust_ns) / 1e3
    python = statistics.median(python_ns) / 1e3
    print(f"biped whole-body RCF cycle ({status} allocation), {len(rust_ns)} cycles each")
    print(f"  Rust loop   median {rust:8.2f} us")
    print(f"  Python loop median {python:8.2f} us")
    print(f"  ratio {python / rust:.3f} (boundary overhead {python - rust:+.2f} us per cycle)")


if __name__ == "__main__":
    main()
