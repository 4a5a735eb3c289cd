"""Tests of the saffron Python package against the Rust library and Pinocchio.

- ``tests/fixtures/python/reference.json`` holds what the Rust library computes (kept current
  by the Rust test ``tests/python_reference.rs``): the package must reproduce it bit for bit.
- ``tests/fixtures/pinocchio/*.json`` hold Pinocchio's values: within 1e-9 relative.
- Scenario runs and robustness trials are compared with the ``saffron`` command's CSV when
  the release binary is built (``.ci/run`` builds it first).
"""

import csv
import io
import json
import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import saffron

REPO = Path(__file__).resolve().parents[3]
REFERENCE = json.loads((REPO / "tests/fixtures/python/reference.json").read_text())
PINOCCHIO = sorted((REPO / "tests/fixtures/pinocchio").glob("*.json"))
CLI = REPO / "target/release/saffron"
BIPED = REPO / "models/biped.urdf"
FEET = ["left_sole", "right_sole"]
SOLE = (0.20, 0.12)
TOLERANCE = 1e-9


def exact(ours, theirs):
    """Bit-for-bit equality (shape and every float64)."""
    ours = np.asarray(ours, dtype=np.float64)
    theirs = np.asarray(theirs, dtype=np.float64)
    assert ours.shape == theirs.shape
    assert ours.tobytes() == theirs.tobytes(), np.max(np.abs(ours - theirs))


def relative_error(ours, theirs):
    ours = np.asarray(ours, dtype=np.float64).ravel()
    theirs = np.asarray(theirs, dtype=np.float64).ravel()
    assert ours.shape == theirs.shape
    scale = max(np.max(np.abs(theirs), initial=0.0), 1e-3)
    return np.max(np.abs(ours - theirs), initial=0.0) / scale


def load(urdf, root):
    with _quiet():
        return saffron.Model.from_urdf(REPO / urdf, root=root)


class _quiet:
    """Fixture URDFs carry placeholder inertias: their UserWarning is expected here."""

    def __enter__(self):
        import warnings

        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("ignore", UserWarning)

    def __exit__(self, *args):
        self._catch.__exit__(*args)


# --- the Rust library, bit for bit -------------------------------------------------------


@pytest.mark.parametrize("ref", REFERENCE["robots"], ids=lambda r: r["robot"])
def test_algorithms_equal_the_rust_library_bit_for_bit(ref):
    m = load(ref["urdf"], ref["root"])
    d = m.data()
    q = m.random_configuration(ref["seed"])
    exact(q, ref["q"])
    v, a, tau = (np.array(ref[k]) for k in ("v", "a", "tau"))
    exact(m.neutral(), ref["neutral"])
    assert m.total_mass == ref["total_mass"]
    exact(saffron.crba(m, d, q), ref["crba"])
    exact(saffron.rnea(m, d, q, v, a), ref["rnea"])
    exact(saffron.aba(m, d, q, v, tau), ref["aba"])
    exact(saffron.nonlinear_effects(m, d, q, v), ref["nonlinear_effects"])
    exact(saffron.gravity_torques(m, d, q), ref["gravity_torques"])
    exact(saffron.center_of_mass(m, d, q), ref["center_of_mass"])
    exact(saffron.com_jacobian(m, d, q), ref["com_jacobian"])
    exact(saffron.centroidal_momentum_matrix(m, d, q), ref["centroidal_momentum_matrix"])
    assert saffron.kinetic_energy(m, d, q, v) == ref["kinetic_energy"]
    exact(m.integrate(q, v, ref["integrate"]["dt"]), ref["integrate"]["q_next"])
    for name, frame in ref["frames"].items():
        rotation, translation = saffron.frame_placement(m, d, q, name)
        exact(rotation, frame["rotation"])
        exact(translation, frame["translation"])
        exact(saffron.frame_jacobian(m, d, q, name), frame["jacobian"])
        # By index too.
        exact(saffron.frame_jacobian(m, d, q, m.frame_id(name)), frame["jacobian"])


