"""smfel from Python: sliding-mode feedback-error-learning neurocontrol of robot arms, with
MuJoCo 2.2 in the loop.

The same experiments as the ``smfel`` command line, through the Rust library (never by
calling the binary):

* ``smfel.run(model, ...)`` -> ``Run``: one experiment, its summary (the ``summary.json``
  dict), its trajectory (numpy arrays by the CSV's column names) and its claims; with ``out``
  the same files as ``smfel run``, without it nothing is written.
* ``smfel.run(model, controller=obj)``: a controller written in Python, stepped by the Rust
  loop (``obj.control(t, q, dq, q_des, dq_des) -> tau``).
* ``smfel.batch(runs)``: many configurations in parallel in Rust, the GIL released, one
  table back.
* ``smfel.check``, ``smfel.sweep``, ``smfel.compare``: the studies, as pandas data frames
  with the columns of their CSVs.

Errors are ``smfel.ConfigError`` (naming the key), ``smfel.ModelError``, ``smfel.RunError``
(``smfel.ControllerError`` for a Python controller, naming the step) and
``smfel.OutputError``, all ``smfel.SmfelError``. Ctrl-C raises ``KeyboardInterrupt``.
"""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _smfel
from ._smfel import (
    ConfigError,
    ControllerError,
    ModelError,
    OutputError,
    RunError,
    SmfelError,
)

__version__: str = _smfel.__version__
MUJOCO_VERSION: str = _smfel.MUJOCO_VERSION

__all__ = [
    "run",
    "batch",
    "check",
    "sweep",
    "compare",
    "Run",
    "SmfelError",
    "ConfigError",
    "ModelError",
    "RunError",
    "ControllerError",
    "OutputError",
    "DEFAULT_MODEL",
]

#: The model ``smfel run`` uses when none is given (relative to the working directory).
DEFAULT_MODEL = "models/two_link.xml"

PathLike = Union[str, "os.PathLike[str]"]


def _sets(config: Any, overrides: Optional[Mapping[str, Any]], duration: Optional[float]):
    """The config file and the ``--set`` overrides of ``config``, ``overrides``, ``duration``."""
    sets: List[str] = []
    config_file = None
    if config is None:
        pass
    elif isinstance(config, Mapping):
        sets += _smfel.sets_of(dict(config))
    elif isinstance(config, (str, os.PathLike)):
        config_file = os.fspath(config)
    else:
        raise TypeError(f"config: expected a dict or a path, not {type(config).__name__}")
    if overrides is not None:
        if not isinstance(overrides, Mapping):
            raise TypeError(
                f"overrides: expected a dict such as {{'nn.alpha': 25}}, not {type(overrides).__name__}"
            )
        sets += _smfel.sets_of(dict(overrides))
    if duration is not None:
        sets += _smfel.sets_of({"sim.duration_s": float(duration)})
    return config_file, sets


