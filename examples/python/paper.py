"""The paper's experiment from Python: Fig. 4's numbers (the claims of a run of
configs/paper.toml), a sweep of the learning rate alpha, and a matplotlib figure of both.

Run from the repository root after scripts/setup.sh (which pins matplotlib too):

    .venv/bin/python examples/python/paper.py [--out DIR]

Nothing is written but the figure (DIR/paper_python.png, default out/python/): the run and
the batch are kept in memory. paper.ipynb beside it is the same as a notebook, with the
effective gain of identity (15) and more figures.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import smfel

MODEL = "models/two_link.xml"
ALPHAS = [1.0, 5.0, 10.0, 25.0, 50.0, 100.0, 300.0]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out/python", help="folder of the figure")
    a = p.parse_args()

    # Fig. 4: the paper's run, kept in memory.
    run = smfel.run(MODEL, "configs/paper.toml")
    print(f"smfel {smfel.__version__}, MuJoCo {smfel.MUJOCO_VERSION}: {run.summary['rows']} steps, {run.status}")
    print(f"{'claim':48} {'joint':>5} {'paper':>12} {'this run':>12}  pass")
    for c in run.claims:
        print(f"{c['claim'][:48]:48} {str(c.get('joint') or ''):>5} {str(c.get('paper')):>12} "
              f"{str(c.get('this_run')):>12}  {c.get('pass')}")
    traj = run.to_pandas()

    # The alpha sweep, every value in parallel in Rust (the GIL released), one table back.
    frame = smfel.batch([{"config": "configs/paper.toml", "overrides": {"nn.alpha": al}} for al in ALPHAS])
    frame["alpha"] = [ALPHAS[i] for i in frame["run"]]
    table = frame.pivot(index="alpha", columns="joint", values="rms_e_after_rad")
    print("\nRMS tracking error after the transient (rad) by alpha:")
    print(table.to_string(float_format=lambda v: f"{v:.3e}"))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    for j in (1, 2):
        ax1.plot(traj["t"], traj[f"q{j}"], label=f"q{j}")
        ax1.plot(traj["t"], traj[f"q_des{j}"], "--", label=f"q_des{j}")
    ax1.set(xlabel="t (s)", ylabel="angle (rad)", title="Tracking (Fig. 4), alpha = 25")
    ax1.legend(fontsize=8)
    for joint in table.columns:
        ax2.loglog(table.index, table[joint], "o-", label=f"joint {joint}")
    ax2.set(xlabel="alpha", ylabel="RMS e after 1 s (rad)", title="Learning rate sweep")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "paper_python.png")
    fig.savefig(path, dpi=120)
    print(f"\nfigure: {path}")
    assert np.isfinite(traj["q1"]).all()


if __name__ == "__main__":
    main()
