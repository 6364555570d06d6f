"""Type stubs of the Python package smfel (see smfel/__init__.py for the docs)."""

import os
from typing import Any, Dict, Iterable, List, Literal, Mapping, Optional, Protocol, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

PathLike = Union[str, os.PathLike[str]]
ConfigLike = Union[None, PathLike, Mapping[str, Any]]

__version__: str
MUJOCO_VERSION: str
DEFAULT_MODEL: str

class SmfelError(Exception): ...
class ConfigError(SmfelError): ...
class ModelError(SmfelError): ...
class RunError(SmfelError): ...
class ControllerError(RunError): ...
class OutputError(SmfelError): ...

class PythonController(Protocol):
    """What ``smfel.run(controller=...)`` steps: one torque per joint from the measured state
    and the reference (the arrays are reused from step to step)."""

    def control(
        self,
        t: float,
        q: npt.NDArray[np.float64],
        dq: npt.NDArray[np.float64],
        q_des: npt.NDArray[np.float64],
        dq_des: npt.NDArray[np.float64],
    ) -> npt.ArrayLike: ...

class Run:
    summary: Dict[str, Any]
    trajectory: Optional[Dict[str, npt.NDArray[Any]]]
    out: Optional[str]
    def __init__(
        self, summary: Dict[str, Any], trajectory: Optional[Dict[str, npt.NDArray[Any]]], out: Optional[str]
    ) -> None: ...
    @property
    def claims(self) -> List[Dict[str, Any]]: ...
    @property
    def status(self) -> str: ...
    def to_pandas(self) -> Any: ...
    def to_polars(self) -> Any: ...

def run(
    model: PathLike = ...,
    config: ConfigLike = None,
    *,
    overrides: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    plots: bool = True,
    baseline: bool = True,
    plant: Literal["mujoco", "analytic"] = "mujoco",
    controller: Optional[PythonController] = None,
) -> Run: ...
@overload
def batch(
    runs: Iterable[Optional[Mapping[str, Any]]], *, threads: Optional[int] = None, summaries: Literal[False] = False
) -> Any:
    """One pandas DataFrame, a row per run and joint: ``run``, ``joint`` (the number from 1, as
    in ``compare``), ``joint_name``, ``status``, ``error``, ``rows``, then the summary's
    ``metrics``."""
    ...
@overload
def batch(
    runs: Iterable[Optional[Mapping[str, Any]]], *, threads: Optional[int] = None, summaries: Literal[True]
) -> Tuple[Any, List[Optional[Dict[str, Any]]]]: ...
def check(model: PathLike = ..., *, states: int = 500, seed: int = 2022) -> Any:
    """``smfel check`` as a pandas DataFrame, the rows and columns in the order of its table:
    ``quantity``, ``worst_abs``, ``unit``, ``worst_rel``, ``tolerance``, ``verdict``,
    ``skipped``; ``attrs``: ``pass``, ``notes``, ``states``, ``seed``, ``joints``."""
    ...
def sweep(
    param: Union[str, Mapping[str, Any]],
    values: Optional[Sequence[Any]] = None,
    model: PathLike = ...,
    config: ConfigLike = None,
    *,
    overrides: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    plots: bool = False,
    plant: Literal["mujoco", "analytic"] = "mujoco",
) -> Any:
    """``sweep.csv`` as a pandas DataFrame; without ``out`` its ``folder`` column is ``None``
    (the temporary folder is removed)."""
    ...
def compare(
    model: PathLike = ...,
    config: ConfigLike = None,
    *,
    controllers: Optional[Sequence[str]] = None,
    scenarios: Optional[Sequence[str]] = None,
    seeds: Union[None, str, Sequence[int]] = None,
    overrides: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    plant: Literal["mujoco", "analytic"] = "mujoco",
    threshold_rad: float = 0.01,
    settle_band_rad: float = 0.01,
) -> Any:
    """``compare.csv`` as a pandas DataFrame (``attrs["summary"]``: ``compare_summary.csv``);
    without ``out`` its ``folder`` column is ``None`` (the temporary folder is removed)."""
    ...
