"""The studies: ``smfel.check``, ``smfel.sweep``, ``smfel.compare``.

A sweep and a compare study are run by the library into a folder, as ``smfel sweep`` and
``smfel compare`` do (each cell is a full run with its files), and their CSV tables are read
back with pandas (every number parsed to the double it was written from). Without
``out`` the folder is a temporary one, removed afterwards: the data frame is all that stays,
and its ``folder`` column (which names each point's or cell's folder) is ``None``.
"""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any, Dict, Mapping, Optional, Sequence, Union

from . import _smfel

PathLike = Union[str, "os.PathLike[str]"]


def _exact_csv() -> Dict[str, Any]:
    """pandas' options that parse every number of a CSV to the double it was written from (the
    default from pandas 3 on, `float_precision="round_trip"` before)."""
    import pandas as pd

    return {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def _read_csv(path: str):
    import pandas as pd

    _EXACT = _exact_csv()
    return pd.read_csv(path, **_EXACT)


#: ``smfel.check``'s columns, in the order of the table ``smfel check`` prints (quantity,
#: worst |Δ| and its unit, worst rel, tolerance, verdict), then ``skipped``.
CHECK_COLUMNS = ("quantity", "worst_abs", "unit", "worst_rel", "tolerance", "verdict", "skipped")


def _forget_folders(frame):
    """A study run in a temporary folder, now removed: its ``folder`` column names nothing."""
    if "folder" in frame.columns:
        frame["folder"] = None
    return frame


def check(model: PathLike = "models/two_link.xml", *, states: int = 500, seed: int = 2022):
    """The analytic chain model against the engine at random states, as ``smfel check``.

    Arguments:
        model: the MJCF model.
        states: number of random states (``--states``).
        seed: seed of the random states (``--seed``).

    Returns:
        a pandas DataFrame, one row per compared quantity in the table's order, its columns
        in the order of the table ``smfel check`` prints: ``quantity``, ``worst_abs`` and its
        ``unit`` (the table's "worst |Δ|"), ``worst_rel`` (NaN where the table shows "-"),
        ``tolerance`` (on ``worst_rel`` when there is one, else on ``worst_abs``), ``verdict``
        (``"Pass"``, ``"Fail"``, ``"Skipped"``), then ``skipped`` (a bool);
        ``frame.attrs`` holds ``pass``, ``notes``, ``states``, ``seed``, ``joints``.
        (``smfel check`` writes no CSV: these are its report's rows.)

    Raises:
        ModelError: the model cannot be loaded or its arm is not a serial chain of hinges.
    """
    import pandas as pd

    report = json.loads(_smfel.check(os.fspath(model), states, seed))
    rows = report["rows"]
    # The table's order (the rows are JSON objects, whose keys come back sorted), any key the
    # library adds later after it.
    extra = [k for k in (rows[0] if rows else {}) if k not in CHECK_COLUMNS]
    frame = pd.DataFrame(rows, columns=list(CHECK_COLUMNS) + extra)
    for key in ("pass", "notes", "states", "seed", "joints"):
        frame.attrs[key] = report[key]
    return frame


def _values(values: Any):
    if isinstance(values, str):
        return [v.strip() for v in values.split(",") if v.strip()]
    return [_smfel.sets_of({"v": v})[0][2:] for v in values]


def sweep(
    param: Union[str, Mapping[str, Any]],
    values: Optional[Sequence[Any]] = None,
    model: PathLike = "models/two_link.xml",
    config: Union[None, PathLike, Mapping[str, Any]] = None,
    *,
    overrides: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    plots: bool = False,
    plant: str = "mujoco",
):
    """Sweep one or more config keys, as ``smfel sweep``: every combination of the values, each
    point a full run (in parallel), one row of ``sweep.csv`` per point.

    Arguments:
        param: the dotted key (``"nn.alpha"``) with ``values`` (a list, or ``"5,25,100"``), or a
            dict of keys to their values for a grid (``{"nn.alpha": [5, 25], "nn.hidden": [5,
            10]}``).
        model, config, overrides, duration, plant: as for ``smfel.run``.
        out: the sweep's folder (``sweep.csv`` and one sub-folder per point), kept. Without
            it a temporary folder, removed once the table is read: nothing is kept, and the
            ``folder`` column is ``None`` in every row.
        force: overwrite results in ``out``.
        plots: draw each point's figures (``smfel sweep --plots``).

    Returns:
        ``sweep.csv`` as a pandas DataFrame (its columns, its numbers to the bit).

    Raises:
        ConfigError: a key or value is refused (named). OutputError: ``out`` cannot be used.
        KeyboardInterrupt: Ctrl-C.
    """
    from . import _sets

    if isinstance(param, Mapping):
        axes = [(k, _values(v)) for k, v in param.items()]
    else:
        if values is None:
            raise TypeError("sweep: give the values of the key, e.g. sweep('nn.alpha', [5, 25])")
        axes = [(param, _values(values))]
    config_file, sets = _sets(config, overrides, duration)
    if out is not None:
        return _read_csv(_smfel.sweep(os.fspath(model), config_file, sets, axes, os.fspath(out), force, plots, plant))
    with tempfile.TemporaryDirectory(prefix="smfel-sweep-") as tmp:
        path = _smfel.sweep(os.fspath(model), config_file, sets, axes, os.path.join(tmp, "sweep"), False, plots, plant)
        return _forget_folders(_read_csv(path))


def compare(
    model: PathLike = "models/two_link.xml",
    config: Union[None, PathLike, Mapping[str, Any]] = None,
    *,
    controllers: Optional[Sequence[str]] = None,
    scenarios: Optional[Sequence[str]] = None,
    seeds: Union[None, str, Sequence[int]] = None,
    overrides: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
    plant: str = "mujoco",
    threshold_rad: float = 0.01,
    settle_band_rad: float = 0.01,
):
    """Controllers x scenarios x seeds, as ``smfel compare`` (its default study unless narrowed).

    Arguments:
        controllers: controller names (``--controllers``), default every registered one.
        scenarios: scenario names (``--scenarios``), default the default study's.
        seeds: ``"1..5"``, ``"1,2,3"`` or a list of ints (``--seeds``).
        model, config, overrides, duration, plant: as for ``smfel.run``.
        out: the study's folder, kept. Without it a temporary folder, removed once the tables
            are read: nothing is kept, and the ``folder`` column is ``None`` in every row.
        threshold_rad, settle_band_rad: ``--threshold``, ``--settle-band``.

    Returns:
        ``compare.csv`` as a pandas DataFrame (one row per cell and joint, its columns);
        ``frame.attrs["summary"]`` is ``compare_summary.csv`` as a DataFrame.

    Raises:
        ConfigError: an unknown controller, scenario or key (named). OutputError: ``out``.
        KeyboardInterrupt: Ctrl-C.
    """
    from . import _sets

    config_file, sets = _sets(config, overrides, duration)
    if seeds is not None and not isinstance(seeds, str):
        seeds = ",".join(str(int(s)) for s in seeds)

    def go(folder: str, force: bool):
        cells, summary = _smfel.compare(
            os.fspath(model), config_file, sets, folder,
            None if controllers is None else list(controllers),
            None if scenarios is None else list(scenarios),
            seeds, force, plant, threshold_rad, settle_band_rad,
        )
        frame = _read_csv(cells)
        frame.attrs["summary"] = _read_csv(summary)
        return frame

    if out is not None:
        return go(os.fspath(out), force)
    with tempfile.TemporaryDirectory(prefix="smfel-compare-") as tmp:
        return _forget_folders(go(os.path.join(tmp, "compare"), False))
