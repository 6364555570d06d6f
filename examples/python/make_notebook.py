"""Writes examples/python/paper.ipynb (nbformat 4.5, outputs cleared) from the cells below.

The notebook is kept as this script so that it reads and diffs as code; edit the cells here and
rerun it from the repository root:

    .venv/bin/python examples/python/make_notebook.py          # writes paper.ipynb
    .venv/bin/python examples/python/make_notebook.py --check  # exit 1 if paper.ipynb differs

python/tests/test_notebook.py checks that paper.ipynb is what this script writes, then runs
its code cells in order and checks what they compute against docs/results.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Dict, List, Tuple

HERE = Path(__file__).resolve().parent
NOTEBOOK = HERE / "paper.ipynb"

CELLS: List[Tuple[str, str]] = [
    (
        "markdown",
        r"""# The paper's experiment from Python

The paper's Fig. 4 numbers, a sweep of the learning gain α, and the gain that actually acts
(identity (15)), computed by the `smfel` package (the Rust library behind a PyO3 extension;
[docs/python.md](../../docs/python.md)) and drawn with matplotlib. Every run is kept in memory
except where a file is the only way to a number (the network log, into a temporary folder).

Set-up, from the repository root: `scripts/setup.sh` builds the package into `.venv/` with the
pinned tools, matplotlib among them. Jupyter is not pinned: `.venv/bin/pip install jupyterlab`,
then `.venv/bin/jupyter lab examples/python/paper.ipynb`. The notebook finds the repository
root itself, wherever Jupyter starts it. `examples/python/paper.py` is the same as a script;
`python/tests/test_notebook.py` runs these code cells in order (without Jupyter) and checks
their numbers against [docs/results.md](../../docs/results.md). The whole notebook runs in a
few seconds: each 4 s run takes well under a second.""",
    ),
    (
        "code",
        r"""import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import smfel

# The models and presets are named relative to the repository root: go there.
ROOT = Path.cwd().resolve()
while not (ROOT / "models" / "two_link.xml").exists():
    if ROOT.parent == ROOT:
        raise RuntimeError("start this notebook inside the smfel repository")
    ROOT = ROOT.parent
os.chdir(ROOT)
MODEL = "models/two_link.xml"
print(f"smfel {smfel.__version__}, MuJoCo {smfel.MUJOCO_VERSION}, in {ROOT}")""",
    ),
    (
        "markdown",
        r"""## Fig. 4: the paper's run

`configs/paper.toml` holds the values the paper gives for its section III: α = 25,
δ = 0.05, 5 hidden neurons per joint, dt = 1 ms, the reference (24) on the arm of Fig. 3. The
paper does not give the PD gains, the network's inputs or its initial weights; the preset takes
the default's (kP = 1000, kD = 100, inputs e and ė, weights uniform in ±0.1, seed 1), so it
differs from the default preset in α alone.

`smfel.run` is `smfel run`: without `out` nothing is written, and the summary (the
`summary.json` dict), the trajectory (numpy arrays) and the paper's claims come back in
memory. The claims table is the one `smfel run` prints, a verdict per claim and joint.""",
    ),
    (
        "code",
        r"""run = smfel.run(MODEL, "configs/paper.toml")
joints = run.summary["joints"]
transient_s = run.summary["config"]["metrics"]["transient_s"]
print(run, "joints:", joints)
claims = pd.DataFrame(run.claims)
claims""",
    ),
    (
        "markdown",
        r"""The numbers Fig. 4 is read by, after the transient (t ≥ 1 s), beside PD alone with the
