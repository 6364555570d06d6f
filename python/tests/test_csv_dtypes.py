"""Every CSV smfel writes loads into pandas and polars with its numeric columns typed as numbers
(float or integer) and its text columns as text, including the columns that hold no value in
some or all rows (a metric a controller does not have, a study shorter than the transient, a
cell that diverged): those cells are written `NaN`, which both read as a float NaN, where an
empty cell makes polars type the column as text (issue 22).

Each file comes from a short run of the release binary (target/release/smfel); the tables are
read with each library's defaults, as a user would."""

from __future__ import annotations

import csv
import math
import os
import subprocess
from pathlib import Path

import pytest

pd = pytest.importorskip("pandas")
pl = pytest.importorskip("polars")

ROOT = Path(__file__).resolve().parents[2]
#: The binary under test; SMFEL_BINARY names another (an older build, to see this test fail).
SMFEL = Path(os.environ.get("SMFEL_BINARY", ROOT / "target" / "release" / "smfel"))
pytestmark = pytest.mark.skipif(not SMFEL.exists(), reason="needs target/release/smfel")

#: Columns of text (names, statuses, folders, reasons); empty where there is nothing to say.
TEXT = {"controller", "scenario", "status", "folder", "reason", "error", "param", "value", "joint_name",
        "criterion", "sign", "sim.controller"}
#: Columns of true/false; empty where the check does not exist (pd has no Theorem 2.2 check).
BOOLEAN_PREFIXES = ("diverged", "condition_11_holds")


def smfel(*args: str) -> None:
    got = subprocess.run([str(SMFEL), *args], cwd=ROOT, capture_output=True, text=True)
    # A diverged cell is a row, not a failure of the study: exit 0.
    assert got.returncode == 0, got.stderr


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict:
    """Every CSV of a run (the trajectory, network.csv and seconds.csv), a sweep, a compare
    study and a level study: {name: path}."""
    d = tmp_path_factory.mktemp("csv")
    run, run_pd = d / "run", d / "run_pd"
    smfel("run", "--duration", "0.3", "--no-plots", "--no-baseline", "--set", "log.network=true", "--set",
          "log.seconds=true", "--set", "scenario.sensor_noise.q_std_rad=0.001", "--out", str(run))
    smfel("run", "--duration", "0.3", "--no-plots", "--no-baseline", "--set", "sim.controller=pd", "--set",
          "log.seconds=true", "--out", str(run_pd))
    # pd first: its rows have no τc metrics, no hitting time, no Theorem 2.2 check; 0.3 s is
    # shorter than the 1 s transient, so every "after the transient" metric has no value at all.
    sweep = d / "sweep"
    smfel("sweep", "--param", "sim.controller", "--values", "pd,smfel", "--param", "nn.alpha", "--values",
          "25,300", "--duration", "0.3", "--no-report", "--out", str(sweep))
    # The same with a 0.1 s transient: pd's empty τc cells come first, smfel's numbers after.
    sweep_t = d / "sweep_t"
    smfel("sweep", "--param", "sim.controller", "--values", "pd,smfel", "--duration", "0.3",
          "--set", "metrics.transient_s=0.1", "--no-report", "--out", str(sweep_t))
    compare = d / "compare"
    smfel("compare", "--controllers", "pd,smfel", "--scenarios", "nominal,payload", "--seeds", "1", "--duration",
          "0.3", "--no-report", "--out", str(compare))
    compare_t = d / "compare_t"
    smfel("compare", "--controllers", "pd,smfel", "--scenarios", "nominal,actuator", "--seeds", "1", "--duration",
          "0.3", "--set", "metrics.transient_s=0.1", "--no-report", "--out", str(compare_t))
    # The 40 ms delay of actuator level 1 makes both controllers diverge (docs/commands.md).
    levels = d / "levels"
    smfel("compare", "--levels", "2", "--scenarios", "actuator,disturbance", "--controllers", "pd,smc", "--seeds",
          "1", "--duration", "1", "--set", "metrics.transient_s=0.5", "--out", str(levels))
    return {
        "trajectory.csv (sensor noise)": run / "trajectory.csv",
        "network.csv": run / "network.csv",
        "seconds.csv": run / "seconds.csv",
        "trajectory.csv (pd)": run_pd / "trajectory.csv",
        "seconds.csv (pd)": run_pd / "seconds.csv",
        "sweep.csv": sweep / "sweep.csv",
        "sweep_long.csv": sweep / "sweep_long.csv",
        "sweep.csv (transient 0.1 s)": sweep_t / "sweep.csv",
        "sweep_long.csv (transient 0.1 s)": sweep_t / "sweep_long.csv",
        "compare.csv": compare / "compare.csv",
        "compare_summary.csv": compare / "compare_summary.csv",
        "compare.csv (transient 0.1 s)": compare_t / "compare.csv",
        "compare_summary.csv (transient 0.1 s)": compare_t / "compare_summary.csv",
        "robustness.csv": levels / "robustness.csv",
        "leaderboard.csv": levels / "leaderboard.csv",
        "cell trajectory.csv": compare / "cells" / "nominal__smfel__seed1" / "trajectory.csv",
    }


