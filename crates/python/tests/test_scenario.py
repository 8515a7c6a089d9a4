"""softgrasp.Scenario: runs against `softgrasp run`, Python controllers, faults, interrupts."""

import csv
import json
import threading
import _thread
import time

import numpy as np
import pytest

import softgrasp
from conftest import ROOT, cli_error, run_cli, ticks_during

PAPER = ROOT / "scenarios" / "paper.toml"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    return header, body


@pytest.fixture(scope="module")
def paper():
    return softgrasp.Scenario.load(PAPER)


def test_a_short_paper_run_equals_the_cli(paper, tmp_path):
    run_cli("run", PAPER, "--duration", "0.2", "--out", tmp_path / "cli")
    result = paper.run(duration=0.2, out=tmp_path / "py")
    header, body = read_csv(tmp_path / "cli" / "timeseries.csv")
    assert list(result.columns) == header
    assert len(result) == body.shape[0] == 21
    for c, name in enumerate(header):
        # The CSV's numbers are shortest round-trip digits: equal, not just close.
        np.testing.assert_array_equal(result.columns[name], body[:, c], err_msg=name)
    np.testing.assert_array_equal(result.values, body)
    # The files of `out` are the CLI's, byte for byte (summary: but for the wall time).
    for name in ("timeseries.csv", "scenario.resolved.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    py_summary = json.loads((tmp_path / "py" / "summary.json").read_text())
    for s in (cli_summary, py_summary, result.summary):
        s.pop("wall_time_s")
        s.pop("realtime_ratio")
    assert py_summary == cli_summary
    assert result.summary == cli_summary
    assert result.fault is None and not result.interrupted
    assert result.summary["rows"] == 21 and result.summary["simulated_time"] == pytest.approx(0.2)


def test_scenario_attributes(paper):
    assert paper.name == "paper"
    assert paper.n_fingers == 3
    assert len(paper.joint_names) == 18 and paper.initial_q.shape == (18,)
    assert paper.duration == 10.0 and paper.record_interval == pytest.approx(0.01)


class HoldGrasp:
    """The paper's stable-grasp term (eq. 16 without damping) plus a joint PD that holds the
    initial configuration: u = A_s sum_j J_0j^T (x_d - x_0j) + Kp (q0 - q) - Kd qd."""

    def __init__(self, q0, desired_force=10.0, radii=(0.07, 0.07, 0.07), kp=0.5, kd=0.2):
        self.q0, self.kp, self.kd = np.asarray(q0), kp, kd
        self.gain = desired_force / sum(radii)
        self.calls = 0

    def torques(self, t, q, qd, fingertips, R_measured):
        self.calls += 1
        x = [f.p_W for f in fingertips]
        x_d = np.mean(x, axis=0)
        u = sum(f.jacobian_linear.T @ (x_d - xi) for f, xi in zip(fingertips, x)) * self.gain
        return u + self.kp * (self.q0 - q) - self.kd * qd


def attitude_drift(result):
    """Largest angle of R(t) R(0)^T over the run, rad."""
    c = result.columns
    R = np.stack([np.stack([c[f"R_{i}{j}"] for j in range(3)], -1) for i in range(3)], -2)
    rel = np.einsum("tij,kj->tik", R, R[0])
    cos = np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1)
    return float(np.arccos(cos).max())


def test_a_python_pd_controller_holds_the_grasp(paper):
    # "Holds": 1 s without a fault event, every finger pressing with more than 10% of
    # f_d = 10 N (and less than twice it) at every row, the object turned by less than 0.05 rad
    # and every joint within 0.05 rad of its start. (The PD pulls the fingers back toward q0
    # against the grasp term: the forces settle near 5.7 N; zero torques lose contact in 25 ms.)
    controller = HoldGrasp(paper.initial_q)
    result = paper.run(duration=1.0, controller=controller)
    assert result.fault is None, result.fault
    assert len(result) == 101 and result.summary["simulated_time"] == pytest.approx(1.0)
    assert controller.calls >= 4 * 1000  # RK4: four evaluations per 1 ms step
    forces = np.stack([result.columns[f"f_{i}"] for i in (1, 2, 3)])
    assert forces.min() > 1.0 and forces.max() < 20.0, (forces.min(), forces.max())
    assert attitude_drift(result) < 0.05
    q = np.stack([result.columns[f"q_{j}"] for j in paper.joint_names], -1)
    assert np.abs(q - paper.initial_q).max() < 0.05
    # No desired attitude, not the paper's law: those columns are left out.
    assert "attitude_error" not in result.columns and "dlq_" + paper.joint_names[0] not in result.columns
    assert result.summary["final_attitude_error"] is None


