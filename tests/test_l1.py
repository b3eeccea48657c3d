"""The L1 adaptation against closed forms, and its sign convention on the robot."""

import numpy as np
import pytest

from a1studio.control.config import ControllerConfig
from a1studio.control.l1 import (
    L1Adaptation,
    actuated_projector,
    adaptation_spectral_radius,
    adaptation_stiffness,
    closed_loop_matrix,
    lowpass_zoh,
    lyapunov_p,
    lyapunov_q,
    projection,
    projector_by_eigen,
    reference_model_p,
    stance_spans_plane,
)
from a1studio.params import load_preset

DT = 0.001
PAPER = ControllerConfig.from_values(load_preset("iros2021"))


@pytest.mark.filterwarnings('ignore:Input "a" has an eigenvalue pair')
def test_lyapunov_p_is_symmetric_positive_definite_and_solves_the_equation():
    q = lyapunov_q(PAPER.l1.q_scale, PAPER.l1.q_position)
    p = lyapunov_p(PAPER.kp, PAPER.kd, q)
    a_m = closed_loop_matrix(PAPER.kp, PAPER.kd)
    np.testing.assert_allclose(p, p.T, atol=1e-12)
    assert np.min(np.linalg.eigvalsh(p)) > 0
    np.testing.assert_allclose(a_m.T @ p + p @ a_m + q, 0.0, atol=1e-9)
    with pytest.raises(ValueError):
        lyapunov_p(np.zeros(6), PAPER.kd, q)