def raw_columns(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[i] for r in body] for i, name in enumerate(header)}


def is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def kind(name: str, cells: list) -> str:
    """What a column is, from its name and its cells as written: text, boolean or number. A
    column of no values at all that is neither named text nor boolean is a number's."""
    given = [c for c in cells if c != ""]
    if name in TEXT:
        return "text"
    if name.startswith(BOOLEAN_PREFIXES) and all(c in ("true", "false") for c in given):
        return "boolean"
    if all(is_number(c) for c in given):
        return "number"
    return "text"


def test_every_csv_types_its_numbers_as_numbers_in_pandas_and_polars(files):
    problems = []
    no_value = {}  # numeric columns with no value at all: each file's count
    for label, path in files.items():
        assert path.is_file(), f"{label}: {path} was not written"
        raw = raw_columns(path)
        frame = pd.read_csv(path)
        polars = pl.read_csv(path)
        assert list(frame.columns) == list(raw) == polars.columns, label
        for name, cells in raw.items():
            k = kind(name, cells)
            p_dtype, q_dtype = frame[name].dtype, polars[name].dtype
            if k == "number":
                if "" in cells:
                    problems.append(f"{label}: `{name}` has empty cells (polars reads them as null, "
                                    f"and types the column as text when its first rows are empty)")
                if not pd.api.types.is_numeric_dtype(p_dtype) or pd.api.types.is_bool_dtype(p_dtype):
                    problems.append(f"{label}: `{name}` is {p_dtype} in pandas, not a number")
                if not (q_dtype.is_float() or q_dtype.is_integer()):
                    problems.append(f"{label}: `{name}` is {q_dtype} in polars, not a number")
                values = frame[name].to_numpy(dtype=float)
                if len(values) and all(math.isnan(v) for v in values):
                    no_value[label] = no_value.get(label, 0) + 1
                # Both read the same numbers: NaN where the table has none.
                if q_dtype.is_float() or q_dtype.is_integer():
                    other = polars[name].cast(pl.Float64).fill_null(float("nan")).to_numpy()
                    same = all((math.isnan(a) and math.isnan(b)) or a == b for a, b in zip(values, other))
                    if not same:
                        problems.append(f"{label}: `{name}` reads other numbers in pandas and polars")
            elif k == "boolean":
                if all(c == "" for c in cells):
                    continue  # no check anywhere; pandas types an all-empty column as float64
                if q_dtype != pl.Boolean:
                    problems.append(f"{label}: `{name}` is {q_dtype} in polars, not Boolean")
                if not (pd.api.types.is_bool_dtype(p_dtype) or p_dtype == object):
                    problems.append(f"{label}: `{name}` is {p_dtype} in pandas, not bool")
            else:
                if all(c == "" for c in cells):
                    continue  # nothing to say in any row (no reason, no sign); pandas: float64
                if q_dtype != pl.String:
                    problems.append(f"{label}: `{name}` is {q_dtype} in polars, not String")
                if not (pd.api.types.is_string_dtype(p_dtype) or p_dtype == object):
                    problems.append(f"{label}: `{name}` is {p_dtype} in pandas, not text")
    assert not problems, "\n".join(problems)
    # The studies shorter than their transient have metrics with no value in every row, and
    # they were checked above (the case polars types as text when written empty).
    for label in ("sweep.csv", "sweep_long.csv", "compare.csv", "compare_summary.csv"):
        assert no_value.get(label, 0) >= 1, f"{label}: no numeric column without values was checked"


def test_no_value_is_nan_and_values_stay_honest(files):
    """`NaN` stands for no value only where there is none: every cell with a 0.1 s transient
    has its RMS e; the saturation share exists with the actuator scenario only; pd has no
    network, so no weight norms; the level study's diverged cells are marked so."""
    cmp = pd.read_csv(files["compare.csv (transient 0.1 s)"])
    assert cmp["rms_e_rad"].notna().all() and (cmp["rms_e_rad"] > 0).all()
    assert cmp[cmp["scenario"] == "nominal"]["saturation_share"].isna().all()
    assert cmp[cmp["scenario"] == "actuator"]["saturation_share"].notna().all()
    polars = pl.read_csv(files["compare.csv (transient 0.1 s)"])
    assert polars.filter(pl.col("scenario") == "nominal")["saturation_share"].is_nan().all()
    assert polars["saturation_share"].null_count() == 0
    long = pl.read_csv(files["sweep_long.csv (transient 0.1 s)"])
    assert long.filter(pl.col("value") == "pd")["w1_norm_at_end"].is_nan().all()
    assert long.filter(pl.col("value") == "smfel")["w1_norm_at_end"].is_finite().all()
    assert long["rms_e_after_rad"].is_finite().all()
    rob = pd.read_csv(files["robustness.csv"])
    assert rob["diverged"].any(), "the level study has a diverged cell"
    assert rob["rms_e_rad"].dtype == float
