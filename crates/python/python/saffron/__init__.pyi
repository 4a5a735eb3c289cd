"""Typed interface of the ``saffron`` package (the extension module ``saffron._saffron``).

Conventions: SI units, z up, gravity (0, 0, -9.81). A free-flyer's configuration is
``q = [x, y, z, qx, qy, qz, qw, joint positions]`` and its velocity
``v = [base linear, base angular (both in the base frame), joint velocities]``. Jacobians are
6×nv, linear rows first, at the frame origin with world-aligned axes (LOCAL_WORLD_ALIGNED).

Inputs are 1-D float64 arrays (contiguous float64 NumPy arrays are read in place; anything
else is converted). Outputs are new float64 arrays. Bad input raises ``ValueError`` (or
``FileNotFoundError`` for a missing file) with a one-line message naming the file and the
item; an internal error raises ``RuntimeError``.
"""

import pathlib
from os import PathLike
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "Data",
    "Frame",
    "Joint",
    "Model",
    "Simulator",
    "TrialController",
    "WholeBodyController",
    "__version__",
    "aba",
    "center_of_mass",
    "centroidal_momentum_matrix",
    "com_jacobian",
    "crba",
    "frame_jacobian",
    "frame_placement",
    "gravity_torques",
    "kinetic_energy",
    "nonlinear_effects",
    "rnea",
    "robustness_trial",
    "run_scenario",
    "stand_on_ground",
    "trial_initial_state",
]

_ArrayLike = npt.ArrayLike
_Vector = npt.NDArray[np.float64]
_Matrix = npt.NDArray[np.float64]
_FrameRef = Union[str, int]
_Path = Union[str, "PathLike[str]"]
_ControllerKind = Literal["rcf", "absolute-com", "joint-impedance"]
_TaskName = Literal["com", "foot_position", "foot_orientation", "trunk", "posture"]

@final
class Joint:
    """One joint: where its coordinates sit in ``q`` and ``v``."""

    name: str
    type: str
    idx_q: int
    nq: int
    idx_v: int
    nv: int
    parent: Optional[int]

@final
class Frame:
    """A frame: a link (also those merged through fixed joints) or a point on a body."""

    name: str
    body: Optional[int]

@final
class Data:
    """The buffers the algorithms of one model write; make it with ``Model.data()``."""

@final
class Model:
    """An immutable multibody model."""

    @staticmethod
    def from_urdf(
        path: _Path,
        root: str = "free-flyer",
        locked_joints: Optional[Sequence[str]] = None,
        locked_angles: Optional[Mapping[str, float]] = None,
        strict_inertia: bool = False,
    ) -> Model:
        """Load a URDF. ``root``: ``fixed``, ``free-flyer``, ``prismatic-x|y|z``,
        ``revolute-x|y|z``, ``prismatic:X,Y,Z`` or ``revolute:X,Y,Z``. ``locked_joints``: names
        or ``*``/``?`` patterns welded at ``locked_angles`` (default 0). Non-physical inertias
        load as written with a ``UserWarning`` unless ``strict_inertia``.

        Raises ``FileNotFoundError`` for a missing file, ``ValueError`` for a bad URDF."""
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> pathlib.Path: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def joints(self) -> List[Joint]:
        """Joints in depth-first order."""
    @property
    def frames(self) -> List[Frame]: ...
    @property
    def total_mass(self) -> float: ...
    @property
    def gravity(self) -> _Vector: ...
    def frame_id(self, name: str) -> Optional[int]: ...
    def joint_id(self, name: str) -> Optional[int]: ...
    def neutral(self) -> _Vector:
        """Zero joints, identity base."""
    def random_configuration(self, seed: int) -> _Vector:
        """Joints uniform within their limits (±π where unbounded), free-flyer position in
        [-1, 1]³, a uniformly random unit quaternion; the same as the Rust
        ``random_configuration`` with ``StdRng::seed_from_u64(seed)``."""
    def integrate(self, q: _ArrayLike, v: _ArrayLike, dt: float) -> _Vector:
        """``q ⊕ v·dt``."""
    def data(self) -> Data: ...

def crba(m: Model, d: Data, q: _ArrayLike) -> _Matrix:
    """Joint-space inertia matrix M(q), nv×nv."""

def rnea(m: Model, d: Data, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike) -> _Vector:
    """Inverse dynamics τ = M(q) a + h(q, v)."""

def aba(m: Model, d: Data, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike) -> _Vector:
    """Forward dynamics: accelerations under the joint forces ``tau``."""

def nonlinear_effects(m: Model, d: Data, q: _ArrayLike, v: _ArrayLike) -> _Vector:
    """Coriolis, centrifugal and gravity terms h(q, v)."""