def test_zero_torques_do_not_hold_the_grasp(paper):
    # The check above can fail: without the grasp term the fingertips' springs push the
    # fingers off the object.
    class Limp:
        def torques(self, t, q, qd, fingertips, R_measured):
            return np.zeros(len(q))

    result = paper.run(duration=1.0, controller=Limp())
    assert result.fault is not None and result.fault["kind"] == "ContactLost", result.fault


def test_a_desired_attitude_adds_its_columns(paper):
    class Held(HoldGrasp):
        def desired_attitude(self, t):
            return np.eye(3)

    result = paper.run(duration=0.05, controller=Held(paper.initial_q))
    np.testing.assert_array_equal(result.columns["Rd_00"], np.ones(len(result)))
    assert result.columns["attitude_error"].shape == (len(result),)
    assert result.summary["final_attitude_error"] == result.columns["attitude_error"][-1]


def test_bad_scenarios_raise_input_error_with_the_cli_message(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(softgrasp.InputError) as e:
        softgrasp.Scenario.load(missing)
    assert str(e.value) == cli_error("run", missing, "--out", tmp_path / "o")
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER.read_text().replace("desired_force = 10.0", "desired_force = -1.0"))
    with pytest.raises(softgrasp.InputError) as e:
        softgrasp.Scenario.load(bad)
    # The robot path is relative to the file: the message names the field.
    assert "control.desired_force" in str(e.value) or "robot" in str(e.value)
    assert str(e.value) == cli_error("run", bad, "--out", tmp_path / "o")


def scenario_text(tmp_path, old, new):
    """The paper's scenario with `old` replaced by `new`, its robot path made absolute."""
    text = PAPER.read_text().replace("../robots/", (ROOT / "robots").as_posix() + "/")
    assert old in text
    path = tmp_path / "changed.toml"
    path.write_text(text.replace(old, new))
    return path


def test_each_kind_of_refusal_has_its_exception_with_the_file_and_the_field(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(softgrasp.FileError) as e:
        softgrasp.Scenario.load(missing)
    assert (e.value.file, e.value.field) == (str(missing), None)
    unknown = scenario_text(tmp_path, "mass = 0.037", "mass = 0.037\nmas = 1.0")
    with pytest.raises(softgrasp.FormatError, match="unknown field") as e:
        softgrasp.Scenario.load(unknown)
    assert (e.value.file, e.value.field) == (str(unknown), None)
    negative = scenario_text(tmp_path, "desired_force = 10.0", "desired_force = -1.0")
    with pytest.raises(softgrasp.FieldError) as e:
        softgrasp.Scenario.load(negative)
    assert (e.value.file, e.value.field) == (str(negative), "control.desired_force")
    # The object 10 m above where the fingers can reach: every field valid, the grasp not.
    far = scenario_text(tmp_path, "position = [0.0, -2.15762, 0.72471]", "position = [0.0, -2.15762, 10.72471]")
    with pytest.raises(softgrasp.GraspError, match="unreachable") as e:
        softgrasp.Scenario.load(far)
    assert (e.value.file, e.value.field) == (str(far), "fingers")
    # All of them InputErrors, as before.
    assert all(issubclass(c, softgrasp.InputError) for c in (softgrasp.FileError, softgrasp.FormatError, softgrasp.FieldError, softgrasp.GraspError, softgrasp.OutputError))


def test_an_output_directory_refused_says_why_in_its_kind(paper, tmp_path):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "chapter1.tex").write_text("text")
    with pytest.raises(softgrasp.OutputError) as e:
        paper.run(duration=0.02, out=thesis)
    assert e.value.kind == "refused"
    with pytest.raises(softgrasp.FieldError) as e:
        paper.run(duration=1e9)
    assert e.value.field == "simulation.duration"


