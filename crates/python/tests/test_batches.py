"""Batched calls: a leading axis of K states gives the K single results, stacked; shapes that
disagree and bad elements raise `ValueError` naming the argument and the element."""

import numpy as np
import pytest

import softgrasp
from conftest import load_model

GRAVITY = [0.0, 0.0, -9.81]
K = 5


def calls(model):
    """(name, batched arguments -> result) of every method, with the frame as name and as id."""
    tip = model.frame_names[-1]
    return [
        ("mass_matrix", lambda q, v, a: model.mass_matrix(q)),
        ("rnea", lambda q, v, a: model.rnea(q, v, a, gravity=GRAVITY)),
        ("nonlinear_effects", lambda q, v, a: model.nonlinear_effects(q, v, GRAVITY)),
        ("aba", lambda q, v, a: model.aba(q, v, a, GRAVITY)),
        ("frame_placement", lambda q, v, a: model.frame_placement(tip, q)),
        ("frame_jacobian", lambda q, v, a: model.frame_jacobian(tip, q)),
        ("frame_jacobian LOCAL", lambda q, v, a: model.frame_jacobian(1, q, "LOCAL")),
        ("frame_jacobian WORLD", lambda q, v, a: model.frame_jacobian(tip, q, softgrasp.ReferenceFrame.WORLD)),
        ("frame_bias_acceleration", lambda q, v, a: model.frame_bias_acceleration(tip, q, v)),
        ("frame_bias_acceleration LOCAL", lambda q, v, a: model.frame_bias_acceleration(2, q, v, "LOCAL")),
    ]


def batch(model, k=K, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (k, model.nq)), rng.uniform(-1, 1, (k, model.nv)), rng.uniform(-2, 2, (k, model.nv))


@pytest.mark.parametrize("urdf", ["robots/arm7.urdf", "tests/robots/panda/panda.urdf"])
def test_a_batch_is_the_single_results_stacked(urdf):
    model = load_model(urdf)
    q, v, a = batch(model)
    n = model.nv
    shapes = {"mass_matrix": (n, n), "frame_placement": (4, 4), "frame_jacobian": (6, n), "frame_bias_acceleration": (6,)}
    for name, call in calls(model):
        stacked = call(q, v, a)
        assert stacked.dtype == np.float64 and stacked.flags.c_contiguous
        assert stacked.shape == (K, *shapes.get(name.split()[0], (n,))), name
        single = np.stack([call(q[k], v[k], a[k]) for k in range(K)])
        np.testing.assert_array_equal(stacked, single, err_msg=name)


def test_batches_of_any_layout_and_of_none():
    model = load_model("robots/arm7.urdf")
    q, v, a = batch(model, 4)
    expected = model.rnea(q, v, a)
    # Fortran order, strided views, lists of lists, integers.
    np.testing.assert_array_equal(model.rnea(np.asfortranarray(q), v, a), expected)
    wide = np.zeros((4, 2 * model.nq))
    wide[:, ::2] = q
    np.testing.assert_array_equal(model.rnea(wide[:, ::2], v.tolist(), a), expected)
    np.testing.assert_array_equal(
        model.mass_matrix(np.zeros((2, model.nq), dtype=int)), np.stack([model.mass_matrix(np.zeros(model.nq))] * 2)
    )
    # An empty batch is an empty result of the batch's shape.
    empty = np.zeros((0, model.nq))
    assert model.mass_matrix(empty).shape == (0, model.nv, model.nv)
    assert model.aba(empty, empty, empty).shape == (0, model.nv)
    assert model.frame_jacobian("tool", empty, "WORLD").shape == (0, 6, model.nv)
    assert model.frame_placement(0, empty).shape == (0, 4, 4)


def put(a, index, value):
    a[index] = value
    return a


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda m, z: m.rnea(z(3), z(), z()), "v: expected shape (3, 7) as q is a batch of 3, got (7,)"),
        (lambda m, z: m.rnea(z(3), z(3), z(2)), "a: expected shape (3, 7) as q is a batch of 3, got (2, 7)"),
        (lambda m, z: m.aba(z(3), z(3), z(3)[:, :6]), "tau: expected shape (3, 7) as q is a batch of 3, got (3, 6)"),
        (lambda m, z: m.nonlinear_effects(z(), z(3)), "v: expected shape (7,), got (3, 7)"),
        (lambda m, z: m.frame_bias_acceleration(1, z(2), z()), "v: expected shape (2, 7) as q is a batch of 2, got (7,)"),
        (lambda m, z: m.mass_matrix(z(2)[:, :6]), "q: expected shape (7,), got (2, 6); a batch is (K, 7)"),
        (lambda m, z: m.frame_jacobian(1, np.zeros((2, 3, 7))), "q: expected shape (7,), got (2, 3, 7); a batch is (K, 7)"),
        (lambda m, z: m.rnea(z(2), z(2), z(2), gravity=np.zeros((2, 3))), "gravity: expected shape (3,), got (2, 3)"),
        # The single calls' element checks, with the element's two indices.
        (lambda m, z: m.mass_matrix(put(z(2), (0, 5), np.nan)), "q[0, 5] = NaN is not finite"),
        (lambda m, z: m.rnea(z(2), put(z(2), (1, 0), 2e4), z(2)), "v[1, 0] = 2e4 is out of range (|x| ≤ 1e4)"),
        (lambda m, z: m.aba(z(2), z(2), put(z(2), (1, 6), -1e11)), "tau[1, 6] = -1e11 is out of range (|x| ≤ 1e10)"),
        (lambda m, z: m.frame_placement(0, put(z(3), (2, 3), np.inf)), "q[2, 3] = inf is not finite"),
    ],
)
def test_batches_that_disagree_raise_value_error_naming_the_argument(call, message):
    model = load_model("robots/arm7.urdf")

    def z(k=None):
        return np.zeros(model.nq) if k is None else np.zeros((k, model.nq))

    with pytest.raises(ValueError) as e:
        call(model, z)
    assert str(e.value) == message
