"""Frame ids, and frame Jacobians and `J̇ v` in Pinocchio's three reference frames, checked
against the physics: finite differences of the frame's placement and of its Jacobian, and the
adjoint maps between the frames."""

import numpy as np
import pytest

import softgrasp
from conftest import load_model

RF = softgrasp.ReferenceFrame
FRAMES = [RF.LOCAL, RF.WORLD, RF.LOCAL_WORLD_ALIGNED]
# Revolute joints; prismatic and continuous ones; mimic joints (a prismatic one in panda).
ROBOTS = [
    "robots/arm7.urdf",
    "robots/mixed_tree.urdf",
    "tests/robots/panda/panda.urdf",
    "tests/robots/talos_left_arm/talos_left_arm.urdf",
]
H = 1e-6


def vee(s):
    return np.array([s[2, 1], s[0, 2], s[1, 0]])


def skew(p):
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def twist(x, dx, rf):
    """The twist (linear, angular) of a frame at placement `x` moving with `dx = d/dt x`, in `rf`
    (Pinocchio's definitions): LOCAL from x⁻¹ ẋ, WORLD from ẋ x⁻¹, LOCAL_WORLD_ALIGNED the
    origin's velocity ṗ and the angular velocity in world axes."""
    if rf == RF.LOCAL:
        s = np.linalg.inv(x) @ dx
    elif rf == RF.WORLD:
        s = dx @ np.linalg.inv(x)
    else:
        return np.r_[dx[:3, 3], vee(dx[:3, :3] @ x[:3, :3].T)]
    return np.r_[s[:3, 3], vee(s[:3, :3])]


def state(model, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, model.nq), rng.uniform(-1, 1, model.nv)


def within(actual, expected, tol):
    scale = max(1.0, float(np.abs(expected).max(initial=0.0)))
    err = float(np.abs(actual - expected).max(initial=0.0))
    assert err <= tol * scale, f"max abs difference {err:.3e} (scale {scale:.3e})"


@pytest.mark.parametrize("urdf", ROBOTS)
def test_jacobians_are_derivatives_of_the_placement_in_each_frame(urdf):
    model = load_model(urdf)
    q, _ = state(model, 1)
    steps = H * np.eye(model.nq)
    for frame in range(len(model.frame_names)):
        x = model.frame_placement(frame, q)
        # (2 nq, 4, 4): the placement at q + h e_j, then at q - h e_j.
        moved = model.frame_placement(frame, np.r_[q + steps, q - steps])
        dx = (moved[: model.nq] - moved[model.nq :]) / (2 * H)
        for rf in FRAMES:
            jac = model.frame_jacobian(frame, q, rf)
            expected = np.array([twist(x, dx[j], rf) for j in range(model.nq)]).T
            within(jac, expected, 1e-7)


@pytest.mark.parametrize("urdf", ROBOTS)
def test_the_frames_are_related_by_the_adjoint_maps(urdf):
    model = load_model(urdf)
    q, v = state(model, 2)
    for frame in model.frame_names:
        x = model.frame_placement(frame, q)
        r, p = x[:3, :3], x[:3, 3]
        # Ad(x⁻¹) (linear rows first): world twist to local; shifting the world twist's
        # point from the world origin to p: world twist to local-world-aligned.
        ad_inv = np.block([[r.T, -r.T @ skew(p)], [np.zeros((3, 3)), r.T]])
        shift = np.block([[np.eye(3), -skew(p)], [np.zeros((3, 3)), np.eye(3)]])
        world = model.frame_jacobian(frame, q, RF.WORLD)
        within(model.frame_jacobian(frame, q, RF.LOCAL), ad_inv @ world, 1e-12)
        within(model.frame_jacobian(frame, q, RF.LOCAL_WORLD_ALIGNED), shift @ world, 1e-12)
        # The spatial accelerations map as the velocities (WORLD to LOCAL); the classical one
        # of the origin is the spatial one at the origin plus ω × ṗ.
        a_world = model.frame_bias_acceleration(frame, q, v, RF.WORLD)
        within(model.frame_bias_acceleration(frame, q, v, RF.LOCAL), ad_inv @ a_world, 1e-12)
        lwa = model.frame_jacobian(frame, q) @ v
        classical = shift @ a_world
        classical[:3] += np.cross(lwa[3:], lwa[:3])
        within(model.frame_bias_acceleration(frame, q, v), classical, 1e-12)