@pytest.mark.parametrize("duration", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_durations_raise_value_error(paper, duration):
    with pytest.raises(ValueError, match=r"^duration: .* must be a finite number > 0$"):
        paper.run(duration=duration)


def test_too_many_steps_raise_input_error_with_the_cli_message(paper, tmp_path):
    with pytest.raises(softgrasp.InputError) as e:
        paper.run(duration=1e9)
    assert str(e.value) == cli_error("run", PAPER, "--duration", "1e9", "--out", tmp_path / "o")


def test_bad_controllers(paper):
    with pytest.raises(TypeError, match="controller: needs a method torques"):
        paper.run(duration=0.05, controller=object())

    class Short:
        def torques(self, t, q, qd, fingertips, R_measured):
            return np.zeros(3)

    with pytest.raises(ValueError, match=r"controller.torques\(\) result: expected shape \(18,\), got \(3,\)") as e:
        paper.run(duration=0.05, controller=Short())
    assert len(e.value.result) == 0 or e.value.result.interrupted

    class Broken:
        def __init__(self):
            self.calls = 0

        def torques(self, t, q, qd, fingertips, R_measured):
            self.calls += 1
            if t > 0.02:
                raise RuntimeError("controller broke")
            return np.zeros(len(q))

    broken = Broken()
    with pytest.raises(RuntimeError, match="controller broke") as e:
        paper.run(duration=0.1, controller=broken)
    result = e.value.result
    # The record up to the step that raised; the run is marked interrupted, without a fault.
    assert result.interrupted and result.fault is None and result.summary["interrupted"]
    assert 2 <= len(result) <= 4 and result.columns["t"][-1] <= 0.03
    calls = broken.calls
    assert calls < 200  # not called again after it raised


def test_a_fault_is_in_the_result_or_raised(paper, tmp_path):
    # Table II as printed loses contact at t = 0.563 s (docs/reproduction.md); the CLI exits
    # with code 3 and the same fault in summary.json.
    p = run_cli("run", PAPER, "--duration", "1", "--out", tmp_path / "cli", check=False)
    assert p.returncode == 3, p.stderr
    cli_fault = json.loads((tmp_path / "cli" / "summary.json").read_text())["fault"]
    result = paper.run(duration=1.0)
    fault = result.fault
    assert fault == cli_fault == result.summary["fault"]
    assert set(fault) == {"time", "kind", "finger", "phase", "message"}
    assert fault["kind"] == "ContactLost" and fault["phase"] == "attitude_control"
    assert fault["time"] == pytest.approx(0.563) and fault["finger"] == 2
    assert not result.interrupted and result.columns["t"][-1] <= fault["time"]
    with pytest.raises(softgrasp.FaultError) as e:
        paper.run(duration=1.0, raise_on_fault=True)
    assert str(e.value) == fault["message"]
    assert isinstance(e.value, softgrasp.SoftgraspError)
    assert e.value.result.fault == fault and len(e.value.result) == len(result)


def interrupt_after(seconds):
    timer = threading.Timer(seconds, _thread.interrupt_main)
    timer.start()
    return timer


def test_ctrl_c_stops_a_run_and_keeps_the_record():
    # 3000 s of paper_converging take minutes; Ctrl-C comes after 1 s.
    converging = softgrasp.Scenario.load(ROOT / "scenarios" / "paper_converging.toml")
    started = time.monotonic()
    timer = interrupt_after(1.0)
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            converging.run(duration=3000.0)
    finally:
        timer.cancel()
    assert time.monotonic() - started < 30.0
    result = e.value.result
    assert result.interrupted and result.summary["interrupted"] and result.fault is None
    assert 1 <= len(result) < 300001
    assert result.columns["t"][-1] < 3000.0


def test_ctrl_c_stops_a_long_settling_phase_and_keeps_the_complete_set(tmp_path):
    # Settling for up to 1000 s (minutes of work); Ctrl-C after 1 s stops it within seconds.
    text = (ROOT / "scenarios" / "paper_converging.toml").read_text()
    long = text.replace("max_duration = 5.0", "max_duration = 1000.0")
    long = long.replace("velocity_tolerance = 1.0e-3", "velocity_tolerance = 1.0e-12")
    long = long.replace("../robots/", (ROOT / "robots").as_posix() + "/")
    assert long != text
    path = tmp_path / "long_settling.toml"
    path.write_text(long)
    scenario = softgrasp.Scenario.load(path)
    out = tmp_path / "out"
    # A complete set first, from the shipped file (its settling is short).
    softgrasp.Scenario.load(ROOT / "scenarios" / "paper_converging.toml").run(duration=0.02, out=out)
    complete = (out / "summary.json").read_text()
    started = time.monotonic()
    timer = interrupt_after(1.0)
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            scenario.run(duration=1.0, out=out)
    finally:
        timer.cancel()
    assert time.monotonic() - started < 6.0
    assert e.value.result.interrupted and len(e.value.result) == 0
    assert (out / "summary.json").read_text() == complete
    partial = json.loads((tmp_path / "out.interrupted" / "summary.json").read_text())
    assert partial["interrupted"] and partial["rows"] == 0


def test_a_result_too_large_for_memory_is_refused_before_the_run(tmp_path):
    # 1e4 s at 1000 rows per second: 1e7 rows of every column, over the 2^27 numbers a result
    # may hold (the run itself would be 1e7 steps, within max_steps).
    text = PAPER.read_text().replace("record_rate = 100.0", "record_rate = 1000.0")
    text = text.replace("../robots/", (ROOT / "robots").as_posix() + "/")
    path = tmp_path / "dense.toml"
    path.write_text(text)
    dense = softgrasp.Scenario.load(path)
    started = time.monotonic()
    message = r"duration: 10000 s at record_rate 1000 /s is 10000001 rows of \d+ columns, more than the 134217728 numbers"
    with pytest.raises(softgrasp.InputError, match=message):
        dense.run(duration=1e4)
    assert time.monotonic() - started < 5.0


def test_the_columns_are_views_of_the_values(paper):
    result = paper.run(duration=0.05)
    t = result.columns["t"]
    assert t.base is not None and np.shares_memory(t, result.values)
    np.testing.assert_array_equal(t, result.values[:, 0])


def test_a_folder_of_the_users_is_not_an_output(paper, tmp_path):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "chapter1.tex").write_text("text")
    with pytest.raises(softgrasp.InputError, match="holds 'chapter1.tex', which softgrasp did not write"):
        paper.run(duration=0.02, out=thesis)
    assert [p.name for p in thesis.iterdir()] == ["chapter1.tex"]


