"""smfel from Python against the library's own files: the CLI's summary.json and
trajectory.csv for the same run, the built-in PD against one written in Python, the errors, a
batch against single runs. Runs from the repository root (the models' presets are found from
there); each test is a run of 0.3-1 s simulated.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import smfel

ROOT = Path(__file__).resolve().parents[2]
MODEL = str(ROOT / "models" / "two_link.xml")
SMFEL = ROOT / "target" / "release" / "smfel"


def read_csv_exact(path: Path):
    """trajectory.csv as float64 columns, every number parsed by Python's float (exact)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}


def same_floats(a, b) -> bool:
    """Bit-equal, NaN equal to NaN."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(np.all(a.view(np.uint64) == b.view(np.uint64)))


def without_outputs(summary: dict) -> dict:
    """A summary without what says where its files went (a run in memory wrote none)."""
    return {k: v for k, v in summary.items() if k != "outputs"}


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """`smfel run` of 1 s through the library function the CLI calls, into a folder."""
    out = tmp_path_factory.mktemp("cli") / "run"
    r = smfel.run(MODEL, duration=1.0, out=out, plots=False)
    assert r.out == str(out)
    return out, r


@pytest.fixture(scope="module", autouse=True)
def at_root():
    old = os.getcwd()
    os.chdir(ROOT)
    yield
    os.chdir(old)


def test_run_in_memory_equals_the_files_of_a_run_into_a_folder(cli_run, tmp_path):
    out, _ = cli_run
    before = set(os.listdir(tmp_path))
    mem = smfel.run(MODEL, duration=1.0)
    assert mem.out is None
    file_summary = json.loads((out / "summary.json").read_text())
    assert without_outputs(mem.summary) == without_outputs(file_summary)
    assert mem.summary["outputs"][-1] == {
        "file": "summary.json",
        "state": "skipped",
        "reason": "kept in memory (no output folder)",
    }
    csv_cols = read_csv_exact(out / "trajectory.csv")
    assert list(mem.trajectory) == list(csv_cols)
    for name, values in csv_cols.items():
        assert same_floats(mem.trajectory[name], values), name
    assert mem.trajectory["t"].dtype == np.float64 and len(mem.trajectory["t"]) == 1000
    assert set(os.listdir(tmp_path)) == before
    # The data frames hold the same columns.
    frame = mem.to_pandas()
    assert list(frame.columns) == list(csv_cols)
    assert same_floats(frame["tau1"].to_numpy(), csv_cols["tau1"])
    pl = mem.to_polars()
    assert pl.columns == list(csv_cols) and same_floats(pl["q2"].to_numpy(), csv_cols["q2"])
    assert mem.claims == mem.summary["claims"] and mem.claims


@pytest.mark.skipif(not SMFEL.exists(), reason="needs target/release/smfel (cargo build --release)")
def test_the_binary_writes_what_the_package_returns(cli_run, tmp_path):
    out, _ = cli_run
    subprocess.run(
        [str(SMFEL), "run", MODEL, "--duration", "1", "--no-plots", "--out", str(tmp_path / "bin")],
        check=True,
        capture_output=True,
    )
    a = (out / "trajectory.csv").read_bytes()
    b = (tmp_path / "bin" / "trajectory.csv").read_bytes()
    assert a == b
    sa = json.loads((out / "summary.json").read_text())
    sb = json.loads((tmp_path / "bin" / "summary.json").read_text())
    assert without_outputs(sa) == without_outputs(sb)


class PythonPd:
    """τ = kD ė + kP e (2), in numpy, as the built-in `pd` computes it."""

    def __init__(self, kp, kd):
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)
        self.calls = 0

    def control(self, t, q, dq, q_des, dq_des):
        self.calls += 1
        return self.kd * (dq_des - dq) + self.kp * (q_des - q)


def test_a_python_pd_reproduces_the_built_in_pd():
    builtin = smfel.run(MODEL, duration=1.0, overrides={"sim.controller": "pd"})
    pd_cfg = builtin.summary["config"]["pd"]
    c = PythonPd(pd_cfg["kp"], pd_cfg["kd"])
    mine = smfel.run(MODEL, duration=1.0, controller=c)
    assert c.calls == 1000
    assert mine.summary["config"]["sim"]["controller"] == "python"
    assert mine.status == "completed"
    for col in ["q1", "q2", "dq1", "dq2"]:
        assert np.max(np.abs(mine.trajectory[col] - builtin.trajectory[col])) <= 1e-12, col
    # The same logs and metrics as a built-in controller (no tau_c/tau_n channels: it publishes none).
    assert "tau1" in mine.trajectory and "tau_c1" not in mine.trajectory
    m, b = mine.summary["metrics"][0], builtin.summary["metrics"][0]
    assert m["rms_s_p_before"] is not None
    assert abs(m["rms_s_p_before"] - b["rms_s_p_before"]) <= 1e-9


class Fixed:
    def __init__(self, value, at=0):
        self.value, self.at, self.k = value, at, 0

    def control(self, t, q, dq, q_des, dq_des):
        self.k += 1
        return self.value if self.k > self.at else np.zeros(2)


def test_a_torque_of_the_wrong_shape_names_the_step():
    with pytest.raises(smfel.ControllerError, match=r"control step 7 .*3 torques, the arm has 2"):
        smfel.run(MODEL, duration=0.3, controller=Fixed(np.zeros(3), at=7))
    with pytest.raises(smfel.ControllerError, match=r"control step 0 .*shape \[2, 2\]"):
        smfel.run(MODEL, duration=0.3, controller=Fixed([[0, 0], [0, 0]]))


def test_a_non_finite_torque_names_the_step_and_the_joint():
    with pytest.raises(smfel.ControllerError, match=r"control step 3 .*joint 2 is NaN"):
        smfel.run(MODEL, duration=0.3, controller=Fixed(np.array([0.0, np.nan]), at=3))


def test_an_exception_in_the_controller_is_raised_as_it_is():
    class Boom:
        def control(self, *args):
            raise ZeroDivisionError("boom")

    with pytest.raises(ZeroDivisionError, match="boom"):
        smfel.run(MODEL, duration=0.3, controller=Boom())


def test_config_errors_name_the_key(tmp_path):
    with pytest.raises(smfel.ConfigError, match="`nn.alpah`"):
        smfel.run(MODEL, overrides={"nn.alpah": 25})
    with pytest.raises(smfel.ConfigError, match="`nn.alpha`"):
        smfel.run(MODEL, config={"nn": {"alpha": "high"}})
    with pytest.raises(smfel.ConfigError, match="`log.seconds`"):
        smfel.run(MODEL, overrides={"log.seconds": True})
    with pytest.raises(smfel.ModelError):
        bad = tmp_path / "broken.xml"
        bad.write_text("<mujoco><worldbody><body")
        smfel.run(str(bad))
    assert issubclass(smfel.ControllerError, smfel.RunError)
    assert issubclass(smfel.ConfigError, smfel.SmfelError)


def test_a_dict_config_and_overrides_are_the_same_sets():
    a = smfel.run(MODEL, config={"nn": {"alpha": 25.0}}, duration=0.3, baseline=False)
    b = smfel.run(MODEL, overrides={"nn.alpha": 25.0}, duration=0.3, baseline=False)
    assert a.summary["config"]["nn"]["alpha"] == 25.0
    assert without_outputs(a.summary) == without_outputs(b.summary)


def test_an_existing_output_folder_is_refused_without_force(cli_run):
    out, _ = cli_run
    with pytest.raises(smfel.OutputError, match="already exists"):
        smfel.run(MODEL, duration=0.3, out=out)


def test_a_batch_of_four_equals_four_single_runs():
    runs = [{"model": MODEL, "duration": 0.5, "overrides": {"nn.alpha": a}} for a in (5.0, 25.0, 100.0, 300.0)]
    frame, summaries = smfel.batch(runs, summaries=True)
    assert list(frame["run"]) == [0, 0, 1, 1, 2, 2, 3, 3]
    for i, spec in enumerate(runs):
        # A batch keeps no trajectory: log.trajectory = "none" is in its summaries' config.
        single = smfel.run(**{**spec, "overrides": {**spec["overrides"], "log.trajectory": "none"}})
        assert without_outputs(summaries[i]) == without_outputs(single.summary)
        rows = frame[frame["run"] == i]
        assert list(rows["rms_e_after_rad"]) == [m["rms_e_after_rad"] for m in single.summary["metrics"]]


def test_a_batch_numbers_its_joints_as_compare_does():
    # `joint` is the joint's number from 1, as in compare.csv; `joint_name` the MJCF's name.
    frame = smfel.batch([{"model": MODEL, "duration": 0.3}])
    cmp = smfel.compare(MODEL, controllers=["smfel"], scenarios=["nominal"], seeds=[1], duration=0.3)
    assert list(frame["joint"]) == list(cmp["joint"]) == [1, 2]
    assert frame["joint"].dtype == cmp["joint"].dtype
    assert list(frame["joint_name"]) == ["shoulder", "elbow"]
    assert list(frame.columns[:3]) == ["run", "joint", "joint_name"]


def test_a_batch_refuses_a_bad_config_before_any_run():
    with pytest.raises(smfel.ConfigError, match=r"run 1: .*`nn.alpah`"):
        smfel.batch([{"duration": 0.3}, {"overrides": {"nn.alpah": 1}}])


def test_a_run_of_a_batch_that_fails_is_a_row(tmp_path):
    # dt not a multiple of the model's timestep: accepted by the config, refused by the run.
    frame = smfel.batch([{"duration": 0.3}, {"duration": 0.3, "overrides": {"sim.dt_s": 0.00123}}])
    assert list(frame[frame["run"] == 0]["status"]) == ["completed", "completed"]
    bad = frame[frame["run"] == 1]
    assert list(bad["status"]) == ["failed"] and "sim.dt_s" in bad["error"].iloc[0]
    assert bad["joint"].isna().all() and bad["joint_name"].isna().all()
    assert list(frame[frame["run"] == 0]["joint"]) == [1, 2]


def _sigint_after(seconds: float):
    import signal
    import threading

    # Python raises KeyboardInterrupt on SIGINT only where it installed its handler, and it does
    # not when it started with SIGINT ignored (a job a non-interactive shell put in the
    # background): install it, as an interactive interpreter has it.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_stops_a_long_run_and_leaves_what_the_cli_leaves(tmp_path):
    import time

    out = tmp_path / "long"
    timer = _sigint_after(0.5)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        # 10 000 s simulated: minutes of wall time unless the signal stops it.
        smfel.run(MODEL, duration=10000.0, out=out, plots=False, baseline=False)
    timer.join()
    assert time.monotonic() - start < 5.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"]["state"] == "interrupted"
    assert summary["rows"] > 0 and (out / "trajectory.csv").exists()


def test_ctrl_c_stops_a_run_in_memory_and_a_batch():
    import time

    for call in (
        lambda: smfel.run(MODEL, duration=1000.0, baseline=False),
        lambda: smfel.batch([{"duration": 10000.0, "baseline": False}] * 2),
    ):
        timer = _sigint_after(0.3)
        start = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            call()
        timer.join()
        assert time.monotonic() - start < 5.0


def test_ctrl_c_stops_a_python_controller():
    import time

    timer = _sigint_after(0.3)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        smfel.run(MODEL, duration=1000.0, baseline=False, controller=PythonPd([1000, 1000], [100, 100]))
    timer.join()
    assert time.monotonic() - start < 5.0


def test_the_mujoco_version_reads_as_the_command_line_writes_it():
    import re

    assert re.fullmatch(r"\d+\.\d+\.\d+", smfel.MUJOCO_VERSION), smfel.MUJOCO_VERSION