@pytest.mark.parametrize("urdf", ROBOTS)
def test_bias_accelerations_are_derivatives_of_the_jacobian_along_v(urdf):
    model = load_model(urdf)
    q, v = state(model, 3)
    for frame in model.frame_names:
        for rf in FRAMES:
            jp, jm = model.frame_jacobian(frame, np.stack([q + H * v, q - H * v]), rf)
            expected = (jp - jm) @ v / (2 * H)
            within(model.frame_bias_acceleration(frame, q, v, rf), expected, 1e-7)


def test_reference_frames_are_pinocchios():
    # The integer values of pinocchio.ReferenceFrame; names as strings too.
    assert [int(rf) for rf in (RF.WORLD, RF.LOCAL, RF.LOCAL_WORLD_ALIGNED)] == [0, 1, 2]
    model = load_model("robots/arm7.urdf")
    q, v = state(model, 4)
    for rf in FRAMES:
        name = repr(rf).split(".")[-1]
        np.testing.assert_array_equal(
            model.frame_jacobian("tool", q, name), model.frame_jacobian("tool", q, reference_frame=rf)
        )
        np.testing.assert_array_equal(
            model.frame_bias_acceleration("tool", q, v, reference_frame=name),
            model.frame_bias_acceleration("tool", q, v, rf),
        )
    # The default is LOCAL_WORLD_ALIGNED; the frames differ away from the world's origin.
    default = model.frame_jacobian("tool", q)
    np.testing.assert_array_equal(default, model.frame_jacobian("tool", q, RF.LOCAL_WORLD_ALIGNED))
    assert np.abs(default - model.frame_jacobian("tool", q, RF.WORLD)).max() > 0.01
    assert np.abs(default - model.frame_jacobian("tool", q, RF.LOCAL)).max() > 0.01
    for bad in ("local", "", 1, None):
        with pytest.raises(ValueError, match=r"^reference_frame: expected a softgrasp\.ReferenceFrame"):
            model.frame_jacobian("tool", q, bad)


def test_frame_ids_are_indices_of_frame_names():
    model = load_model("tests/robots/panda/panda.urdf")
    q, v = state(model, 5)
    names = model.frame_names
    for i, name in enumerate(names):
        assert model.frame_id(name) == i
        for frame in (i, np.int64(i)):
            np.testing.assert_array_equal(model.frame_placement(frame, q), model.frame_placement(name, q))
            np.testing.assert_array_equal(model.frame_jacobian(frame, q, "LOCAL"), model.frame_jacobian(name, q, "LOCAL"))
            np.testing.assert_array_equal(
                model.frame_bias_acceleration(frame, q, v), model.frame_bias_acceleration(name, q, v)
            )


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda m, q: m.frame_placement(9, q), r"^frame 9: out of range \(.*arm7\.urdf has 9 frames, ids 0 to 8\)$"),
        (lambda m, q: m.frame_jacobian(-1, q), r"^frame -1: out of range \(.*arm7\.urdf has 9 frames, ids 0 to 8\)$"),
        (lambda m, q: m.frame_bias_acceleration(2**70, q, q), r"^frame 1180591620717411303424: out of range"),
        (lambda m, q: m.frame_placement(1.0, q), r"^frame: expected a link name or an int id, got 1\.0$"),
        (lambda m, q: m.frame_id("no_such_link"), r"^frame 'no_such_link': .*arm7\.urdf has no link of that name$"),
    ],
)
def test_bad_frames_raise_value_error_naming_them(call, message):
    model = load_model("robots/arm7.urdf")
    with pytest.raises(ValueError, match=message):
        call(model, np.zeros(model.nq))
