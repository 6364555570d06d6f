"""examples/python/paper.ipynb: what its generator writes, valid nbformat 4 with its outputs
cleared, and its code cells run in order (plain json + exec, matplotlib's Agg backend, no
Jupyter), started from examples/python/ as Jupyter would. What they compute is checked against
docs/results.md's numbers and docs/figures/alpha_sweep/sweep.csv (the docs' α sweep, which the
notebook's batch reproduces to the bit), and the figures against the data they draw."""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "python"
NOTEBOOK = EXAMPLES / "paper.ipynb"


def generator():
    spec = importlib.util.spec_from_file_location("make_notebook", EXAMPLES / "make_notebook.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def executed():
    """The notebook's namespace after running every code cell in order."""
    os.environ["MPLBACKEND"] = "Agg"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    old = os.getcwd()
    os.chdir(EXAMPLES)  # the notebook finds the repository root itself
    ns: dict = {"__name__": "__main__"}
    try:
        for i, cell in enumerate(nb["cells"]):
            if cell["cell_type"] == "code":
                exec(compile("".join(cell["source"]), f"paper.ipynb cell {i + 1}", "exec"), ns)
    finally:
        os.chdir(old)
    yield ns
    plt.close("all")


def test_the_notebook_is_what_its_generator_writes_nbformat_4_outputs_cleared():
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    assert NOTEBOOK.read_text(encoding="utf-8") == generator().text(), "rerun examples/python/make_notebook.py"
    assert nb["nbformat"] == 4 and nb["nbformat_minor"] == 5
    assert nb["metadata"]["kernelspec"]["language"] == "python"
    ids = [c["id"] for c in nb["cells"]]
    assert len(set(ids)) == len(ids)
    kinds = [c["cell_type"] for c in nb["cells"]]
    assert set(kinds) == {"markdown", "code"} and kinds[0] == "markdown"
    for c in nb["cells"]:
        assert isinstance(c["source"], list) and all(isinstance(s, str) for s in c["source"])
        assert c["metadata"] == {}
        if c["cell_type"] == "code":
            assert c["outputs"] == [] and c["execution_count"] is None
        else:
            assert set(c) == {"cell_type", "id", "metadata", "source"}


def test_fig4_numbers_are_the_docs_paper_preset_numbers(executed):
    run, numbers = executed["run"], executed["fig4_numbers"]
    assert run.status == "completed" and run.summary["rows"] == 4000
    assert run.summary["config"]["nn"]["alpha"] == 25.0
    # docs/results.md: RMS e 21 / 13.5 mrad, τc share 40 % / 95 %, never eliminated; PD alone
    # 52.8 / 14.2 mrad.
    assert list(numbers["RMS e (mrad)"].round(1)) == [21.0, 13.5]
    assert list(numbers["RMS(τc)/RMS(τ)"].round(2)) == [0.40, 0.95]
    assert numbers["τc eliminated from (s)"].isna().all()
    assert list(numbers["PD alone: RMS e (mrad)"].round(1)) == [52.8, 14.2]
    claims = executed["claims"]
    assert len(claims) == 18 and list(claims.columns[:5]) == ["claim", "joint", "paper", "this_run", "pass"]
    rms = claims[claims["claim"].str.startswith("RMS tracking error")]
    assert list(rms["this_run"]) == ["21.009 mrad", "13.496 mrad"] and not rms["pass"].any()


def test_the_alpha_sweep_is_the_docs_sweep_to_the_bit(executed):
    table = executed["alpha_table"]
    docs = pd.read_csv(ROOT / "docs" / "figures" / "alpha_sweep" / "sweep.csv")
    assert list(table.index) == list(docs["value"].astype(float)) == executed["ALPHAS"]
    for j in (1, 2):
        assert np.array_equal(table["RMS e (mrad)"][j].to_numpy(), 1e3 * docs[f"rms_e{j}_rad"].to_numpy())
        assert np.array_equal(table["RMS(τc)/RMS(τ)"][j].to_numpy(), docs[f"tau_c_share{j}"].to_numpy())
        assert np.array_equal(
            table["τc eliminated from (s)"][j].to_numpy(dtype=float),
            docs[f"tau_c_eliminated_from{j}_s"].to_numpy(dtype=float),
            equal_nan=True,
        )
    # The docs' reading: α = 300 best on both joints, α = 1000 worse than α = 200 by 20 x.
    e = table["RMS e (mrad)"]
    assert e[1].idxmin() == 300.0 and e[2].idxmin() == 300.0
    assert (e.loc[1000.0] > 20 * e.loc[200.0]).all()


def test_the_effective_gain_is_the_docs_identity_15_reading(executed):
    gains, table = executed["gains"], executed["gain_table"]
    mean, lo, hi = (table[f"{c} (N m/s)"] for c in ("mean", "min", "max"))
    # 5 saturated neurons: joint 1's gain is α after the transient, for every α up to 300.
    for a in (25, 50, 100, 200, 300):
        g = gains[f"α = {a}"]
        assert np.allclose(g[g.index >= 1.0][1], a, rtol=1e-12, atol=0), a
    # docs/results.md: the default's α = 300, joint 2 mean 613 (300 to 2944).
    assert round(mean[("α = 300", 2)]) == 613 and lo[("α = 300", 2)] == 300.0 and round(hi[("α = 300", 2)]) == 2944
    # paper_wide (α = 25, 200 neurons in ±1), seed 1: means of 800-880 on joint 1 and 1230-1340
    # on joint 2 (the docs' ranges over seeds 1-3, to three figures).
    assert 800 <= round(mean[("paper_wide (α = 25)", 1)], -1) <= 880
    assert 1230 <= round(mean[("paper_wide (α = 25)", 2)], -1) <= 1340
    # The notebook's own reading: at α = 500 and 1000 the mean is several times α on both joints.
    for a in (500, 1000):
        assert (mean[f"α = {a}"] > 3 * a).all(), a
    assert len(gains["α = 25"]) == 4000 and gains["α = 25"].index[0] == 0.0


def test_the_figures_draw_the_computed_data(executed):
    traj, joints = executed["traj"], executed["joints"]
    axes = executed["fig4"].axes
    assert len(axes) == 3 * len(joints) == 6
    for j in (1, 2):
        ax_q, ax_c, ax_n = axes[3 * (j - 1): 3 * j]
        assert np.array_equal(ax_q.lines[0].get_ydata(), traj[f"q_des{j}"].to_numpy())
        assert np.array_equal(ax_q.lines[1].get_ydata(), traj[f"q{j}"].to_numpy())
        assert np.array_equal(ax_c.lines[0].get_ydata(), traj[f"tau_c{j}"].to_numpy())
        assert np.array_equal(ax_n.lines[0].get_ydata(), traj[f"tau_n{j}"].to_numpy())
        assert np.array_equal(ax_n.lines[1].get_ydata(), traj[f"tau{j}"].to_numpy())
    ax_e, ax_share = executed["fig_alpha"].axes
    table = executed["alpha_table"]
    for j in (1, 2):
        assert np.array_equal(ax_e.lines[j - 1].get_ydata(), table["RMS e (mrad)"][j].to_numpy())
        assert np.array_equal(ax_share.lines[j - 1].get_ydata(), table["RMS(τc)/RMS(τ)"][j].to_numpy())
        assert list(ax_e.lines[j - 1].get_xdata()) == executed["ALPHAS"]
    gain_axes = executed["fig_gain"].axes
    assert len(gain_axes) == 2 and all(len(ax.lines) == 3 for ax in gain_axes)
    assert np.array_equal(gain_axes[1].lines[2].get_ydata(), executed["gains"]["paper_wide (α = 25)"][2].to_numpy())
    # Each figure renders (Agg) to a non-empty image.
    for name in ("fig4", "fig_alpha", "fig_gain"):
        fig = executed[name]
        fig.canvas.draw()
        assert np.asarray(fig.canvas.buffer_rgba()).std() > 0, name


def test_the_script_prints_the_claims_and_the_sweep_and_draws_its_figure(tmp_path):
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "paper.py"), "--out", str(tmp_path)],
        cwd=ROOT, env={**os.environ, "MPLBACKEND": "Agg"}, check=True, capture_output=True, text=True,
    ).stdout
    assert "RMS tracking error for t ≥ 1 s                       1 follows closely (< 5 mrad)  21.009 mrad  False" in out
    # The α sweep's rows of docs/results.md (21.0 / 13.5 mrad at 25, 1.27 / 0.11 at 300).
    assert "\n25.0  2.101e-02 1.350e-02\n" in out and "\n300.0 1.266e-03 1.095e-04\n" in out
    png = tmp_path / "paper_python.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
