"""softgrasp.sweep against `softgrasp sweep` (the same engine, the same rows)."""

import csv

import numpy as np
import pytest

import softgrasp
from conftest import ROOT, cli_error, run_cli


def small_sweep(tmp_path, extra=""):
    spec = tmp_path / "small.toml"
    spec.write_text(
        f'base = "{(ROOT / "scenarios" / "paper.toml").as_posix()}"\n'
        "duration = 0.1\n"
        "[[parameters]]\n"
        'field = "control.attitude_gain"\n'
        "values = [0.1, 0.24, 0.5]\n"
        "[[parameters]]\n"
        'field = "control.joint_damping"\n'
        'mode = "scale"\n'
        "values = [1.0, 2.0]\n" + extra
    )
    return spec


def test_sweep_rows_equal_the_cli(tmp_path):
    spec = small_sweep(tmp_path)
    run_cli("sweep", spec, "--jobs", "2", "--out", tmp_path / "cli")
    with open(tmp_path / "cli" / "sweep.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    result = softgrasp.sweep(spec, jobs=2)
    assert list(result.columns) == header
    assert result.rows == result.runs == len(body) == 6 and result.complete
    for c, name in enumerate(header):
        cells = [r[c] for r in body]
        got = result.columns[name]
        if isinstance(got, list):
            assert got == cells, name
        else:
            np.testing.assert_array_equal(got, np.array(cells, dtype=float), err_msg=name)
    assert "outcome" in header and isinstance(result.columns["outcome"], list)


def test_a_shard_is_its_block_of_rows(tmp_path):
    spec = small_sweep(tmp_path)
    part = softgrasp.sweep(spec, jobs=1, shard=(2, 3))
    np.testing.assert_array_equal(part.columns["run"], [2.0, 3.0])


def test_bad_sweeps(tmp_path):
    missing = tmp_path / "none.toml"
    with pytest.raises(softgrasp.InputError) as e:
        softgrasp.sweep(missing)
    assert str(e.value) == cli_error("sweep", missing, "--out", tmp_path / "o")
    spec = small_sweep(tmp_path)
    with pytest.raises(ValueError, match="jobs: 0 must be from 1 to 256"):
        softgrasp.sweep(spec, jobs=0)
    with pytest.raises(ValueError, match=r"shard: \(4, 3\)"):
        softgrasp.sweep(spec, shard=(4, 3))


def test_ctrl_c_stops_a_sweep_and_keeps_the_rows_done(tmp_path):
    import _thread
    import threading

    spec = tmp_path / "long.toml"
    spec.write_text(
        f'base = "{(ROOT / "scenarios" / "paper.toml").as_posix()}"\n'
        "duration = 0.5\n"
        "[[parameters]]\n"
        'field = "control.attitude_gain"\n'
        "range = [0.1, 0.5]\n"
        "steps = 20\n"
        "[[parameters]]\n"
        'field = "control.joint_damping"\n'
        'mode = "scale"\n'
        "range = [1.0, 2.0]\n"
        "steps = 10\n"
    )
    # 200 runs of about 85 ms each (IK included) on one thread: 17 s; Ctrl-C after 1 s.
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            softgrasp.sweep(spec, jobs=1)
    finally:
        timer.cancel()
    result = e.value.result
    assert not result.complete and 0 < result.rows < result.runs == 200
    assert len(result.columns["run"]) == result.rows