class Run:
    """One finished experiment.

    Attributes:
        summary: the ``summary.json`` dict (the same keys and values; NaN and infinities as
            the strings ``"NaN"``, ``"inf"``, ``"-inf"``, as the file holds them).
        trajectory: the ``trajectory.csv`` columns by name, numpy arrays (float64; ``phase``
            int64), every ``log.every``-th step; ``None`` with ``log.trajectory = "none"`` or
            when the run wrote its files to ``out`` (read ``out/trajectory.csv`` then, or use
            ``Run.to_pandas()``, which does).
        claims: the paper's claims as the summary lists them (``summary["claims"]``).
        status: the run's status (``summary["status"]["state"]``): ``"completed"`` or
            ``"diverged"``.
        out: the output folder, or ``None`` for a run kept in memory.
    """

    def __init__(self, summary: Dict[str, Any], trajectory: Optional[Dict[str, np.ndarray]], out: Optional[str]):
        self.summary = summary
        self.trajectory = trajectory
        self.out = out

    @property
    def claims(self) -> List[Dict[str, Any]]:
        return self.summary.get("claims", [])

    @property
    def status(self) -> str:
        return self.summary["status"]["state"]

    def _columns(self) -> Dict[str, np.ndarray]:
        if self.trajectory is not None:
            return self.trajectory
        if self.out is not None and os.path.exists(os.path.join(self.out, "trajectory.csv")):
            import pandas as pd

            from ._studies import _exact_csv

            frame = pd.read_csv(os.path.join(self.out, "trajectory.csv"), **_exact_csv())
            return {c: frame[c].to_numpy() for c in frame.columns}
        raise RunError("this run kept no trajectory (log.trajectory = \"none\")")

    def to_pandas(self):
        """The trajectory as a ``pandas.DataFrame`` (the CSV's columns, in order)."""
        import pandas as pd

        return pd.DataFrame(self._columns(), copy=False)

    def to_polars(self):
        """The trajectory as a ``polars.DataFrame`` (the CSV's columns, in order)."""
        import polars as pl

        return pl.DataFrame(self._columns())

    def __repr__(self) -> str:
        controller = self.summary.get("config", {}).get("sim", {}).get("controller")
        where = f", out={self.out!r}" if self.out else ""
        return f"<smfel.Run {controller} {self.status}, {self.summary.get('rows')} rows{where}>"


def run(
    model: PathLike = DEFAULT_MODEL,
    config: Union[None, PathLike, Mapping[str, Any]] = None,
    *,
    overrides: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    plots: bool = True,
    baseline: bool = True,
    plant: str = "mujoco",
    controller: Any = None,
) -> Run:
    """Run one experiment, as ``smfel run`` does.

    Arguments:
        model: the MJCF model (default ``models/two_link.xml``); its preset
            ``configs/<name>.toml`` is laid over the built-in defaults, as on the command line.
        config: a TOML config file laid over the defaults (``--config FILE``), or a dict
            applied key by key as overrides (``{"nn": {"alpha": 25}}`` or
            ``{"nn.alpha": 25}``).
        overrides: keys to override, ``{"nn.alpha": 25}`` (``--set nn.alpha=25``, repeatable),
            applied after ``config``.
        duration: simulated seconds (``--duration S``, overrides ``sim.duration_s``).
        out: output folder (``--out DIR``): the same files as ``smfel run`` (trajectory.csv,
            summary.json, the figures). Without it nothing is written to disk: the trajectory
            is kept in memory, there are no figures, and ``log.network`` / ``log.seconds``
            (which write files) are refused.
        force: overwrite results already in ``out`` (``--force``).
        plots: draw the PNG figures and report.html into ``out`` (``--no-plots`` is
            ``plots=False``).
        baseline: run the PD-alone comparison (``--no-baseline`` is ``baseline=False``); its
            claims then read n/a.
        plant: ``"mujoco"`` (default) or ``"analytic"`` (``--plant``).
        controller: an object with ``control(self, t, q, dq, q_des, dq_des) -> tau`` (numpy
            float64 arrays in, one torque per joint out), stepped by the Rust loop every
            control step, with the GIL held, instead of ``sim.controller``. The four arrays
            are reused from step to step (copy one to keep it). An exception, a torque of the
            wrong shape or a non-finite torque stops the run and raises (ControllerError
            names the step). The summary records ``sim.controller = "python"``.

    Returns:
        a ``Run``: ``summary``, ``trajectory``, ``claims``, ``to_pandas()``, ``to_polars()``.

    Raises:
        ConfigError: a config key is unknown, of the wrong type or out of range (named).
        ModelError: the model cannot be loaded or driven.
        ControllerError: the Python controller returned something unusable (the step named).
        OutputError: ``out`` cannot be used (it holds results and ``force`` is off, ...).
        KeyboardInterrupt: Ctrl-C; with ``out`` the folder holds what ``smfel run`` leaves
            (the summary marked interrupted).
        RunError: any other failure.
    """
    config_file, sets = _sets(config, overrides, duration)
    if not baseline:
        sets.append("sim.baseline=false")
    summary_json, trajectory, out_dir = _smfel.run(
        os.fspath(model),
        config_file,
        sets,
        None if out is None else os.fspath(out),
        force,
        plots,
        plant,
        controller,
    )
    columns = None
    if trajectory is not None:
        names, arrays, phase = trajectory
        columns = dict(zip(names, arrays))
        if phase is not None:
            columns["phase"] = phase
    return Run(json.loads(summary_json), columns, out_dir)


