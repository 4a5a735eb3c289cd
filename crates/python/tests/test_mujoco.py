"""The biped in MuJoCo (``examples/python/saffron_mujoco.py``): the state conversion between
MuJoCo's and Saffron's conventions, checked through the mass matrix, the kinetic energy and
the configuration integration."""

import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco)")

import saffron  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "examples/python"))
import saffron_mujoco as smj  # noqa: E402

BIPED = REPO / "models/biped.urdf"
TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def loaded():
    return smj.load(BIPED)


def test_same_bodies_masses_and_dimensions(loaded):
    model, mj, _ = loaded
    assert (mj.nq, mj.nv) == (model.nq, model.nv)
    assert abs(float(mj.body_mass.sum()) - model.total_mass) < 1e-12 * model.total_mass


@pytest.mark.parametrize("seed", range(8))
def test_mass_matrix_matches_crba_after_the_permutation(loaded, seed):
    model, mj, smap = loaded
    q = model.random_configuration(seed)
    data = mujoco.MjData(mj)
    data.qpos[:] = smap.qpos_from_saffron(q)
    assert np.array_equal(smap.q_from_mujoco(data.qpos), q)
    ours = saffron.crba(model, model.data(), q)
    theirs = smap.mass_matrix_to_saffron(q, smj.full_mass_matrix(mj, data))
    error = np.max(np.abs(ours - theirs)) / np.max(np.abs(ours))
    assert error <= TOLERANCE, error


@pytest.mark.parametrize("seed", range(4))
def test_velocity_conversion_keeps_kinetic_energy_and_integration(loaded, seed):
    model, mj, smap = loaded
    q = model.random_configuration(seed)
    v = np.random.default_rng(seed).uniform(-1.0, 1.0, model.nv)
    data = mujoco.MjData(mj)
    smap.set_mujoco_state(data, q, v)
    back_q, back_v = smap.state_from_mujoco(data)
    np.testing.assert_allclose(back_q, q, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back_v, v, rtol=0, atol=1e-14)
    m_mj = smj.full_mass_matrix(mj, data)
    energy_mj = 0.5 * data.qvel @ m_mj @ data.qvel
    energy = saffron.kinetic_energy(model, model.data(), q, v)
    assert abs(energy_mj - energy) <= TOLERANCE * energy
    # q ⊕ v·dt agrees in both conventions when the base does not rotate (Saffron integrates
    # the free-flyer on SE(3), MuJoCo its position and orientation apart: with a base angular
    # velocity ω they differ by O(|ω| |v| dt²)).
    dt = 1e-3
    v[3:6] = 0.0
    smap.set_mujoco_state(data, q, v)
    qpos = data.qpos.copy()
    mujoco.mj_integratePos(mj, qpos, data.qvel, dt)
    np.testing.assert_allclose(smap.q_from_mujoco(qpos), model.integrate(q, v, dt), atol=1e-14)


def test_no_inertia_clamped(loaded):
    """MuJoCo clamps principal inertias below mjMINVAL; the biped has none that small."""
    _, mj, _ = loaded
    moving = [b for b in range(1, mj.nbody) if mj.body_mass[b] > 0]
    assert min(float(np.min(mj.body_inertia[b])) for b in moving) > 1e-8


@pytest.mark.parametrize("scenario", ["biped_fall.toml", "g1_fall.toml"])
def test_sole_boxes_sit_on_the_contact_frames_and_every_link_collides(scenario):
    """The G1's soles are offset from its ankle frames and its links collide through their
    URDF meshes (found through ``package://`` as the rapier backend finds them)."""
    import mujoco_crosscheck as mc

    sc = mc.Scenario.load(REPO / "scenarios" / scenario)
    trial = saffron.TrialController(sc.path, "rcf")
    model, frames = trial.model, trial.contact_frames
    world = mc.MujocoWorld(sc, model, frames, drop=0.4)
    q = model.random_configuration(3)
    world.map.set_mujoco_state(world.data, q, np.zeros(model.nv))
    mujoco.mj_forward(world.mj, world.data)
    for frame in frames:
        g = mujoco.mj_name2id(world.mj, mujoco.mjtObj.mjOBJ_GEOM, frame + "_box")
        R, p = saffron.frame_placement(model, model.data(), q, frame)
        centre = p + R @ [0.0, 0.0, mc.SOLE_THICKNESS / 2]
        np.testing.assert_allclose(world.data.geom_xpos[g], centre, atol=1e-12)
        np.testing.assert_allclose(world.data.geom_xmat[g].reshape(3, 3), R, atol=1e-12)
    colliding = {int(world.mj.geom_bodyid[g]) for g in range(world.mj.ngeom)
                 if world.mj.geom_contype[g] and world.mj.geom_bodyid[g] != 0}
    moving = {b for b in range(1, world.mj.nbody) if world.mj.body_mass[b] > 0}
    assert colliding == moving
