"""``saffron robustness`` on Ray: every trial is a Ray task calling
``saffron.robustness_trial``.

    python examples/python/ray_robustness.py scenarios/biped_fall.toml --trials 2 \\
        --drops 0,0.4 --controllers rcf,joint-impedance --csv out/ray.csv

``ray.init()`` starts a local Ray on this machine unless ``--address`` names a cluster
(``--address auto`` on a cluster node, or ``ray://HEAD:10001``); every node needs the same
``saffron`` package and the scenario files at the same path (``--working-dir`` ships the
current directory's scenario and model files with the job). Per-trial rows are appended to
``--csv`` as the tasks finish; once all are done the file is rewritten in the CLI's order,
with the CLI's columns and number formats, so that it equals ``saffron robustness --csv``'s
file for the same arguments. The table is the CLI's Markdown table.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import ray

import saffron

#: Small defaults (16 trials, a few minutes on 2 cores); pass the CLI's for a full sweep.
DEFAULT_DROPS = "0,0.4"
DEFAULT_CONTROLLERS = "rcf,joint-impedance"
HEADER = (
    "drop,trial,controller,stands_again,tilt_deg_last_s,com_speed_last_s,"
    "peak_force_over_weight,saturated_s,lowest_com_m,settling_s"
)


@ray.remote(num_cpus=1)
def trial_task(scenario: str, controller: str, drop: float, seed: int, index: int,
               push: float, duration: Optional[float]) -> Dict:
    out = saffron.robustness_trial(scenario, controller=controller, drop=drop, seed=seed,
                                   trial=index, push=push, duration=duration)
    return dict(out)


def rust_number(x: float, digits: Optional[int] = None) -> str:
    """A float as Rust's ``{}`` (shortest, no ``.0``) or ``{:.N}`` formats it."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if digits is not None:
        return f"{x:.{digits}f}"
    if x == int(x) and abs(x) < 1e16:
        return str(int(x)) if x != 0 or math.copysign(1, x) > 0 else "-0"
    return repr(x)


def csv_row(drop: float, index: int, controller: str, o: Dict) -> str:
    return ",".join(
        [
            rust_number(drop), str(index), controller, "true" if o["stands_again"] else "false",
            rust_number(o["tilt_deg"], 2), rust_number(o["com_speed"], 4),
            rust_number(o["peak_force_ratio"], 2), rust_number(o["saturated_s"], 3),
            rust_number(o["lowest_com"], 4), rust_number(o["settling_s"], 3),
        ]
    )


def wilson(k: int, n: int) -> Tuple[float, float]:
    """The CLI's Wilson score interval (95 %)."""
    if n == 0:
        return 0.0, 1.0
    z = 1.959963984540054
    p = k / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    den = 1 + z * z / n
    lo = 0.0 if k == 0 else (centre - half) / den
    hi = 1.0 if k == n else (centre + half) / den
    return max(lo, 0.0), min(hi, 1.0)


def markdown(name: str, breaks_at: float, trials: int, drops: List[float],
             controllers: List[str], table: Dict[Tuple[int, int], int], criterion: str) -> str:
    text = (
        f"{name}: stands again after the ground breaks at {rust_number(breaks_at)} s, of {trials} "
        f"perturbed trials per cell (Wilson 95 % interval)\ncriterion: {criterion}\n\n| drop [m] |"
    )
    text += "".join(f" {c} |" for c in controllers) + "\n|---|" + "---|" * len(controllers) + "\n"
    for d, drop in enumerate(drops):
        text += f"| {rust_number(drop)} |"
        for c in range(len(controllers)):
            stood = table.get((d, c), 0)
            lo, hi = wilson(stood, trials)
            text += f" {stood}/{trials} ({100 * lo:.0f}–{100 * hi:.0f} %) |"
        text += "\n"
    return text.rstrip()


def breaks_at_of(scenario: Path) -> float:
    import tomllib

    return float(tomllib.loads(scenario.read_text())["ground"]["breaks_at"])


def run(scenario: str, drops: List[float], controllers: List[str], trials: int, seed: int = 2026,
        push: float = 0.1, duration: Optional[float] = None, csv: Optional[Path] = None,
        quiet: bool = False, resolve: bool = True) -> Tuple[str, List[str]]:
    """Submits every trial (the CLI's order: drop, controller, trial) and gathers them as they
    finish. Returns the table and the CSV lines (header first) in the CLI's order."""
    cells = [(d, c, i) for d in range(len(drops)) for c in range(len(controllers))
             for i in range(trials)]
    # Workers may run in another directory; with a shipped working directory the path is
    # relative to it.
    path = str(Path(scenario).resolve()) if resolve else scenario
    pending = {
        trial_task.remote(path, controllers[c], drops[d], seed, i, push, duration): k
        for k, (d, c, i) in enumerate(cells)
    }
    results: Dict[int, Dict] = {}
    stream = open(csv, "w") if csv else None
    if stream:
        stream.write(HEADER + "\n")
    started = time.time()
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            k = pending.pop(ref)
            results[k] = ray.get(ref)
            d, c, i = cells[k]
            line = csv_row(drops[d], i, controllers[c], results[k])
            if stream:
                stream.write(line + "\n")
                stream.flush()
            if not quiet:
                print(f"[{len(results)}/{len(cells)} {time.time() - started:.0f} s] {line}",
                      file=sys.stderr, flush=True)
    lines = [HEADER] + [
        csv_row(drops[d], i, controllers[c], results[k]) for k, (d, c, i) in enumerate(cells)
    ]
    if stream:
        stream.close()
        tmp = Path(str(csv) + ".tmp")
        tmp.write_text("\n".join(lines) + "\n")
        os.replace(tmp, csv)
    table: Dict[Tuple[int, int], int] = {}
    for k, (d, c, _) in enumerate(cells):
        table[(d, c)] = table.get((d, c), 0) + int(results[k]["stands_again"])
    criterion = results[0]["criterion"]
    text = markdown(scenario, breaks_at_of(Path(scenario)), trials, drops, controllers, table,
                    criterion)
    return text, lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", default="scenarios/biped_fall.toml")
    ap.add_argument("--drops", default=DEFAULT_DROPS)
    ap.add_argument("--controllers", default=DEFAULT_CONTROLLERS)
    ap.add_argument("--trials", type=int, default=4)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--push", type=float, default=0.1)
    ap.add_argument("--duration", type=float)
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--address", help="a Ray cluster to join (default: a local Ray)")
    ap.add_argument("--num-cpus", type=int, help="CPUs of the local Ray (default: all)")
    ap.add_argument("--working-dir", help="ship this directory to the cluster's workers")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    runtime_env = {"working_dir": args.working_dir} if args.working_dir else None
    if args.address:
        ray.init(address=args.address, runtime_env=runtime_env)
    else:
        ray.init(num_cpus=args.num_cpus, runtime_env=runtime_env, include_dashboard=False)
    drops = [float(x) for x in args.drops.split(",")]
    controllers = args.controllers.split(",")
    started = time.time()
    text, _ = run(args.scenario, drops, controllers, args.trials, args.seed, args.push,
                  args.duration, args.csv, args.quiet, resolve=not args.working_dir)
    elapsed = time.time() - started
    n = len(drops) * len(controllers) * args.trials
    print(text)
    print(f"\n{n} trials in {elapsed:.1f} s ({n / elapsed * 60:.1f} trials/min, "
          f"{ray.cluster_resources().get('CPU', 0):.0f} CPUs)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