same gains (the summary's `baseline`, run by the same call). `docs/results.md` reads, for this
preset, an RMS error of 21 / 13.5 mrad and a τc share of 40 % / 95 %: with α = 25 and these 5
neurons the network never takes over from the PD (τc is never eliminated), and the error is
less than 3 times smaller than PD alone's.""",
    ),
    (
        "code",
        r"""m = pd.DataFrame(run.summary["metrics"], index=joints)
pd_alone = pd.DataFrame(run.summary["baseline"]["metrics"], index=joints)
fig4_numbers = pd.DataFrame(
    {
        "RMS e (mrad)": 1e3 * m["rms_e_after_rad"],
        "PD alone: RMS e (mrad)": 1e3 * pd_alone["rms_e_after_rad"],
        "RMS(τc)/RMS(τ)": m["tau_c_share_after"],
        "τc eliminated from (s)": m["tau_c_eliminated_from_s"],
        "max |τc| (N m)": m["max_abs_tau_c_after_nm"],
    }
)
fig4_numbers.index.name = f"joint, t ≥ {transient_s} s"
fig4_numbers""",
    ),
    (
        "markdown",
        r"""Fig. 4 itself, drawn from the trajectory in memory (`Run.to_pandas()`: the columns of
`trajectory.csv`), in the layout of the `fig4_tracking.png` that `smfel run` draws: per
joint, the desired (dashed) and actual angle, τc, and τn with τ.""",
    ),
    (
        "code",
        r"""traj = run.to_pandas()
fig4, axes = plt.subplots(len(joints), 3, figsize=(13, 3 * len(joints)), sharex=True, squeeze=False)
for j, name in enumerate(joints, start=1):
    ax_q, ax_c, ax_n = axes[j - 1]
    ax_q.plot(traj["t"], traj[f"q_des{j}"], "--", label="q_des")
    ax_q.plot(traj["t"], traj[f"q{j}"], label="q")
    ax_q.set(ylabel=f"{name}: angle (rad)")
    ax_c.plot(traj["t"], traj[f"tau_c{j}"], label="τc")
    ax_c.set(ylabel="τc (N m)")
    ax_n.plot(traj["t"], traj[f"tau_n{j}"], label="τn")
    ax_n.plot(traj["t"], traj[f"tau{j}"], label="τ")
    ax_n.set(ylabel="torque (N m)")
    for ax in (ax_q, ax_c, ax_n):
        ax.legend(fontsize=8, loc="upper right")
for ax in axes[-1]:
    ax.set(xlabel="t (s)")
fig4.suptitle("Fig. 4 with the paper's α = 25 (configs/paper.toml)")
fig4.tight_layout()""",
    ),
    (
        "markdown",
        r"""## Sweeping α

The sweep of `docs/results.md` (`smfel sweep --param nn.alpha --values
25,50,100,200,300,500,1000` on the default preset; its table is
`docs/figures/alpha_sweep/sweep.csv`). `smfel.batch` runs the seven in parallel in Rust, the
GIL released, each in memory, and returns one long table, a row per run and joint (`joint`
numbered from 1, `joint_name` the MJCF's). `smfel.sweep("nn.alpha", ALPHAS)` would return
`sweep.csv` itself, running each point into a folder.

What `docs/results.md` reads from it: α has to be a few hundred for 5 neurons in ±0.1 (200 to
300 work best), and too large an α fails too: with forward-Euler updates every 1 ms the
learning loop falls into a period-2 chatter at α = 1000 (its elimination time reads 0.0 s
because the chattering τ inflates the threshold; the error shows the truth).""",
    ),
    (
        "code",
        r"""ALPHAS = [25.0, 50.0, 100.0, 200.0, 300.0, 500.0, 1000.0]
sweep = smfel.batch(
    [{"model": MODEL, "config": "configs/paper.toml", "overrides": {"nn.alpha": a}} for a in ALPHAS]
)
assert (sweep["status"] == "completed").all(), sweep[["run", "status", "error"]]
sweep["alpha"] = [ALPHAS[i] for i in sweep["run"]]


def by_alpha(column):
    # One row per alpha, one column per joint number.
    return sweep.pivot(index="alpha", columns="joint", values=column)


alpha_table = pd.concat(
    {
        "RMS e (mrad)": 1e3 * by_alpha("rms_e_after_rad"),
        "RMS(τc)/RMS(τ)": by_alpha("tau_c_share_after"),
        "τc eliminated from (s)": by_alpha("tau_c_eliminated_from_s"),
    },
    axis=1,
)
alpha_table""",
    ),
    (
        "code",
        r"""fig_alpha, (ax_e, ax_share) = plt.subplots(1, 2, figsize=(12, 4))
for j, name in enumerate(joints, start=1):
    ax_e.loglog(ALPHAS, alpha_table["RMS e (mrad)"][j], "o-", label=f"{name} (joint {j})")
    ax_share.semilogx(ALPHAS, alpha_table["RMS(τc)/RMS(τ)"][j], "o-", label=f"{name} (joint {j})")
ax_e.set(xlabel="α (N m/s)", ylabel=f"RMS e, t ≥ {transient_s} s (mrad)", title="Tracking error")
ax_share.set(xlabel="α (N m/s)", ylabel="RMS(τc)/RMS(τ)", title="What the PD still does")
for ax in (ax_e, ax_share):
    ax.legend(fontsize=8)
fig_alpha.tight_layout()""",
    ),
    (
        "markdown",
        r"""## The gain that acts: identity (15)

α is not the rate at which law (10) moves the network's output. One step of the law changes
τn by α·dt·(1 + Σᵢ Aᵢ w2ᵢ²) (identity (15); Aᵢ = f′ of hidden neuron i), so the gain that acts
is α(1 + Σᵢ Aᵢ w2ᵢ²). With 5 neurons initialised in ±0.1 the neurons saturate at once (Aᵢ ≈ 0),
and the effective gain stays at α; with many unsaturated neurons the bracket is large.

`network.csv` (`log.network = true`) logs `alpha_j` and `sum_a_w2_sq_j` at every step. It is a
file, so these runs go into a temporary folder, removed once it is read (no trajectory, no
figures, no baseline). `docs/results.md` (from `scripts/effective_gain.sh`, over t ≥ 1 s):
the default's α = 300 stays at exactly 300 on joint 1 (joint 2: mean 613, 300 to 2944), and
`configs/paper_wide.toml` (α = 25 with 200 neurons in ±1, the network with which the paper's α
works) reaches a mean of 800 to 880 N m/s on joint 1 and 1230 to 1340 on joint 2 over seeds
1 to 3 (this is seed 1): "α = 25 works with 200 neurons" reads, in the quantity that acts, as
an effective gain of about 800 to 1300 N m/s working, as α = 300 with an effective 300 to 600
does. Below, the effective gain of every α of the sweep, and of `paper_wide`: up to α = 300
joint 1's stays at α; at α = 500 and 1000, where the sweep above degrades, the neurons leave
saturation and the mean effective gain on both joints is several times α.""",
    ),
    (
        "code",
        r"""def effective_gain(config=None, overrides=None):
    # Identity (15)'s effective gain alpha (1 + sum_i A_i w2_i^2), one column per joint number,
    # indexed by t, from the network log of one run in a temporary folder.
    sets = {"log.network": True, "log.trajectory": "none", **(overrides or {})}
    with tempfile.TemporaryDirectory(prefix="smfel-gain-") as tmp:
        r = smfel.run(MODEL, config, overrides=sets, out=os.path.join(tmp, "run"), plots=False, baseline=False)
        net = pd.read_csv(os.path.join(tmp, "run", "network.csv"))
    n = len(r.summary["joints"])
    gain = pd.DataFrame({j: net[f"alpha{j}"] * (1 + net[f"sum_a_w2_sq{j}"]) for j in range(1, n + 1)})
    gain.index = net["t"]
    return gain


def after_transient(gain):
    return gain[gain.index >= transient_s].agg(["mean", "min", "max"]).T


gains = {f"α = {a:g}": effective_gain("configs/paper.toml", {"nn.alpha": a}) for a in ALPHAS}
gains["paper_wide (α = 25)"] = effective_gain("configs/paper_wide.toml")
gain_table = pd.concat({name: after_transient(g) for name, g in gains.items()}, names=["run", "joint"])
gain_table.columns = [f"{c} (N m/s)" for c in gain_table.columns]
gain_table""",
    ),
    (
        "code",
        r"""fig_gain, gain_axes = plt.subplots(1, len(joints), figsize=(12, 4), sharey=True, squeeze=False)
for j, ax in enumerate(gain_axes[0], start=1):
    for name in ("α = 25", "α = 300", "paper_wide (α = 25)"):
        ax.semilogy(gains[name].index, gains[name][j], label=name, lw=0.8)
    ax.set(xlabel="t (s)", title=f"{joints[j - 1]} (joint {j})")
    ax.legend(fontsize=8)
gain_axes[0][0].set(ylabel="α (1 + Σ A_i w2_i²) (N m/s)")
fig_gain.suptitle("The effective gain of identity (15)")
fig_gain.tight_layout()""",
    ),
    (
        "markdown",
        r"""## What it shows

With the paper's α = 25 and 5 small-initialised neurons the network does not take over, and α
has to be a few hundred; but α is not the gain that acts. With 200 neurons in ±1 the same α = 25
acts as an effective gain of several hundred N m/s, because the neurons are not saturated.
The paper's α is not wrong on this plant: the verdict depends on an initialisation the paper
does not give. `docs/results.md` has the whole story, with the α map over network sizes and
initial ranges.""",
    ),
]