def test_lists_and_non_contiguous_arrays_give_the_same_bits():
    ref = REFERENCE["robots"][0]
    m = load(ref["urdf"], ref["root"])
    d = m.data()
    q = np.array(ref["q"])
    strided = np.zeros(2 * q.size)
    strided[::2] = q
    exact(saffron.crba(m, d, ref["q"]), ref["crba"])
    exact(saffron.crba(m, d, strided[::2]), ref["crba"])


def biped_controller():
    ref = REFERENCE["controller"]
    m = saffron.Model.from_urdf(REPO / ref["urdf"])
    q = m.neutral()
    for side in ("left", "right"):
        for joint, angle in (("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)):
            q[m.joints[m.joint_id(f"{side}_{joint}_joint")].idx_q] = angle
    q0 = saffron.stand_on_ground(m, q, ref["feet"][0])
    c = saffron.WholeBodyController(m, feet=ref["feet"], sole=tuple(ref["sole"]), q=q0)
    return m, q0, c


def test_controller_torques_equal_the_rust_api_bit_for_bit():
    ref = REFERENCE["controller"]
    m, q0, c = biped_controller()
    exact(q0, ref["q0"])
    exact(c.initial_value("com"), ref["com0"])
    assert c.actuated_dofs == ref["actuated_dofs"]
    for cycle in ref["cycles"]:
        c.set_reference(
            "com", cycle["com_reference"], cycle["com_velocity"], cycle["com_acceleration"]
        )
        tau = c.compute(np.array(cycle["q"]), np.array(cycle["v"]))
        exact(tau, cycle["tau"])
        exact(c.task_error("com"), cycle["com_error"])
        assert c.status["allocation"] in ("closed-form", "clarabel")


# --- Pinocchio ------------------------------------------------------------------------


@pytest.mark.parametrize("path", PINOCCHIO, ids=lambda p: p.stem)
def test_algorithms_match_pinocchio_within_1e_9(path):
    f = json.loads(path.read_text())
    m = load(f["urdf"], f["root"])
    assert (m.nq, m.nv) == (f["nq"], f["nv"])
    ours = [(j.name, j.type, j.idx_q, j.nq, j.idx_v, j.nv) for j in m.joints]
    theirs = [(j["name"], j["type"], j["idx_q"], j["nq"], j["idx_v"], j["nv"]) for j in f["joints"]]
    assert ours == theirs
    assert relative_error([m.total_mass], [f["total_mass"]]) <= TOLERANCE
    d = m.data()
    worst = {}

    def record(name, ours, theirs):
        worst[name] = max(worst.get(name, 0.0), relative_error(ours, theirs))

    for s in f["states"]:
        q, v, a, tau = (np.array(s[k]) for k in ("q", "v", "a", "tau"))
        record("mass_matrix", saffron.crba(m, d, q), s["mass_matrix"])
        record("nonlinear_effects", saffron.nonlinear_effects(m, d, q, v), s["nonlinear_effects"])
        record("gravity_torques", saffron.gravity_torques(m, d, q), s["gravity_torques"])
        record("inverse_dynamics", saffron.rnea(m, d, q, v, a), s["inverse_dynamics"])
        record("forward_dynamics", saffron.aba(m, d, q, v, tau), s["forward_dynamics"])
        record("kinetic_energy", [saffron.kinetic_energy(m, d, q, v)], [s["kinetic_energy"]])
        record("com", saffron.center_of_mass(m, d, q), s["com"])
        record("com_jacobian", saffron.com_jacobian(m, d, q), s["com_jacobian"])
        record(
            "centroidal_momentum_matrix",
            saffron.centroidal_momentum_matrix(m, d, q),
            s["centroidal_momentum_matrix"],
        )
        for name, frame in s["frames"].items():
            rotation, translation = saffron.frame_placement(m, d, q, name)
            record("frame_translation", translation, frame["translation"])
            record("frame_rotation", rotation, frame["rotation"])
            record("frame_jacobian", saffron.frame_jacobian(m, d, q, name), frame["jacobian"])
    failing = {k: e for k, e in worst.items() if not e <= TOLERANCE}
    assert not failing, failing


# --- errors -----------------------------------------------------------------------------


def test_a_missing_urdf_raises_file_not_found_naming_it():
    with pytest.raises(FileNotFoundError, match="no_such_robot.urdf"):
        saffron.Model.from_urdf("no_such_robot.urdf")


def test_a_malformed_urdf_raises_value_error_naming_the_file(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ValueError, match="bad.urdf") as e:
        saffron.Model.from_urdf(bad)
    assert "\n" not in str(e.value)


def test_bad_root_and_locks_raise_value_error():
    with pytest.raises(ValueError, match="root: 'floating' is not one of"):
        saffron.Model.from_urdf(BIPED, root="floating")
    with pytest.raises(ValueError, match="locked joint pattern 'nope\\*' matches no movable joint"):
        saffron.Model.from_urdf(BIPED, locked_joints=["nope*"])
    m = saffron.Model.from_urdf(BIPED, locked_joints=["*ankle*"])
    assert m.nv == saffron.Model.from_urdf(BIPED).nv - 4


def test_bad_states_raise_value_error_with_the_cli_message():
    m = saffron.Model.from_urdf(BIPED)
    d = m.data()
    with pytest.raises(ValueError, match=r"biped.urdf: q has 3 entries, the model needs 32$"):
        saffron.crba(m, d, [0.0, 0.0, 1.0])
    q = m.neutral()
    q[9] = math.nan
    with pytest.raises(ValueError, match=r"q\[9\] is not finite"):
        saffron.gravity_torques(m, d, q)
    q = m.neutral()
    q[6] = 2.0
    with pytest.raises(ValueError, match="quaternion of joint 'root_joint' has norm 2"):
        saffron.center_of_mass(m, d, q)
    with pytest.raises(ValueError, match="v has 2 entries"):
        saffron.nonlinear_effects(m, d, m.neutral(), [0.0, 0.0])
    with pytest.raises(ValueError, match="no frame named 'nose'"):
        saffron.frame_jacobian(m, d, m.neutral(), "nose")
    with pytest.raises(ValueError, match="frame index 999 out of range"):
        saffron.frame_placement(m, d, m.neutral(), 999)
    with pytest.raises(ValueError, match="not an array of numbers"):
        saffron.crba(m, d, ["a"] * m.nq)


def test_data_of_another_model_is_refused():
    m1 = saffron.Model.from_urdf(BIPED)
    m2 = saffron.Model.from_urdf(BIPED)
    with pytest.raises(ValueError, match="made by another Model"):
        saffron.crba(m1, m2.data(), m1.neutral())


def test_controller_input_errors_raise_value_error():
    m = saffron.Model.from_urdf(BIPED)
    with pytest.raises(ValueError, match="kind 'pid' is not one of"):
        saffron.WholeBodyController(m, feet=FEET, sole=SOLE, kind="pid")
    with pytest.raises(ValueError, match="no frame named 'hoof'"):
        saffron.WholeBodyController(m, feet=["hoof"], sole=SOLE)
    with pytest.raises(ValueError, match="unknown gain 'com_stifness'"):
        saffron.WholeBodyController(m, feet=FEET, sole=SOLE, com_stifness=1.0)
    with pytest.raises(ValueError, match="com_stiffness = -1 must be a positive number"):
        saffron.WholeBodyController(m, feet=FEET, sole=SOLE, com_stiffness=-1.0)
    with pytest.raises(ValueError, match='saturation = "per-limb" is not one of'):
        saffron.WholeBodyController(m, feet=FEET, sole=SOLE, saturation="per-limb")
    saffron.WholeBodyController(m, feet=FEET, sole=SOLE, saturation="per-chain")
    _, q0, c = biped_controller()
    with pytest.raises(ValueError, match="position of the com reference: expected 3 values, got 2"):
        c.set_reference("com", [0.0, 0.0])
    with pytest.raises(ValueError, match="rcf controller has no foot_position\\[0\\] task"):
        c.set_reference("foot_position", [0.0, 0.0, 0.0], foot=0)
    with pytest.raises(ValueError, match="task 'elbow' is not one of"):
        c.set_reference("elbow", [0.0])
    with pytest.raises(ValueError, match="entry 1 is not finite"):
        c.set_reference("trunk", [0.0, math.inf, 0.0])
    with pytest.raises(ValueError, match="v has 3 entries, the model needs 31"):
        c.compute(q0, [0.0] * 3)
    q = q0.copy()
    q[10] = math.nan
    with pytest.raises(ValueError, match=r"q\[10\] is not finite"):
        c.compute(q, np.zeros(m.nv))


def test_scenario_errors_raise_with_the_cli_messages(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.toml"):
        saffron.run_scenario(tmp_path / "nothing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('kind = "saff"\nmodel = "../models/saff.urdf"\nduration = -1\n')
    with pytest.raises(ValueError, match="bad.toml"):
        saffron.run_scenario(bad)
    with pytest.raises(ValueError, match='controller: "pid" is not one of'):
        saffron.robustness_trial(REPO / "scenarios/biped_fall.toml", controller="pid")
    with pytest.raises(ValueError, match="robustness needs a \\[ground\\] that breaks away"):
        saffron.robustness_trial(REPO / "scenarios/biped_sine.toml")
    with pytest.raises(ValueError, match="duration 1.5: longer than the break"):
        saffron.robustness_trial(REPO / "scenarios/biped_fall.toml", duration=1.5)


# --- the controller in a loop, the simulator -------------------------------------------


def test_the_biped_stands_in_a_python_loop_and_tracks_a_com_sway():
    m, q0, c = biped_controller()
    sim = saffron.Simulator(m, feet=FEET, sole=SOLE, q=q0)
    com0 = c.initial_value("com")
    amplitude, w = 0.01, math.pi  # ±1 cm sideways at 0.5 Hz, for 2 s
    commanded, reached = [], []
    for _ in range(2000):
        t = sim.t
        ref = com0 + [0.0, amplitude * math.sin(w * t), 0.0]
        c.set_reference("com", ref, [0.0, amplitude * w * math.cos(w * t), 0.0])
        tau = c.compute(sim.q, sim.v)
        commanded.append(ref[1] - com0[1])
        reached.append(ref[1] - c.task_error("com")[1] - com0[1])
        sim.step(tau)
    commanded, reached = np.array(commanded), np.array(reached)
    assert np.ptp(reached) == pytest.approx(2 * amplitude, rel=0.2)
    assert np.corrcoef(commanded, reached)[0, 1] > 0.9
    assert np.max(np.abs(commanded - reached)) < 0.6 * amplitude
    # Still standing on both soles, carrying the robot's weight.
    assert sum(contact["in_contact"] for contact in sim.contacts) == 2
    assert sim.foot_forces.sum() == pytest.approx(m.total_mass * 9.81, rel=0.05)
    assert abs(sim.q[2] - q0[2]) < 0.02
    assert sim.t == pytest.approx(2.0)


def test_the_ground_breaks_away_at_the_given_time():
    m = saffron.Model.from_urdf(BIPED)
    sim = saffron.Simulator(m, feet=FEET, sole=SOLE, ground_breaks_at=0.05, ground_drop=0.3)
    for _ in range(40):
        sim.step()
    assert not sim.ground_broken
    for _ in range(20):
        sim.step(np.zeros(m.nv))
    assert sim.ground_broken
    assert sim.ground_height == pytest.approx(-0.3)
    with pytest.raises(ValueError, match="tau has 2 entries"):
        sim.step([0.0, 0.0])


def test_the_tree_factorization_follows_the_dense_simulation():
    runs = []
    for factorization in ["dense", "tree"]:
        m, q0, c = biped_controller()
        sim = saffron.Simulator(m, feet=FEET, sole=SOLE, q=q0, factorization=factorization)
        for _ in range(200):
            sim.step(c.compute(sim.q, sim.v))
        runs.append(sim.q.copy())
    dense, tree = runs
    assert not np.array_equal(dense, tree), "the factorization did not reach rapier"
    assert np.max(np.abs(dense - tree)) < 1e-9
    with pytest.raises(ValueError, match="factorization = 'sparse': must be 'dense' or 'tree'"):
        saffron.Simulator(m, feet=FEET, sole=SOLE, factorization="sparse")


def cli_csv(*args):
    out = subprocess.run([str(CLI), *args], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out


needs_cli = pytest.mark.skipif(not CLI.exists(), reason="needs the release saffron binary")


@needs_cli
def test_run_scenario_returns_the_cli_csv_columns(tmp_path):
    scenario = REPO / "scenarios/saff_fall.toml"
    columns = saffron.run_scenario(scenario)
    cli_csv("run", str(scenario), "--csv", str(tmp_path / "run.csv"))
    rows = list(csv.DictReader(io.StringIO((tmp_path / "run.csv").read_text())))
    assert list(columns) == list(rows[0])
    for name, values in columns.items():
        assert len(values) == len(rows)
        if values.dtype == np.float64:
            exact(values, [float(r[name]) for r in rows])
        else:
            assert [str(x).lower() for x in values] == [r[name].lower() for r in rows]


def test_a_whole_body_run_returns_its_configurations():
    scenario = REPO / "scenarios/biped_fall.toml"
    columns = saffron.run_scenario(scenario)
    q = columns["q"]
    m = saffron.Model.from_urdf(REPO / "models/biped.urdf", root="free-flyer")
    assert q.shape == (len(columns["t"]), m.nq)
    d = m.data()
    for k in [0, 999, 1250, len(q) - 1]:
        com = saffron.center_of_mass(m, d, q[k])
        expected = [columns["com_x"][k], columns["com_y"][k], columns["com_z"][k]]
        assert np.abs(com - expected).max() < 1e-12


@needs_cli
def test_a_robustness_trial_equals_the_cli_trial(tmp_path):
    scenario = REPO / "scenarios/biped_fall.toml"
    out = saffron.robustness_trial(
        scenario, controller="rcf", drop=0.2, seed=5, trial=0, duration=2.2
    )
    cli_csv(
        "robustness", "scenarios/biped_fall.toml", "--trials", "1", "--drops", "0.2",
        "--controllers", "rcf", "--seed", "5", "--duration", "2.2",
        "--csv", str(tmp_path / "trials.csv"),
    )
    row = next(csv.DictReader(io.StringIO((tmp_path / "trials.csv").read_text())))
    assert row["stands_again"] == str(out["stands_again"]).lower()
    assert row["tilt_deg_last_s"] == f"{out['tilt_deg']:.2f}"
    assert row["com_speed_last_s"] == f"{out['com_speed']:.4f}"
    assert row["peak_force_over_weight"] == f"{out['peak_force_ratio']:.2f}"
    assert row["lowest_com_m"] == f"{out['lowest_com']:.4f}"
    assert row["settling_s"] == f"{out['settling_s']:.3f}"


def test_run_scenario_releases_the_gil():
    ticks = []
    columns = {}
    scenario = REPO / "scenarios/biped_fall.toml"
    worker = threading.Thread(target=lambda: columns.update(saffron.run_scenario(scenario)))
    start = time.perf_counter()
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    elapsed = time.perf_counter() - start
    assert columns["t"][-1] == pytest.approx(4.0)
    assert elapsed > 0.2
    # Had the run held the GIL, this loop would not have ticked while it ran.
    assert len(ticks) > 0.3 * elapsed / 0.001


def test_the_readme_example_runs_and_the_biped_stands(monkeypatch):
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Python") :]
    code = section[section.index("```python") + len("```python") : section.index("```\n\n- ")]
    monkeypatch.chdir(REPO)
    namespace = {}
    exec(compile(code, "README.md", "exec"), namespace)
    sim, c = namespace["sim"], namespace["c"]
    assert sim.t == pytest.approx(1.0)
    assert abs(sim.q[2] - c.q0[2]) < 0.02
    assert namespace["M"].shape == (31, 31)


def test_the_stubs_match_the_module():
    pytest.importorskip("mypy")
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "saffron"], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