def _flat_metrics(i: int, summary: Dict[str, Any]) -> List[Dict[str, Any]]:
    rows = []
    joints = summary.get("joints", [])
    for j, m in enumerate(summary.get("metrics", [])):
        row: Dict[str, Any] = {
            "run": i,
            "joint": j + 1,
            "joint_name": joints[j] if j < len(joints) else None,
            "status": summary["status"]["state"],
            "error": None,
            "rows": summary["rows"],
        }
        for k, v in m.items():
            row[k] = float(v) if isinstance(v, str) else v
        rows.append(row)
    return rows


def batch(
    runs: Iterable[Union[Mapping[str, Any], None]],
    *,
    threads: Optional[int] = None,
    summaries: bool = False,
):
    """Run many experiments in parallel in Rust, the GIL released, and return one table.

    Arguments:
        runs: one dict per run, with the keys of ``smfel.run``: ``model``, ``config``,
            ``overrides``, ``duration``, ``baseline``, ``plant`` (all optional). A controller
            written in Python cannot take part (it needs the GIL: run it with ``smfel.run``).
        threads: worker threads (default: one per core, rayon's pool).
        summaries: also return the list of summary dicts (``None`` for a run that failed).

    Returns:
        a pandas DataFrame in long format, one row per run and joint: ``run`` (its index in
        ``runs``), ``joint`` (the joint's number from 1, root to tip, as in ``compare``'s
        table), ``joint_name`` (the MJCF's name, ``summary["joints"]``), ``status``, ``error``
        (the message of a run that failed, which then has one row with ``joint`` and
        ``joint_name`` missing, ``joint`` then of pandas' nullable ``Int64``), ``rows``, then
        every key of the summary's ``metrics`` (NaN as float). With ``summaries=True``, ``(frame, [summary, ...])``.

    Nothing is written to disk (each run is kept in memory, without its trajectory). Ctrl-C
    stops the runs and raises ``KeyboardInterrupt``.
    """
    import pandas as pd

    specs = []
    for spec in runs:
        spec = dict(spec or {})
        unknown = set(spec) - {"model", "config", "overrides", "duration", "baseline", "plant"}
        if unknown:
            raise TypeError(f"batch: unknown keys {sorted(unknown)} in a run")
        config_file, sets = _sets(spec.get("config"), spec.get("overrides"), spec.get("duration"))
        if not spec.get("baseline", True):
            sets.append("sim.baseline=false")
        specs.append((os.fspath(spec.get("model", DEFAULT_MODEL)), config_file, sets, spec.get("plant", "mujoco")))
    results = _smfel.batch(specs, threads)
    rows: List[Dict[str, Any]] = []
    kept: List[Optional[Dict[str, Any]]] = []
    for i, (summary_json, error) in enumerate(results):
        if summary_json is None:
            kind, message = error
            rows.append({"run": i, "joint": None, "joint_name": None, "status": "failed",
                         "error": f"{kind}: {message}", "rows": 0})
            kept.append(None)
            continue
        summary = json.loads(summary_json)
        kept.append(summary)
        rows.extend(_flat_metrics(i, summary))
    frame = pd.DataFrame(rows)
    if "joint" in frame.columns and frame["joint"].isna().any():
        # A failed run's row has no joint: numbers and a missing value, pandas' nullable
        # integers (int64 otherwise, as compare.csv's column reads).
        frame["joint"] = frame["joint"].astype("Int64")
    return (frame, kept) if summaries else frame


from ._studies import check, compare, sweep  # noqa: E402
