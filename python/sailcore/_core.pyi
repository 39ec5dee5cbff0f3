"""Type stubs of the Rust extension module (rust/sailcore-py)."""

from typing import Any, Callable, Optional, Sequence, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "SailcoreError", "IntegrationError", "SingularMassError", "ModalBody", "Simulator",
    "fe_default_parameters", "fe_analyze", "fe_frequency_table", "run_batch",
]

class SailcoreError(Exception): ...
class IntegrationError(SailcoreError): ...
class SingularMassError(IntegrationError): ...

@final
class ModalBody:
    def __new__(
        cls,
        nodes: npt.ArrayLike,
        mass: npt.ArrayLike,
        modes: npt.ArrayLike,
        omega: npt.ArrayLike,
        *,
        rotations: Optional[npt.ArrayLike] = None,
        area: Optional[npt.ArrayLike] = None,
        normals: Optional[npt.ArrayLike] = None,
        probes: Optional[dict[str, int]] = None,
        parents: Optional[Sequence[int]] = None,
        normalize: bool = False,
    ) -> "ModalBody": ...
    @property
    def n_modes(self) -> int: ...
    @property
    def n_nodes(self) -> int: ...
    def modes(self) -> np.ndarray: ...
    def rotations(self) -> Optional[np.ndarray]: ...
    def parents(self) -> list[int]: ...
    def mass_properties(self) -> tuple[float, np.ndarray, np.ndarray]: ...
    def modal_mass(self) -> np.ndarray: ...

@final
class Simulator:
    def __new__(
        cls,
        body: ModalBody,
        formulation: str,
        loads: Sequence[tuple[Any, ...]],
        stiffness_table: Optional[tuple[npt.ArrayLike, npt.ArrayLike, float]] = None,
        prescribed_omega: Optional[Callable[[float], Sequence[float]]] = None,
        prescribed_omega_dot: Optional[Callable[[float], Sequence[float]]] = None,
        prescribed_acceleration: Optional[Callable[[float], Sequence[float]]] = None,
    ) -> "Simulator": ...
    @property
    def n_modes(self) -> int: ...
    @property
    def formulation(self) -> str: ...
    @property
    def probe_names(self) -> list[str]: ...
    @property
    def prescribed(self) -> bool: ...
    def get_state(self) -> tuple[float, np.ndarray]: ...
    def set_state(self, t: float, y: Sequence[float]) -> None: ...
    def set_controls(
        self,
        force: Optional[Sequence[float]] = None,
        torque: Optional[Sequence[float]] = None,
        modal_force: Optional[Sequence[float]] = None,
    ) -> None: ...
    def run(
        self,
        t_end: float,
        rtol: float,
        atol: float,
        t_eval: Optional[Sequence[float]] = None,
        max_step: Optional[float] = None,
        first_step: Optional[float] = None,
        max_steps: Optional[int] = None,
        method: str = "RK45",
    ) -> tuple[dict[str, Any], Optional[BaseException]]: ...
    def step(
        self,
        dt: float,
        substeps: int = 1,
        force: Optional[Sequence[float]] = None,
        torque: Optional[Sequence[float]] = None,
        modal_force: Optional[Sequence[float]] = None,
    ) -> None: ...
    def invariants(self) -> tuple[float, np.ndarray, np.ndarray]: ...

def fe_default_parameters() -> dict[str, Any]: ...
def fe_analyze(
    params: dict[str, Any],
    pressure: float,
    n_modes: int,
    inertia_relief: bool = False,
    follower: bool = False,
    verbose: bool = False,
    reference: str = "pretensioned",
) -> dict[str, Any]: ...
def fe_frequency_table(
    params: dict[str, Any],
    loads: Sequence[float],
    pressure: float,
    n_modes: int,
    inertia_relief: bool = True,
    verbose: bool = False,
) -> dict[str, Any]: ...
def run_batch(
    simulator: Simulator,
    t0: Sequence[float],
    y0: npt.NDArray[np.float64],
    t_end: Sequence[float],
    rtol: float,
    atol: float,
    t_eval: Optional[Sequence[float]] = None,
    max_step: Optional[float] = None,
    first_step: Optional[float] = None,
    max_steps: Optional[int] = None,
    controls: Optional[Sequence[tuple[Sequence[float], Sequence[float], Sequence[float]]]] = None,
    n_threads: int = 0,
    method: str = "RK45",
) -> list[tuple[dict[str, Any], Optional[BaseException]]]: ...
