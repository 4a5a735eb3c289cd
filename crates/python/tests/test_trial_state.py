"""``saffron.trial_initial_state``: the perturbation of a robustness trial and its state."""

from pathlib import Path

import numpy as np

import saffron

REPO = Path(__file__).resolve().parents[3]
SCENARIO = REPO / "scenarios/biped_fall.toml"


def rotation(quat_xyzw):
    x, y, z, w = quat_xyzw
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def test_the_perturbation_is_applied_and_within_its_bounds():
    model = saffron.Model.from_urdf(REPO / "models/biped.urdf")
    s = saffron.trial_initial_state(SCENARIO, seed=3, trial=2, push=0.1)
    assert len(s["joint_offsets"]) == model.nv - 6
    for name, offset in s["joint_offsets"].items():
        assert abs(offset) < 0.03
        j = model.joints[model.joint_id(name)]
        assert abs(s["q"][j.idx_q] - s["q_nominal"][j.idx_q] - offset) < 1e-15
    assert np.all(np.abs(s["base_velocity"][:2]) < 0.1) and s["base_velocity"][2] == 0.0
    np.testing.assert_allclose(rotation(s["q"][3:7]) @ s["v"][:3], s["base_velocity"], atol=1e-15)
    assert np.all(s["v"][3:] == 0.0)


def test_a_trial_is_a_function_of_seed_and_index_only():
    a = saffron.trial_initial_state(SCENARIO, seed=3, trial=2)
    b = saffron.trial_initial_state(SCENARIO, seed=3, trial=2)
    c = saffron.trial_initial_state(SCENARIO, seed=3, trial=1)
    assert a["q"].tobytes() == b["q"].tobytes()
    assert a["q"].tobytes() != c["q"].tobytes()
