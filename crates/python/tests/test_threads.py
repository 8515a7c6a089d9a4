"""`softgrasp.Data` and threads: several threads on one `Model`, each with its own `Data` (or
sharing the model's own buffers), compute what one thread computes; the GIL is released while
Rust computes; a `Data` of another model, or one in use, is refused."""

import _thread
import threading
import time

import numpy as np
import pytest

import softgrasp
from conftest import load_model, ticks_during

GRAVITY = [0.0, 0.0, -9.81]


def everything(model, q, v, data=None):
    """Every method at the states (q, v), batched and one by one."""
    out = [
        model.mass_matrix(q, data=data),
        model.rnea(q, v, v, GRAVITY, data=data),
        model.nonlinear_effects(q, v, GRAVITY, data=data),
        model.aba(q, v, v, GRAVITY, data=data),
        model.frame_placement(3, q, data=data),
        model.frame_jacobian("tip1", q, "WORLD", data=data),
        model.frame_bias_acceleration("tip2", q, v, "LOCAL", data=data),
    ]
    for qk, vk in zip(q, v):
        out += [model.mass_matrix(qk, data=data), model.frame_jacobian(5, qk, data=data)]
        out += [model.aba(qk, vk, vk, data=data)]
    return out


@pytest.fixture(scope="module")
def model():
    return load_model("robots/paper_hand_arm.urdf")


def states(model, seed, k=20):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (k, model.nq)), rng.uniform(-1, 1, (k, model.nv))


def test_a_data_gives_the_results_without_one(model):
    q, v = states(model, 0)
    for data in (model.create_data(), softgrasp.Data(model)):
        assert isinstance(data, softgrasp.Data)
        for with_data, without in zip(everything(model, q, v, data), everything(model, q, v)):
            np.testing.assert_array_equal(with_data, without)


def test_a_data_of_another_model_is_refused(model):
    # Even of a model loaded from the same file: a Data belongs to one Model object.
    for other in (load_model("robots/paper_hand_arm.urdf"), load_model("robots/arm7.urdf")):
        data = other.create_data()
        for call in (
            lambda: model.mass_matrix(np.zeros(model.nq), data=data),
            lambda: model.frame_jacobian(0, np.zeros((2, model.nq)), data=data),
        ):
            with pytest.raises(ValueError, match=r"^data: made for another Model \(use this model's create_data\(\)\)$"):
                call()
    with pytest.raises(TypeError):
        model.mass_matrix(np.zeros(model.nq), data=np.zeros(3))


@pytest.mark.parametrize("own_data", [True, False])
def test_threads_on_one_model_compute_what_one_thread_computes(model, own_data):
    jobs = [states(model, seed) for seed in range(6)]
    serial = [everything(model, q, v) for q, v in jobs]
    results = [None] * len(jobs)
    start = threading.Barrier(len(jobs))

    def run(i):
        data = model.create_data() if own_data else None
        start.wait()
        # Several rounds, so that the threads' calls interleave.
        for _ in range(5):
            results[i] = everything(model, *jobs[i], data=data)

    pool = [threading.Thread(target=run, args=(i,)) for i in range(len(jobs))]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    for got, expected in zip(results, serial):
        assert len(got) == len(expected)
        for a, b in zip(got, expected):
            np.testing.assert_array_equal(a, b)


def long_batch(model):
    """States whose mass matrices take well over 10 ms (about 5 µs each)."""
    return np.random.default_rng(7).uniform(-1, 1, (20000, model.nq))


@pytest.mark.parametrize("own_data", [True, False])
def test_the_gil_is_released_during_a_call(model, own_data):
    # Another Python thread keeps running during one long batched call (with the GIL held it
    # could not tick at all during it).
    q = long_batch(model)
    data = model.create_data() if own_data else None
    _, elapsed, during = ticks_during(lambda: model.mass_matrix(q, data=data))
    assert elapsed > 0.02, elapsed
    # At most one tick per ms; a quarter of that is far from the one or two a held GIL lets by.
    assert during > 0.25 * elapsed / 0.001, (during, elapsed)


def test_ctrl_c_stops_a_long_batch(model):
    # A batch checks for Ctrl-C every 1024 states: interrupted after 50 ms, a batch ten times
    # one that took `tenth` stops long before its end.
    state = np.random.default_rng(8).uniform(-1, 1, model.nq)
    q = np.broadcast_to(state, (200000, model.nq))
    started = time.monotonic()
    model.aba(q[:20000], q[:20000], q[:20000])
    tenth = time.monotonic() - started
    timer = threading.Timer(0.05, _thread.interrupt_main)
    timer.start()
    started = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            model.aba(q, q, q)
    finally:
        timer.cancel()
    assert time.monotonic() - started < 0.05 + 5 * tenth, tenth


def test_a_data_in_use_by_another_thread_is_refused(model):
    # While one thread computes a long batch in a Data, a call of another thread in the same
    # Data raises instead of racing it. Whichever of the two takes the Data first, the other
    # is refused: the main thread's short calls while the batch runs, or the batch itself when
    # a short call got there first (then the loop ends with it).
    data = model.create_data()
    q = long_batch(model)
    refused = []

    def call(states):
        try:
            model.mass_matrix(states, data=data)
        except ValueError as e:
            refused.append(str(e))

    worker = threading.Thread(target=call, args=(q,))
    worker.start()
    while worker.is_alive():
        call(q[0])
        time.sleep(0.001)
    worker.join()
    assert refused, "no call overlapped the long one"
    assert set(refused) == {"data: in use by another call (give each thread its own Data)"}
    # Free again afterwards.
    np.testing.assert_array_equal(model.mass_matrix(q[0], data=data), model.mass_matrix(q[0]))