def test_ctrl_c_in_a_python_controller(paper):
    class Interrupted(HoldGrasp):
        def torques(self, t, q, qd, fingertips, R_measured):
            if t >= 0.05:
                raise KeyboardInterrupt
            return super().torques(t, q, qd, fingertips, R_measured)

    with pytest.raises(KeyboardInterrupt) as e:
        paper.run(duration=10.0, controller=Interrupted(paper.initial_q))
    assert e.value.result.interrupted and 5 <= len(e.value.result) <= 7


def test_the_gil_is_released_during_a_run():
    # Another Python thread keeps running while Rust integrates (with the GIL held it could
    # not tick at all during the run).
    converging = softgrasp.Scenario.load(ROOT / "scenarios" / "paper_converging.toml")
    result, elapsed, during = ticks_during(lambda: converging.run(duration=30.0))
    # Long enough for tens of ticks (0.25 to 0.31 s, 200 to 255 ticks, on an idle machine on
    # 2026-12-19, where the 5 s run this test used before took 0.125 s).
    assert result.fault is None and elapsed > 0.05, elapsed
    # At most one tick per ms; a quarter of that is far from the one or two a held GIL lets by.
    assert during > 0.25 * elapsed / 0.001, (during, elapsed)


def test_the_paper_law_in_python_reproduces_the_built_in_controller(paper):
    from paper_law import PaperLaw, desired_attitude_of

    rust = paper.run(duration=0.3)
    law = PaperLaw(PAPER, desired_attitude_of(rust))
    python = paper.run(duration=0.3, controller=law)
    assert law.calls >= 4 * 300
    # The state, forces and multipliers agree; the energy columns differ by design (a Python
    # controller declares no potential: its power is in D).
    skip = {"E", "diss_joint", "D", "power_residual"}
    common = [c for c in rust.columns if c in python.columns and c not in skip]
    assert len(common) >= 70 and "attitude_error" in common and "lambda_X_1" in common
    assert [c for c in python.columns if c not in rust.columns] == []
    for name in common:
        r, p = rust.columns[name], python.columns[name]
        np.testing.assert_allclose(p, r, rtol=1e-9, atol=1e-9, err_msg=name)
    assert python.summary["final_attitude_error"] == pytest.approx(rust.summary["final_attitude_error"], rel=1e-9)