def gravity_torques(m: Model, d: Data, q: _ArrayLike) -> _Vector:
    """Gravity torques g(q)."""

def center_of_mass(m: Model, d: Data, q: _ArrayLike) -> _Vector:
    """Centre of mass, world frame (3)."""

def com_jacobian(m: Model, d: Data, q: _ArrayLike) -> _Matrix:
    """CoM Jacobian, 3×nv."""

def frame_placement(m: Model, d: Data, q: _ArrayLike, frame: _FrameRef) -> Tuple[_Matrix, _Vector]:
    """``(R, p)``: the frame's rotation (3×3) and position (3) in the world."""

def frame_jacobian(m: Model, d: Data, q: _ArrayLike, frame: _FrameRef) -> _Matrix:
    """Frame Jacobian, 6×nv, linear rows first, LOCAL_WORLD_ALIGNED."""

def centroidal_momentum_matrix(m: Model, d: Data, q: _ArrayLike) -> _Matrix:
    """A_G, 6×nv, linear rows first, about the CoM, world axes."""

def kinetic_energy(m: Model, d: Data, q: _ArrayLike, v: _ArrayLike) -> float:
    """½ vᵀ M(q) v."""

def stand_on_ground(m: Model, q: _ArrayLike, stance: str) -> _Vector:
    """``q`` turned and lowered so that the frame ``stance`` is level and the lowest body
    frame is on z = 0."""

@final
class WholeBodyController:
    """A whole-body controller (RCF by default) for your own loop.

    Task coordinates (world axes; foot 0 is the stance foot):

    - ``com``: CoM relative to the stance foot (absolute for ``absolute-com``), 3 values;
    - ``foot_position`` (``foot=i``): foot i relative to the stance foot, i ≥ 1 (absolute,
      every foot, for ``absolute-com``), 3 values;
    - ``foot_orientation`` (``foot=i``, i ≥ 1) and ``trunk``: rotation vector
      ``log(R_stanceᵀ R)`` in the stance foot's axes, 3 values;
    - ``posture``: the actuated joints' positions, in DoF order.

    Each reference starts at the task's value at the state the controller is built at.
    Gain keywords are a scenario's ``[controller]`` keys: ``com_stiffness``,
    ``com_damping_horizontal``, ``com_damping_vertical``, ``foot_stiffness``,
    ``foot_damping``, ``orientation_stiffness``, ``orientation_damping``,
    ``posture_stiffness``, ``posture_damping``, ``posture_weight``, ``damping_cap``,
    ``stiffness_cap``, ``gain_margin``.
    """

    def __new__(
        cls,
        model: Model,
        feet: Sequence[str],
        sole: Tuple[float, float],
        kind: _ControllerKind = "rcf",
        q: Optional[_ArrayLike] = None,
        v: Optional[_ArrayLike] = None,
        trunk: Optional[str] = None,
        friction: float = 0.8,
        dt: float = 0.001,
        **gains_kw: Union[float, str],
    ) -> WholeBodyController:
        """Build at ``(q, v)`` (default: the neutral configuration standing on the first
        foot, at rest). Releases the GIL while the gains are designed."""
    def set_reference(
        self,
        task: _TaskName,
        position: _ArrayLike,
        velocity: Optional[_ArrayLike] = None,
        acceleration: Optional[_ArrayLike] = None,
        foot: Optional[_FrameRef] = None,
    ) -> None:
        """Set a task's reference for the next cycles (velocity, acceleration default 0)."""
    def compute(self, q: _ArrayLike, v: _ArrayLike) -> _Vector:
        """One control cycle: the torques of ``actuated_dofs`` (GIL held; tens of µs)."""
    def time_rust_cycles(self, q: _ArrayLike, v: _ArrayLike, cycles: int) -> List[float]:
        """Benchmark helper: the time (ns) of each of ``cycles`` cycles at ``(q, v)`` run in a
        Rust loop, without crossing the boundary."""
    def reset_references(self) -> None: ...
    def reference(self, task: _TaskName, foot: Optional[_FrameRef] = None) -> _Vector: ...
    def initial_value(self, task: _TaskName, foot: Optional[_FrameRef] = None) -> _Vector: ...
    def task_error(self, task: _TaskName, foot: Optional[_FrameRef] = None) -> _Vector:
        """``x_ref − x`` at the last cycle's state."""
    @property
    def status(self) -> Dict[str, Any]:
        """``allocation`` (``closed-form``, ``clarabel``, ``failed``), ``iterations``,
        ``reduced_accuracy``, ``task_errors`` (name → norm), ``total_error``."""
    @property
    def tasks(self) -> List[str]: ...
    @property
    def actuated_dofs(self) -> List[int]: ...
    @property
    def kind(self) -> str: ...
    @property
    def feet(self) -> List[str]: ...
    @property
    def q0(self) -> _Vector: ...
    @property
    def loop_design(self) -> Dict[str, float]:
        """Sampling caps and the sampled loop's spectral radii (flight, stance)."""