def _lines(text: str) -> List[str]:
    """nbformat's source: the text as a list of lines, each but the last ending in a newline."""
    lines = text.split("\n")
    return [line + "\n" for line in lines[:-1]] + [lines[-1]]


def notebook() -> Dict[str, Any]:
    """The notebook as nbformat 4.5 JSON, outputs cleared."""
    cells = []
    for i, (kind, text) in enumerate(CELLS, start=1):
        cell: Dict[str, Any] = {"cell_type": kind, "id": f"cell-{i:02d}", "metadata": {}, "source": _lines(text)}
        if kind == "code":
            cell["execution_count"] = None
            cell["outputs"] = []
        cells.append(cell)
    return {
        "cells": cells,
        "metadata": {
            "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"},
        },
        "nbformat": 4,
        "nbformat_minor": 5,
    }


def text() -> str:
    return json.dumps(notebook(), indent=1, ensure_ascii=False) + "\n"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true", help="exit 1 if paper.ipynb is not what this script writes")
    a = p.parse_args()
    if a.check:
        same = NOTEBOOK.exists() and NOTEBOOK.read_text(encoding="utf-8") == text()
        if not same:
            print(f"{NOTEBOOK}: not what {Path(__file__).name} writes; rerun it", file=sys.stderr)
        return 0 if same else 1
    NOTEBOOK.write_text(text(), encoding="utf-8")
    print(f"wrote {NOTEBOOK}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