@pytest.mark.parametrize("omega_n, zeta", [(400.0, 0.7), (50.0, 0.3), (1000.0, 0.9)])
def test_filter_has_unit_dc_gain_and_the_continuous_step_response(omega_n, zeta):
    ad, bd = lowpass_zoh(omega_n, zeta, DT)
    steady = np.linalg.solve(np.eye(2) - ad, bd)
    assert steady[0] == pytest.approx(1.0, abs=1e-12)
    x, ys = np.zeros(2), []
    for _ in range(200):
        ys.append(x[0])
        x = ad @ x + bd
    t = np.arange(200) * DT
    wd = omega_n * np.sqrt(1 - zeta**2)
    continuous = 1 - np.exp(-zeta * omega_n * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    np.testing.assert_allclose(ys, continuous, atol=0.01)


def test_projection_keeps_the_estimate_inside_and_leaves_it_free_inside():
    bound = 2.0
    estimate = np.array([0.0, 1.0, -1.5])
    direction = np.array([3.0, -2.0, 4.0])
    np.testing.assert_array_equal(projection(estimate, direction, bound), direction)  # well inside
    x = np.array([1.9, -1.9])
    for _ in range(20000):  # a persistent push outward, small steps (continuous-time behaviour)
        x = x + 1e-4 * projection(x, np.array([50.0, -50.0]), bound)
    assert np.all(np.abs(x) <= bound + 1e-3)
    assert np.all(np.abs(x) > 0.95 * bound)
    # Pointing back inward is never blocked.
    np.testing.assert_array_equal(projection(np.array([bound]), np.array([-1.0]), bound), [-1.0])


def test_adaptation_is_not_stiff_with_the_paper_gains():
    p = lyapunov_p(PAPER.kp, PAPER.kd, lyapunov_q(PAPER.l1.q_scale, PAPER.l1.q_position))
    assert adaptation_stiffness(p, PAPER.l1.gamma, DT) < 0.5
    assert adaptation_spectral_radius(PAPER.kp, PAPER.kd, PAPER.l1.gamma, p, DT) < 1.0
    # A hundred times the position weight makes explicit Euler unstable: the check can fail.
    stiff = lyapunov_p(PAPER.kp, PAPER.kd, lyapunov_q(100.0, PAPER.l1.q_position))
    assert adaptation_spectral_radius(PAPER.kp, PAPER.kd, PAPER.l1.gamma, stiff, DT) > 1.0


def test_estimates_stay_inside_the_projection_bound_under_a_huge_uncertainty():
    config = ControllerConfig.from_values(load_preset("iros2021") | {"l1.reference_qp": False})
    l1 = L1Adaptation(config)
    eta = np.zeros(12)
    for _ in range(3000):
        u1 = -config.kp * eta[:6] - config.kd * eta[6:]
        u2 = l1.step(eta, np.zeros((4, 3)), np.ones(4, bool), np.eye(6), np.zeros(6), DT)
        acceleration = u1 + u2 + np.full(6, 100.0)  # far beyond beta_bound
        eta = np.concatenate([eta[:6] + DT * eta[6:] + 0.5 * DT**2 * acceleration, eta[6:] + DT * acceleration])
    assert np.all(np.abs(l1.state.beta_hat) <= config.l1.beta_bound)
    assert np.all(np.abs(l1.state.alpha_hat) <= config.l1.alpha_bound)
    assert np.max(np.abs(l1.state.beta_hat)) > 0.9 * config.l1.beta_bound


def _feet():
    return np.array([[0.19, -0.13, -0.27], [0.19, 0.13, -0.27], [-0.17, -0.13, -0.27], [-0.17, 0.13, -0.27]])


@pytest.mark.parametrize("reference_qp", [False, True])
def test_constant_uncertainty_is_learned_and_the_prediction_error_vanishes(reference_qp):
    """Error dynamics eta' = D eta + H (u1 + u2 + theta) with a constant theta, no robot."""
    config = ControllerConfig.from_values(load_preset("iros2021") | {"l1.reference_qp": reference_qp})
    l1 = L1Adaptation(config)
    theta = np.array([0.3, -0.2, -2.0, 0.5, -0.8, 0.1])
    mass = 12.45
    mass_matrix = np.diag([mass, mass, mass, 0.19, 0.37, 0.45])
    gravity = np.array([0, 0, mass * 9.81, 0, 0, 0])
    eta = np.zeros(12)
    l1.reseed(eta)
    for _ in range(int(15.0 / DT)):
        u1 = -config.kp * eta[:6] - config.kd * eta[6:]
        u2 = l1.step(eta, _feet(), np.ones(4, bool), mass_matrix, gravity, DT)
        acceleration = u1 + u2 + theta  # held over the tick: exact double-integrator step
        eta = np.concatenate([eta[:6] + DT * eta[6:] + 0.5 * DT**2 * acceleration, eta[6:] + DT * acceleration])
    np.testing.assert_allclose(l1.state.theta_hat, theta, atol=0.02)
    np.testing.assert_allclose(l1.state.u2, -theta, atol=0.02)
    assert np.linalg.norm(l1.state.eta_tilde) < 1e-3
    assert np.linalg.norm(eta) < 1e-3


def test_under_an_extra_load_the_signs_follow_the_written_convention(scenario):
    # The ideal world: frictionless joints, so the feet carry the whole weight through the QP's
    # forces (in the realistic world the joints' static friction holds a few newtons of it).
    load_kg, nominal_kg, robot_kg = 6.0, PAPER.mass_kg, 12.453
    baseline = scenario(controller="baseline", payload_kg=load_kg, duration_s=4.0, world="ideal")
    adaptive = scenario(controller="adaptive", payload_kg=load_kg, duration_s=4.0, world="ideal")
    assert not baseline["fell"] and not adaptive["fell"]
    assert adaptive["z_err_final_m"] < 0.3 * baseline["z_err_final_m"]
    # At rest both carry the true weight ...
    weight_n = (robot_kg + load_kg) * 9.81
    for run in (baseline, adaptive):
        assert run["fz_total_final_n"] == pytest.approx(weight_n, rel=0.02)
    # ... the baseline through its PD error (u1_z = dm g / m_bar), the adaptive through u2.
    extra = load_kg * 9.81 / nominal_kg
    assert baseline["u1_final"][2] == pytest.approx(extra, rel=0.15)
    assert abs(adaptive["u1_final"][2]) < 0.2 * extra
    # theta is the acceleration the nominal model misses: negative in z under a load,
    # so u2_z = -C(s) theta_hat_z is positive.
    assert adaptive["theta_hat_final"][2] < -0.8 * extra
    assert adaptive["u2_final"][2] == pytest.approx(extra, rel=0.2)


def _wrench_accelerations(feet, contact, mass_matrix, rng, count=20):
    """Accelerations M^-1 A F for random foot forces on the stance feet."""
    from a1studio.control.qp import wrench_matrix

    a = wrench_matrix(feet)
    forces = rng.normal(size=(12, count)) * np.repeat(contact, 3)[:, None]
    return np.linalg.solve(mass_matrix, a @ forces)


def test_the_actuated_projector_against_its_closed_forms():
    rng = np.random.default_rng(3)
    mass_matrix = np.diag([12.45, 12.45, 12.45, 0.19, 0.37, 0.45])
    feet = _feet()
    # Three or four feet not on one line act on every acceleration: the identity.
    for stance in ([True] * 4, [True, True, True, False]):
        np.testing.assert_allclose(actuated_projector(feet, np.array(stance), mass_matrix), np.eye(6), atol=1e-9)
    # In flight nothing can be commanded: zero.
    np.testing.assert_allclose(actuated_projector(feet, np.zeros(4, bool), mass_matrix), 0.0, atol=1e-9)
    # Two feet (a trot diagonal): the twist about the line through them, n = [r1 x d; d], is removed,
    # every acceleration the feet can produce is kept, and Pi is an M-orthogonal projector.
    contact = np.array([False, True, True, False])  # FL + RR
    pi = actuated_projector(feet, contact, mass_matrix)
    d = (feet[1] - feet[2]) / np.linalg.norm(feet[1] - feet[2])
    twist = np.concatenate([np.cross(feet[1], d), d])
    np.testing.assert_allclose(pi @ pi, pi, atol=1e-9)
    np.testing.assert_allclose(mass_matrix @ pi, (mass_matrix @ pi).T, atol=1e-9)
    np.testing.assert_allclose(pi @ twist, 0.0, atol=1e-9)
    achievable = _wrench_accelerations(feet, contact, mass_matrix, rng)
    np.testing.assert_allclose(pi @ achievable, achievable, atol=1e-9)
    assert np.linalg.matrix_rank(pi, tol=1e-6) == 5


def test_the_spanning_stance_shortcut_gives_what_the_eigen_path_gives():
    """Three or four stance feet spanning a triangle skip the eigen-decomposition: the projector is the
    identity the eigen path finds for them, bit for bit; nearly collinear feet, two feet and flight go the
    eigen path."""
    rng = np.random.default_rng(11)
    mass_matrix = np.diag([12.45, 12.45, 12.45, 0.19, 0.37, 0.45])
    spanning = 0
    for _ in range(300):
        feet = _feet() + rng.normal(0.0, 0.05, (4, 3))
        contact = rng.random(4) < 0.7
        if stance_spans_plane(feet, contact):
            spanning += 1
            assert np.array_equal(projector_by_eigen(feet, contact, mass_matrix), np.eye(6))
        assert np.array_equal(
            actuated_projector(feet, contact, mass_matrix), projector_by_eigen(feet, contact, mass_matrix)
        )
    assert 50 < spanning < 300
    line = np.array([[0.2, 0.0, -0.3], [0.0, 0.0, -0.3], [-0.2, 1e-4, -0.3], [0.4, 0.0, -0.3]])  # one line, nearly
    assert not stance_spans_plane(line, np.array([True, True, True, False]))
    assert not stance_spans_plane(_feet(), np.array([True, False, False, True]))


def test_adaptation_in_two_leg_support_does_not_wind_up_along_the_support_line():
    """Two feet down: the plant tips about the support line in a mode no input reaches (here a
    damped pendulum with a constant lean, as gravity gives it). The estimate learns the actuated
    part of theta and leaves the lean alone; adapting along every axis winds up to the bound.
    Plant and predictor both act through Pi (no reference QP, whose S-weighted force distribution
    is not exactly the M-orthogonal projection)."""
    config = ControllerConfig.from_values(load_preset("iros2021") | {"l1.reference_qp": False})
    l1 = L1Adaptation(config)
    mass_matrix = np.diag([12.45, 12.45, 12.45, 0.19, 0.37, 0.45])
    gravity = np.array([0, 0, 12.45 * 9.81, 0, 0, 0])
    feet, contact = _feet(), np.array([False, True, True, False])
    pi = actuated_projector(feet, contact, mass_matrix)
    d = (feet[1] - feet[2]) / np.linalg.norm(feet[1] - feet[2])
    twist = np.concatenate([np.cross(feet[1], d), d])

    def along_twist(x):  # the twist coordinate of x in the M-metric: x = Pi x + c twist
        return (twist @ mass_matrix @ x) / (twist @ mass_matrix @ twist)

    theta = np.array([0.3, -0.2, -2.0, 0.5, -0.8, 0.1])
    omega0, lean = 6.0, 0.05  # rad/s and the lean it settles at
    eta = np.zeros(12)
    l1.reseed(eta)
    for _ in range(int(6.0 / DT)):
        u1 = -config.kp * eta[:6] - config.kd * eta[6:]
        u2 = l1.step(eta, feet, contact, mass_matrix, gravity, DT)
        tipping = omega0**2 * (lean - along_twist(eta[:6])) - 1.4 * omega0 * along_twist(eta[6:])
        acceleration = pi @ (u1 + u2 + theta) + tipping * twist
        eta = np.concatenate([eta[:6] + DT * eta[6:] + 0.5 * DT**2 * acceleration, eta[6:] + DT * acceleration])
    assert along_twist(eta[:6]) == pytest.approx(lean, rel=0.05)  # the plant leans as it must
    np.testing.assert_allclose(l1.state.theta_hat, pi @ theta, atol=0.05)
    assert np.max(np.abs(l1.state.beta_hat)) < 0.5 * config.l1.beta_bound


@pytest.mark.filterwarnings('ignore:Input "a" has an eigenvalue pair')
@pytest.mark.parametrize(
    "change, words",
    [
        ({"pd.kp_x": 0.0}, "must be positive"),
        ({"trot.kd_pitch": 0.0}, "trot"),
        ({"l1.q_scale": 100.0}, "spectral radius"),
    ],
)
def test_a_reference_model_that_cannot_work_is_refused_and_nothing_changes(change, words):
    l1 = L1Adaptation(PAPER)
    p_before = l1.p.copy()
    bad = ControllerConfig.from_values(load_preset("iros2021") | change)
    with pytest.raises(ValueError, match=words):
        reference_model_p(bad)
    with pytest.raises(ValueError, match=words):
        l1.configure(bad)
    assert l1.config is PAPER
    np.testing.assert_array_equal(l1.p, p_before)
