"""Benchmarks of the Python package (not part of the tests): run from the repository root,
after scripts/setup.sh, with PyPI's mujoco in the venv for the baseline loop:

    .venv/bin/pip install mujoco && .venv/bin/python python/bench.py [--quick]

1. smfel.run (kept in memory, no log) against the CLI for the same run
   (`smfel run --no-plots --log-format none`, which still writes summary.json).
2. A PD controller written in Python (numpy), stepped by smfel's Rust loop, against a plain
   Python loop doing the same with PyPI MuJoCo and numpy: steps per second.
3. smfel.batch of 64 four-second runs on every core against one thread.

Each time is the median of a few repetitions, wall clock.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import smfel

ROOT = Path(__file__).resolve().parents[1]
MODEL = str(ROOT / "models" / "two_link.xml")
SMFEL = ROOT / "target" / "release" / "smfel"


def median_time(f, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def bench_run_vs_cli(duration: float, repeat: int) -> None:
    def cli():
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(
                [str(SMFEL), "run", MODEL, "--duration", str(duration), "--no-plots",
                 "--log-format", "none", "--out", os.path.join(tmp, "run")],
                check=True, capture_output=True,
            )

    def py():
        smfel.run(MODEL, duration=duration, overrides={"log.trajectory": "none"})

    py()  # warm: the model's first load
    t_cli, t_py = median_time(cli, repeat), median_time(py, repeat)
    print(f"1. a {duration:g} s run (baseline on, no log): CLI {t_cli:.3f} s, smfel.run {t_py:.3f} s, "
          f"ratio {t_py / t_cli:.3f} (target <= 1.05)")


class PythonPd:
    def __init__(self, kp, kd):
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)

    def control(self, t, q, dq, q_des, dq_des):
        return self.kd * (dq_des - dq) + self.kp * (q_des - q)


def plain_mujoco_loop(steps: int) -> float:
    """The same PD on the same reference (24), stepped by PyPI MuJoCo from Python; seconds."""
    import mujoco

    m = mujoco.MjModel.from_xml_path(MODEL)
    d = mujoco.MjData(m)
    kp, kd = np.array([1000.0, 1000.0]), np.array([100.0, 100.0])
    offset, amp = np.array([-0.77, -0.8]), np.array([0.8, -0.8])
    w, phase = 2 * math.pi / 1.6, -math.pi / 2
    d.qpos[:] = offset + amp * math.sin(phase)
    dt = m.opt.timestep
    start = time.perf_counter()
    for k in range(steps):
        t = k * dt
        s, c = math.sin(w * t + phase), math.cos(w * t + phase)
        q, dq = d.qpos.copy(), d.qvel.copy()
        q_des, dq_des = offset + amp * s, amp * (w * c)
        d.ctrl[:] = kd * (dq_des - dq) + kp * (q_des - q)
        mujoco.mj_step(m, d)
    return time.perf_counter() - start


def bench_python_controller(duration: float, repeat: int) -> None:
    steps = int(round(duration / 1e-3))
    over = {"log.trajectory": "none"}
    run = lambda: smfel.run(MODEL, duration=duration, overrides=over, baseline=False,
                            controller=PythonPd([1000, 1000], [100, 100]))
    builtin = lambda: smfel.run(MODEL, duration=duration, baseline=False,
                                overrides={**over, "sim.controller": "pd"})
    run()
    t_smfel = median_time(run, repeat)
    t_builtin = median_time(builtin, repeat)
    try:
        t_plain = statistics.median(plain_mujoco_loop(steps) for _ in range(repeat))
    except ImportError:
        t_plain = float("nan")
        print("   (PyPI mujoco is not installed: .venv/bin/pip install mujoco)")
    print(f"2. PD in numpy, {steps} steps: smfel Rust loop {steps / t_smfel:,.0f} steps/s "
          f"({1e6 * t_smfel / steps:.1f} µs/step), plain PyPI-mujoco loop {steps / t_plain:,.0f} "
          f"steps/s ({1e6 * t_plain / steps:.1f} µs/step): {t_plain / t_smfel:.2f} x (target >= 1.5); "
          f"built-in pd {steps / t_builtin:,.0f} steps/s")


def bench_batch(n: int, duration: float, repeat: int) -> None:
    # Without the PD baseline each run is one thread (with it, a run steps its baseline on a
    # second thread, so "one at a time" already uses two cores).
    for baseline in (False, True):
        runs = [{"model": MODEL, "duration": duration, "baseline": baseline,
                 "overrides": {"nn.alpha": 5.0 + i}} for i in range(n)]
        # One untimed batch of each first: the first batch of a process pays one-time costs
        # (pages of the libraries and the allocator's arenas on every thread) that made the
        # first timing here up to 1.4 x slower than the next.
        smfel.batch(runs)
        smfel.batch(runs, threads=1)
        t_par = median_time(lambda: smfel.batch(runs), repeat)
        t_ser = median_time(lambda: smfel.batch(runs, threads=1), repeat)
        print(f"3. batch of {n} runs of {duration:g} s (baseline {'on' if baseline else 'off'}): "
              f"{os.cpu_count()} cores {t_par:.2f} s, one thread {t_ser:.2f} s: {t_ser / t_par:.2f} x "
              f"(target >= 1.8 on 2 cores)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="fewer repetitions, shorter runs")
    a = p.parse_args()
    os.chdir(ROOT)
    repeat = 3 if a.quick else 5
    print(f"smfel {smfel.__version__}, MuJoCo {smfel.MUJOCO_VERSION}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f} at the start")
    bench_run_vs_cli(5.0 if a.quick else 20.0, repeat)
    bench_python_controller(5.0 if a.quick else 20.0, repeat)
    bench_batch(64, 4.0, 1 if a.quick else 3)


if __name__ == "__main__":
    main()
