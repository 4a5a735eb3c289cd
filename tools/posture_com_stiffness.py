"""The CoM stiffness that a whole-body scenario's joint posture springs give its robot standing
on its soles, next to the CoM task's own stiffness.

With both feet fixed, the motions left are ``v = N z`` (``N`` a basis of the null space of the
feet's Jacobians ``J_c``). A posture stiffness ``K_p`` on every actuated joint stores
``½ zᵀ Nᵀ Sᵀ K_p S N z``; the least of it that moves the CoM by ``δ`` along the unit axis ``e``
is ``½ K_e δ²`` with

    K_e = K_p / (eᵀ J N (Nᵀ Sᵀ S N)⁻¹ Nᵀ Jᵀ e)        (J: the CoM Jacobian)

the stiffness the posture springs alone oppose to a CoM displacement along ``e`` when every
other joint is free to adjust (a lower bound on what the robot shows). Near straight legs
``K_z`` is large: a small CoM drop needs large knee and hip angles.

    python tools/posture_com_stiffness.py scenarios/g1_fall.toml [--posture-stiffness 200]

Needs the Python package (``pip install ./crates/python``).
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

import numpy as np

import saffron

#: The library's defaults (``WholeBodyGains::default``), for scenarios that do not set them.
DEFAULT_POSTURE_STIFFNESS = 200.0
DEFAULT_COM_STIFFNESS = 5000.0


def posture_com_stiffness(scenario: Path, posture_stiffness: float) -> np.ndarray:
    """``(K_x, K_y, K_z)``, N/m, at the scenario's nominal standing configuration."""
    trial = saffron.TrialController(scenario, "rcf")
    model, data, q = trial.model, trial.model.data(), trial.q_nominal
    contacts = np.vstack(
        [np.asarray(saffron.frame_jacobian(model, data, q, f)) for f in trial.contact_frames]
    )
    _, singular, vt = np.linalg.svd(contacts)
    rank = int(np.sum(singular > 1e-9 * singular[0]))
    null = vt[rank:].T
    selection = np.zeros((len(trial.actuated_dofs), model.nv))
    selection[np.arange(len(trial.actuated_dofs)), trial.actuated_dofs] = 1.0
    actuated = selection @ null
    com = np.asarray(saffron.com_jacobian(model, data, q)) @ null
    compliance = com @ np.linalg.solve(actuated.T @ actuated, com.T)
    return posture_stiffness / np.diag(compliance)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--posture-stiffness", type=float, default=None,
                    help="N·m/rad (default: the scenario's, else the library's 200)")
    args = ap.parse_args()
    gains = tomllib.loads(args.scenario.read_text()).get("controller", {})
    kp = args.posture_stiffness or float(gains.get("posture_stiffness", DEFAULT_POSTURE_STIFFNESS))
    k_com = float(gains.get("com_stiffness", DEFAULT_COM_STIFFNESS))
    k = posture_com_stiffness(args.scenario, kp)
    print(f"{args.scenario}: posture stiffness {kp:g} N·m/rad on every actuated joint gives the "
          f"CoM, feet fixed, at least {k[0]:.0f} / {k[1]:.0f} / {k[2]:.0f} N/m (x / y / z); "
          f"the CoM task: {k_com:g} N/m (z ratio {k[2] / k_com:.1f})")


if __name__ == "__main__":
    main()
