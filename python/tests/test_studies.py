"""smfel.check, smfel.sweep and smfel.compare against the binary's tables for the same study:
the same columns, the same numbers (the folder column aside, which names where each ran)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pandas as pd
import pytest

import smfel

ROOT = Path(__file__).resolve().parents[2]
MODEL = str(ROOT / "models" / "two_link.xml")
SMFEL = ROOT / "target" / "release" / "smfel"
needs_binary = pytest.mark.skipif(not SMFEL.exists(), reason="needs target/release/smfel")


@pytest.fixture(autouse=True)
def at_root():
    old = os.getcwd()
    os.chdir(ROOT)
    yield
    os.chdir(old)


def read(path) -> pd.DataFrame:
    from smfel._studies import _exact_csv

    _EXACT = _exact_csv()
    return pd.read_csv(path, **_EXACT)


def test_check_rows_pass_on_the_paper_arm():
    frame = smfel.check(MODEL, states=20)
    assert "quantity" in frame.columns and "verdict" in frame.columns
    assert frame.attrs["pass"] is True and frame.attrs["states"] == 20
    assert set(frame["verdict"]) <= {"Pass", "Skipped"} and len(frame) >= 5
    with pytest.raises(smfel.ModelError):
        smfel.check("no/such/model.xml")


@needs_binary
def test_sweep_equals_the_binary_sweep_csv(tmp_path):
    frame = smfel.sweep("nn.alpha", [5, 25], MODEL, duration=0.3)
    subprocess.run(
        [str(SMFEL), "sweep", MODEL, "--param", "nn.alpha", "--values", "5,25", "--duration", "0.3",
         "--out", str(tmp_path / "bin")],
        check=True, capture_output=True,
    )
    cli = read(tmp_path / "bin" / "sweep.csv")
    assert list(frame.columns) == list(cli.columns)
    pd.testing.assert_frame_equal(frame.drop(columns="folder"), cli.drop(columns="folder"), check_exact=True)
    with pytest.raises(smfel.ConfigError, match="nn.alpah"):
        smfel.sweep("nn.alpah", [5], MODEL, duration=0.3)


@needs_binary
def test_compare_equals_the_binary_compare_csv(tmp_path):
    frame = smfel.compare(MODEL, controllers=["pd", "smfel"], scenarios=["nominal"], seeds=[1], duration=0.3,
                          out=tmp_path / "py")
    subprocess.run(
        [str(SMFEL), "compare", MODEL, "--controllers", "pd,smfel", "--scenarios", "nominal", "--seeds", "1",
         "--duration", "0.3", "--out", str(tmp_path / "bin")],
        check=True, capture_output=True,
    )
    cli = read(tmp_path / "bin" / "compare.csv")
    assert list(frame.columns) == list(cli.columns) and len(frame) == 4
    drop = [c for c in frame.columns if c in ("folder",)]
    pd.testing.assert_frame_equal(frame.drop(columns=drop), cli.drop(columns=drop), check_exact=True)
    summary = frame.attrs["summary"]
    assert list(summary.columns) == list(read(tmp_path / "bin" / "compare_summary.csv").columns)
    with pytest.raises(smfel.ConfigError, match="no_such"):
        smfel.compare(MODEL, controllers=["no_such"], duration=0.3)
    # Results already in the folder are an output error, as for a sweep.
    with pytest.raises(smfel.OutputError, match="already exists"):
        smfel.compare(MODEL, controllers=["pd"], scenarios=["nominal"], seeds=[1], duration=0.3,
                      out=tmp_path / "py")


@needs_binary
def test_check_columns_follow_the_cli_table():
    # `smfel check` prints: quantity, worst |Δ| (the number, then its unit), worst rel,
    # tolerance, verdict. The frame keeps that order, `skipped` (the table's "skipped"
    # verdict as a bool) last, and its rows are the table's rows in order.
    frame = smfel.check(MODEL, states=20)
    assert list(frame.columns) == ["quantity", "worst_abs", "unit", "worst_rel", "tolerance", "verdict", "skipped"]
    printed = subprocess.run([str(SMFEL), "check", MODEL, "--states", "20"], check=True, capture_output=True,
                             text=True).stdout.splitlines()
    header = next(i for i, line in enumerate(printed) if line.startswith("quantity"))
    cells = [line.split("  ") for line in printed[header + 1:header + 1 + len(frame)]]
    assert [c[0].strip() for c in cells] == list(frame["quantity"])
    assert [c[-1].strip().lower() for c in cells] == [v.lower() for v in frame["verdict"]]


def test_a_study_without_out_names_no_folder(tmp_path):
    # Without `out` the study ran in a temporary folder that is gone: `folder` names none.
    s = smfel.sweep("nn.alpha", [5, 25], MODEL, duration=0.3)
    assert "folder" in s.columns and s["folder"].isna().all()
    k = smfel.compare(MODEL, controllers=["pd"], scenarios=["nominal"], seeds=[1], duration=0.3)
    assert "folder" in k.columns and k["folder"].isna().all() and len(k) == 2
    # With `out` the folders are kept and `folder` names them.
    s = smfel.sweep("nn.alpha", [5], MODEL, duration=0.3, out=tmp_path / "sweep")
    assert all(os.path.isdir(f) for f in s["folder"])
    k = smfel.compare(MODEL, controllers=["pd"], scenarios=["nominal"], seeds=[1], duration=0.3,
                      out=tmp_path / "compare")
    assert all(os.path.isdir(f) for f in k["folder"])
