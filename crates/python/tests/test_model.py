"""softgrasp.Model against `softgrasp dynamics` (the CLI's JSON) on every shipped robot."""

import zlib

import numpy as np
import pytest

import softgrasp
from conftest import ROOT, cli_error, dynamics_json, load_model as load

URDFS = sorted(
    str(p.relative_to(ROOT))
    for pattern in ("robots/**/*.urdf", "tests/robots/**/*.urdf")
    for p in ROOT.glob(pattern)
)
GRAVITY = [0.0, 0.0, -9.81]
TOL = 1e-12


def close(actual, expected, tol=TOL):
    """Agreement to `tol`, relative to the reference's magnitude (at least 1)."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= tol * scale, f"max abs difference {err:.3e} (scale {scale:.3e})"


def test_robots_are_found():
    assert len(URDFS) >= 8, URDFS


@pytest.mark.parametrize("urdf", URDFS)
def test_every_method_matches_the_cli(urdf):
    try:
        model = load(urdf)
    except softgrasp.InputError as e:
        # A robot the loader refuses: the same one-line message as the CLI's.
        assert str(e) == cli_error("dynamics", "--urdf", ROOT / urdf)
        return
    n = model.nv
    assert model.nq == n and len(model.joint_names) == n
    rng = np.random.default_rng(zlib.crc32(urdf.encode()))
    q, v, a = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-2, 2, n)
    # Up to 6 links, the last one (a tip, usually) among them.
    names = model.frame_names
    frames = sorted(set(names[:: max(1, len(names) // 5)] + names[-1:]))
    ref = dynamics_json(ROOT / urdf, q, v, a, GRAVITY, frames)
    assert ref["nq"] == model.nq and ref["nv"] == n
    assert ref["joint_names"] == model.joint_names
    assert ref["warnings"] == model.warnings

    close(model.mass_matrix(q), ref["mass_matrix"])
    close(model.nonlinear_effects(q, v, gravity=GRAVITY), ref["bias"])
    close(model.rnea(q, v, a, gravity=GRAVITY), ref["inverse_dynamics"])
    for name in frames:
        f = ref["frames"][name]
        x = model.frame_placement(name, q)
        assert x.shape == (4, 4)
        close(x[:3, :3], f["rotation"])
        close(x[:3, 3], f["position"])
        np.testing.assert_array_equal(x[3], [0.0, 0.0, 0.0, 1.0])
        jac = model.frame_jacobian(name, q)
        assert jac.shape == (6, n)
        close(jac[:3], f["jacobian_linear"])
        close(jac[3:], f["jacobian_angular"])
        bias = model.frame_bias_acceleration(name, q, v)
        close(bias[:3], f["bias_acceleration_linear"])
        close(bias[3:], f["bias_acceleration_angular"])

    # ABA: the CLI prints no forward dynamics; H a = tau - h with the CLI's H and h, to the
    # rounding that H's conditioning allows.
    tau = rng.uniform(-1, 1, n)
    ddq = model.aba(q, v, tau, gravity=GRAVITY)
    h_ref = np.asarray(ref["bias"])
    m_ref = np.asarray(ref["mass_matrix"])
    residual = m_ref @ ddq - (tau - h_ref)
    scale = max(1.0, np.abs(m_ref).max() * np.abs(ddq).max(), np.abs(tau - h_ref).max())
    assert np.abs(residual).max() <= 1e-12 * np.linalg.cond(m_ref) * scale


def test_gravity_none_is_no_gravity():
    model = load("robots/paper_hand_arm.urdf")
    q, v = np.linspace(-0.5, 0.5, model.nq), np.zeros(model.nv)
    np.testing.assert_array_equal(model.nonlinear_effects(q, v), np.zeros(model.nv))
    assert np.abs(model.nonlinear_effects(q, v, gravity=GRAVITY)).max() > 0.1


def test_lists_are_converted_and_arrays_are_float64():
    model = load("robots/arm7.urdf")
    q = [0.1] * model.nq
    m = model.mass_matrix(q)
    assert m.dtype == np.float64 and m.shape == (model.nv, model.nv)
    np.testing.assert_array_equal(m, model.mass_matrix(np.array(q)))
    # Non-contiguous and integer input.
    wide = np.zeros((model.nq, 2))
    wide[:, 0] = 0.1
    np.testing.assert_array_equal(m, model.mass_matrix(wide[:, 0]))
    np.testing.assert_array_equal(model.mass_matrix([0] * model.nq), model.mass_matrix(np.zeros(model.nq)))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda m: m.mass_matrix(np.zeros(3)), "q: expected shape (7,), got (3,)"),
        (lambda m: m.mass_matrix(np.zeros((7, 1))), "q: expected shape (7,), got (7, 1)"),
        (lambda m: m.rnea(np.zeros(7), np.zeros(6), np.zeros(7)), "v: expected shape (7,), got (6,)"),
        (lambda m: m.rnea(np.zeros(7), np.zeros(7), np.zeros(8)), "a: expected shape (7,), got (8,)"),
        (lambda m: m.aba(np.zeros(7), np.zeros(7), np.zeros(1)), "tau: expected shape (7,), got (1,)"),
        (lambda m: m.nonlinear_effects(np.zeros(7), np.zeros(7), gravity=[0, 0]), "gravity: expected shape (3,), got (2,)"),
        (lambda m: m.mass_matrix([0, 0, 0, float("nan"), 0, 0, 0]), "q[3] = NaN is not finite"),
        (lambda m: m.mass_matrix(["a"] * 7), "q: not an array of real numbers (dtype <U1)"),
        # The command line's bounds (once 1e300 in, NaN out).
        (lambda m: m.mass_matrix([0, 1e300, 0, 0, 0, 0, 0]), "q[1] = 1e300 is out of range (|x| ≤ 1e4)"),
        (lambda m: m.rnea(np.zeros(7), np.full(7, -2e4), np.zeros(7)), "v[0] = -2e4 is out of range (|x| ≤ 1e4)"),
        (lambda m: m.rnea(np.zeros(7), np.zeros(7), np.full(7, 1e7)), "a[0] = 1e7 is out of range (|x| ≤ 1e6)"),
        (lambda m: m.aba(np.zeros(7), np.zeros(7), np.full(7, 1e300)), "tau[0] = 1e300 is out of range (|x| ≤ 1e10)"),
        (lambda m: m.nonlinear_effects(np.zeros(7), np.zeros(7), gravity=[0, 0, -1e308]), "gravity[2] = -1e308 is out of range (|x| ≤ 1e3)"),
        # Complex and object input is refused, not truncated with a warning.
        (lambda m: m.mass_matrix(np.full(7, 0.1 + 2j)), "q: not an array of real numbers (dtype complex128)"),
        (lambda m: m.mass_matrix([0.1j] * 7), "q: not an array of real numbers (dtype complex128)"),
        (lambda m: m.mass_matrix(np.array([0.1] * 7, dtype=object)), "q: not an array of real numbers (dtype object)"),
    ],
)
def test_bad_arguments_raise_value_error_naming_the_argument(call, message):
    model = load("robots/arm7.urdf")
    assert model.nq == 7
    with pytest.raises(ValueError) as e:
        call(model)
    assert str(e.value).startswith(message), str(e.value)


def test_unknown_frame_raises_value_error():
    model = load("robots/arm7.urdf")
    with pytest.raises(ValueError, match=r"frame 'no_such_link': .*arm7.urdf has no link of that name"):
        model.frame_jacobian("no_such_link", np.zeros(7))


def test_bad_files_raise_input_error_with_the_cli_message(tmp_path):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(softgrasp.InputError) as e:
        softgrasp.Model.from_urdf(missing)
    assert str(e.value) == cli_error("dynamics", "--urdf", missing)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>"
                   "<parent link='a'/><child link='nowhere'/></joint></robot>")
    with pytest.raises(softgrasp.InputError) as e:
        softgrasp.Model.from_urdf(bad)
    assert str(e.value) == cli_error("dynamics", "--urdf", bad)
    assert isinstance(e.value, softgrasp.SoftgraspError)


def test_warnings_and_strict_loading(tmp_path):
    # An inertia that breaks the triangle inequality (izz > ixx + iyy) loads with a warning.
    urdf = tmp_path / "doubtful.urdf"
    urdf.write_text(
        "<robot name='d'><link name='base'/><link name='rod'><inertial><mass value='1'/>"
        "<inertia ixx='0.1' ixy='0' ixz='0' iyy='0.1' iyz='0' izz='0.5'/></inertial></link>"
        "<joint name='hinge' type='continuous'><parent link='base'/><child link='rod'/>"
        "<axis xyz='0 0 1'/></joint></robot>"
    )
    with pytest.warns(softgrasp.SoftgraspWarning) as caught:
        model = softgrasp.Model.from_urdf(urdf)
    assert model.warnings and [str(w.message) for w in caught] == model.warnings
    assert dynamics_json(urdf, None, None, None, None, [])["warnings"] == model.warnings
    with pytest.raises(softgrasp.InputError) as e:
        softgrasp.Model.from_urdf(urdf, strict=True)
    assert str(e.value) == cli_error("dynamics", "--urdf", urdf, "--strict")