@final
class TrialController:
    """The controller of one ``saffron robustness`` trial, built as the CLI builds it (same
    gains, references and, for ``rcf-switching`` and ``inverse-dynamics``, the same
    force-threshold contact detection), with the trial's model and initial state: for running
    the trial in another simulator."""

    def __new__(
        cls,
        scenario: _Path,
        controller: str = "rcf",
        seed: int = 2026,
        trial: int = 0,
        push: float = 0.1,
    ) -> TrialController:
        """Trial ``trial``'s controller (``--seed``, ``--push``) of kind ``controller`` (a
        ``saffron robustness --controllers`` name). Releases the GIL while the gains are
        designed."""
    def compute(
        self, t: float, q: _ArrayLike, v: _ArrayLike, foot_forces: Sequence[float]
    ) -> _Vector:
        """One cycle at the scenario's time ``t`` and state ``(q, v)``, with the ground's normal
        force on each foot (N, in ``contact_frames`` order): the actuated joint torques, one
        per entry of ``actuated_dofs``."""
    @property
    def model(self) -> Model:
        """The trial's model (with a frame at each sole centre when the scenario has a
        ``sole_offset``)."""
    @property
    def contact_frames(self) -> List[str]:
        """The controller's contact frames, one per foot, the stance foot first."""
    @property
    def q_nominal(self) -> _Vector:
        """The unperturbed standing configuration the references come from."""
    @property
    def q(self) -> _Vector:
        """The trial's perturbed initial configuration."""
    @property
    def v(self) -> _Vector:
        """The trial's initial velocity (the push)."""
    @property
    def actuated_dofs(self) -> List[int]:
        """The DoFs (indices into ``v``) the torques drive, in their order."""
    @property
    def kind(self) -> str:
        """The controller kind."""

@final
class Simulator:
    """Rapier simulation of a robot on sole boxes over a ground that can break away."""

    def __new__(
        cls,
        model: Model,
        feet: Sequence[str],
        sole: Tuple[float, float],
        q: Optional[_ArrayLike] = None,
        v: Optional[_ArrayLike] = None,
        dt: float = 0.001,
        friction: float = 0.8,
        substeps: int = 4,
        ground_breaks_at: Optional[float] = None,
        ground_drop: float = 0.0,
        collision_shapes: bool = False,
        factorization: str = "dense",
    ) -> Simulator: ...
    def step(self, tau: Optional[_ArrayLike] = None) -> None:
        """One step under ``tau``: nv generalized forces or one per actuated DoF."""
    def set_state(self, q: _ArrayLike, v: _ArrayLike) -> None: ...
    @property
    def q(self) -> _Vector: ...
    @property
    def v(self) -> _Vector: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def ground_broken(self) -> bool: ...
    @property
    def ground_height(self) -> Optional[float]: ...
    @property
    def contacts(self) -> List[Dict[str, Any]]:
        """Per contact body: ``body``, ``in_contact``, ``normal_force`` (N, world)."""
    @property
    def foot_forces(self) -> _Vector:
        """Vertical ground force on each foot, N."""

def run_scenario(path: _Path) -> Dict[str, np.ndarray]:
    """Run a scenario file as ``saffron run`` does; its CSV's columns by name, and for a
    whole-body scenario ``"q"``: the configuration at each row, shape ``(rows, nq)``. Releases
    the GIL while it simulates; a run that stops early raises ``RuntimeError``."""

def robustness_trial(
    scenario: _Path,
    controller: str = "rcf",
    drop: float = 0.0,
    seed: int = 2026,
    trial: int = 0,
    push: float = 0.1,
    duration: Optional[float] = None,
) -> Dict[str, Any]:
    """One trial of ``saffron robustness`` (``--seed``, ``--push``, ``--duration``): keys
    ``stands_again``, ``tilt_deg``, ``com_speed``, ``peak_force_ratio``, ``saturated_s``,
    ``lowest_com``, ``settling_s``, ``criterion``. Releases the GIL while it simulates."""

def trial_initial_state(
    scenario: _Path,
    seed: int = 2026,
    trial: int = 0,
    push: float = 0.1,
) -> Dict[str, Any]:
    """The perturbation of trial ``trial`` of ``saffron robustness`` and the state it starts
    from: keys ``q_nominal`` (the unperturbed standing configuration, the controller's
    references), ``q``, ``v`` (the perturbed initial state), ``base_offset``,
    ``base_velocity`` (world) and ``joint_offsets`` (joint name → rad)."""
