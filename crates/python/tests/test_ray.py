"""``examples/python/ray_robustness.py``: trials as Ray tasks give the CLI's per-trial rows."""

import subprocess
import sys
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install ray)")

import saffron  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
CLI = REPO / "target/release/saffron"
sys.path.insert(0, str(REPO / "examples/python"))
import ray_robustness  # noqa: E402

SCENARIO = "scenarios/biped_fall.toml"
ARGS = dict(drops=[0.3], controllers=["rcf", "joint-impedance"], trials=2, seed=7,
            push=0.1, duration=2.2)


@pytest.fixture(scope="module")
def ray_rows(tmp_path_factory):
    import os

    os.chdir(REPO)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        csv = tmp_path_factory.mktemp("ray") / "trials.csv"
        text, lines = ray_robustness.run(SCENARIO, csv=csv, quiet=True, **ARGS)
        yield text, lines, csv
    finally:
        ray.shutdown()


def test_rows_are_the_in_process_trials(ray_rows):
    _, lines, csv = ray_rows
    assert csv.read_text() == "\n".join(lines) + "\n"
    expected = [ray_robustness.HEADER]
    for drop in ARGS["drops"]:
        for controller in ARGS["controllers"]:
            for i in range(ARGS["trials"]):
                o = saffron.robustness_trial(SCENARIO, controller=controller, drop=drop,
                                             seed=ARGS["seed"], trial=i, push=ARGS["push"],
                                             duration=ARGS["duration"])
                expected.append(ray_robustness.csv_row(drop, i, controller, o))
    assert lines == expected


@pytest.mark.skipif(not CLI.exists(), reason="needs the release saffron binary")
def test_csv_and_table_equal_the_cli(ray_rows, tmp_path):
    text, lines, _ = ray_rows
    out = subprocess.run(
        [str(CLI), "robustness", SCENARIO, "--drops", ",".join(str(d) for d in ARGS["drops"]),
         "--controllers", ",".join(ARGS["controllers"]), "--trials", str(ARGS["trials"]),
         "--seed", str(ARGS["seed"]), "--push", str(ARGS["push"]),
         "--duration", str(ARGS["duration"]), "--csv", str(tmp_path / "cli.csv")],
        cwd=REPO, capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "cli.csv").read_text() == "\n".join(lines) + "\n"
    assert out.stdout.strip() == text
