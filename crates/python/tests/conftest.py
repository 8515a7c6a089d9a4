"""Shared fixtures: the repository, the `softgrasp` command line (the reference), scratch dirs."""

import json
import os
import subprocess
import threading
import time
import warnings
from pathlib import Path

import pytest

import softgrasp

ROOT = Path(__file__).resolve().parents[3]


def load_model(urdf) -> "softgrasp.Model":
    """A robot of the repository (a path relative to it), its loader warnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", softgrasp.SoftgraspWarning)
        return softgrasp.Model.from_urdf(ROOT / urdf)


def cli_path() -> Path:
    """The CLI binary: $SOFTGRASP_CLI, else target/release/softgrasp (cargo build --release)."""
    path = Path(os.environ.get("SOFTGRASP_CLI", ROOT / "target" / "release" / "softgrasp"))
    if not path.is_file():
        pytest.fail(
            f"the softgrasp CLI is not at {path}: run `cargo build -p softgrasp-cli --release` "
            "or set SOFTGRASP_CLI"
        )
    return path


def run_cli(*args, check=True):
    """Runs the CLI; returns the completed process (stdout and stderr as text)."""
    p = subprocess.run(
        [str(cli_path()), *map(str, args)], capture_output=True, text=True, cwd=ROOT
    )
    if check and p.returncode != 0:
        raise AssertionError(f"softgrasp {' '.join(map(str, args))}: exit {p.returncode}: {p.stderr}")
    return p


def cli_error(*args) -> str:
    """The one-line message of a CLI run that fails with exit code 2."""
    p = run_cli(*args, check=False)
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = [l for l in p.stderr.splitlines() if not l.startswith("softgrasp: warning:")]
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("softgrasp: ")
    return lines[0][len("softgrasp: ") :]


def dynamics_json(urdf, q, v, a, gravity, frames):
    """`softgrasp dynamics` at one state, parsed."""
    args = ["dynamics", "--urdf", urdf]
    for name, x in (("--q", q), ("--v", v), ("--a", a), ("--gravity", gravity)):
        if x is not None and len(x):
            args += [name, ",".join(repr(float(e)) for e in x)]
    for f in frames:
        args += ["--frame", f]
    return json.loads(run_cli(*args).stdout)


@pytest.fixture
def root() -> Path:
    return ROOT


def ticks_during(call):
    """Runs `call()` while another Python thread ticks every millisecond: `(its result, the
    seconds it took, the ticks during it)`. With the GIL held the other thread cannot tick."""
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        time.sleep(0.01)
        before, started = len(ticks), time.monotonic()
        result = call()
        return result, time.monotonic() - started, len(ticks) - before
    finally:
        stop.set()
        t.join()
