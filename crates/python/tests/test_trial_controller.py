"""``saffron.TrialController``: a robustness trial's controller, for another simulator's loop."""

from pathlib import Path

import numpy as np
import pytest

import saffron

REPO = Path(__file__).resolve().parents[3]
BIPED = REPO / "scenarios/biped_fall.toml"
G1 = REPO / "scenarios/g1_fall.toml"


def test_it_starts_from_the_trials_initial_state():
    c = saffron.TrialController(BIPED, "rcf", seed=3, trial=2, push=0.1)
    s = saffron.trial_initial_state(BIPED, seed=3, trial=2, push=0.1)
    for key in ("q_nominal", "q", "v"):
        assert getattr(c, key).tobytes() == s[key].tobytes(), key
    assert c.kind == "rcf"
    assert c.contact_frames == ["left_sole", "right_sole"]


def test_its_rcf_torques_are_the_whole_body_controllers_at_the_nominal_state():
    """Built from the scenario as the CLI builds it, RCF is the controller the scenario's
    gains give at the unperturbed state (the biped's scenario has no sole offset)."""
    c = saffron.TrialController(BIPED, "rcf", trial=1)
    model = c.model
    w = saffron.WholeBodyController(
        model, feet=c.contact_frames, sole=(0.2, 0.12), q=c.q_nominal
    )
    assert c.actuated_dofs == w.actuated_dofs
    weight = model.total_mass * -model.gravity[2]
    tau_trial = c.compute(0.0, c.q, c.v, [weight / 2, weight / 2])
    tau_own = w.compute(c.q, c.v)
    np.testing.assert_allclose(tau_trial, tau_own, rtol=1e-12, atol=1e-9)


def test_the_switching_baseline_reads_the_foot_forces():
    """``rcf-switching`` drops a foot whose normal force stays under the threshold for the
    detection delay; RCF plans its contacts and ignores the forces."""
    weight = saffron.Model.from_urdf(REPO / "models/biped.urdf").total_mass * 9.81
    for kind, changes in (("rcf-switching", True), ("rcf", False)):
        loaded = saffron.TrialController(BIPED, kind)
        unloaded = saffron.TrialController(BIPED, kind)
        q, v = loaded.q_nominal, np.zeros(loaded.model.nv)
        for k in range(50):  # 50 ms, past the 10 ms delay
            t = k * 1e-3
            a = loaded.compute(t, q, v, [weight / 2, weight / 2])
            b = unloaded.compute(t, q, v, [0.0, 0.0])
        assert (np.max(np.abs(a - b)) > 1e-3) == changes, kind


def test_a_sole_offset_gives_sole_centre_frames():
    c = saffron.TrialController(G1, "rcf")
    assert c.contact_frames == [
        "left_ankle_roll_link_sole_centre", "right_ankle_roll_link_sole_centre",
    ]
    m, d = c.model, c.model.data()
    _, ankle = saffron.frame_placement(m, d, c.q_nominal, "left_ankle_roll_link")
    _, sole = saffron.frame_placement(m, d, c.q_nominal, c.contact_frames[0])
    np.testing.assert_allclose(sole - ankle, [0.035, 0.0, -0.035], atol=1e-12)


def test_bad_arguments_name_what_is_wrong():
    with pytest.raises(ValueError, match="is not one of rcf"):
        saffron.TrialController(BIPED, "mpc")
    with pytest.raises(FileNotFoundError):
        saffron.TrialController(REPO / "scenarios/none.toml")
    c = saffron.TrialController(BIPED)
    with pytest.raises(ValueError, match="biped_fall.toml: foot_forces has 1 entries, the trial needs 2"):
        c.compute(0.0, c.q, c.v, [1.0])
