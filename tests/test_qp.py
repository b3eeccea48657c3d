"""The balance QP against hand-solved cases."""

import numpy as np
import osqp

from a1studio.control.qp import BalanceQP, QPWeights, friction_matrix, wrench_matrix

FEET = np.array([[0.18, -0.13, -0.28], [0.18, 0.13, -0.28], [-0.18, -0.13, -0.28], [-0.18, 0.13, -0.28]])
WEIGHTS = QPWeights(np.array([5, 5, 10, 50, 25, 20.0]), 0.01, 0.001, 0.6, 5.0, 250.0)
MG = 12.0 * 9.81


def test_static_symmetric_stance_shares_weight_equally():
    qp = BalanceQP(eps=1e-7)
    result = qp.solve(FEET, np.ones(4, bool), np.array([0, 0, MG, 0, 0, 0]), WEIGHTS)
    forces = result.forces_n.reshape(4, 3)
    # With F_prev = 0 the unconstrained optimum of S_z (4f - mg)^2 + 4 (g1 + g2) f^2 is:
    s_z, g = WEIGHTS.s[2], WEIGHTS.gamma1 + WEIGHTS.gamma2
    expected = s_z * MG / (4 * s_z + g)
    assert result.solved
    np.testing.assert_allclose(forces[:, 2], expected, rtol=1e-5)
    np.testing.assert_allclose(forces[:, :2], 0.0, atol=1e-4)
    assert abs(forces[:, 2].sum() - MG) < 0.01 * MG


def test_friction_bound_is_active_when_shear_exceeds_mu():
    qp = BalanceQP(eps=1e-7)
    shear = 100.0  # 25 N per foot, above mu * F_z = 0.6 * 29.4 N
    result = qp.solve(FEET, np.ones(4, bool), np.array([shear, 0, MG, 0, 0, 0]), WEIGHTS)
    forces = result.forces_n.reshape(4, 3)
    assert result.solved
    assert np.all(forces[:, 0] <= WEIGHTS.mu * forces[:, 2] + 1e-3)
    np.testing.assert_allclose(forces[:, 0], WEIGHTS.mu * forces[:, 2], atol=1e-2)
    assert forces[:, 0].sum() < shear


def test_swing_leg_is_pinned_to_zero_and_others_carry_the_wrench():
    qp = BalanceQP(eps=1e-7)
    contact = np.array([True, True, True, False])
    b = np.array([0, 0, MG, 0, 0, 0])
    for _ in range(30):  # converge through the gamma2 smoothing term
        result = qp.solve(FEET, contact, b, WEIGHTS)
    forces = result.forces_n.reshape(4, 3)
    assert np.all(forces[3] == 0.0)
    assert np.all(forces[:3, 2] >= WEIGHTS.fz_min_n - 1e-4)
    achieved = wrench_matrix(FEET) @ result.forces_n
    assert abs(achieved[2] - MG) < 0.02 * MG


def test_inactive_constraints_give_the_unconstrained_closed_form():
    qp = BalanceQP(eps=1e-8)
    solver = qp.solver
    loose = QPWeights(WEIGHTS.s, WEIGHTS.gamma1, WEIGHTS.gamma2, 1.2, 5.0, 250.0)
    b = np.array([20.0, -10.0, MG, 0.3, -0.5, 0.2])
    result = qp.solve(FEET, np.ones(4, bool), b, loose)
    assert qp.solver is solver  # one OSQP instance, updated in place
    # Closed form: (A^T S A + (g1 + g2) I) F = A^T S b (F_prev = 0), valid while no bound is active.
    a = wrench_matrix(FEET)
    s = np.diag(loose.s)
    expected = np.linalg.solve(a.T @ s @ a + (loose.gamma1 + loose.gamma2) * np.eye(12), a.T @ s @ b)
    fz = expected[2::3]
    assert np.all(fz > 5.0) and np.all(np.abs(expected[0::3]) < 1.2 * fz) and np.all(np.abs(expected[1::3]) < 1.2 * fz)
    np.testing.assert_allclose(result.forces_n, expected, atol=1e-3)


def _walk_like_inputs(ticks: int = 400, seed: int = 3):
    """Random feet, wrenches and a contact pattern lifting one leg at a time; mu and F_z,max change midway."""
    rng = np.random.default_rng(seed)
    for tick in range(ticks):
        feet = FEET + rng.normal(0.0, 0.01, (4, 3))
        contact = np.ones(4, bool)
        if (tick // 40) % 2:
            contact[(tick // 80) % 4] = False
        b = np.array([0, 0, MG, 0, 0, 0]) + rng.normal(0.0, [15, 15, 20, 2, 2, 1])
        weights = WEIGHTS if tick < ticks // 2 else QPWeights(WEIGHTS.s, 0.02, 0.002, 0.45, 8.0, 180.0)
        yield feet, contact, b, weights


def _bounds_with_inf(contact, w: QPWeights):
    """l, u of the friction/normal rows written out independently, with +-inf as the public API takes them."""
    lower, upper = np.zeros(20), np.zeros(20)
    for leg in np.flatnonzero(contact):
        r = 5 * leg
        lower[r : r + 5] = [-np.inf, 0.0, -np.inf, 0.0, w.fz_min_n]
        upper[r : r + 5] = [0.0, np.inf, 0.0, np.inf, w.fz_max_n]
    return lower, upper


def test_per_tick_path_matches_the_public_osqp_api_bit_for_bit():
    qp = BalanceQP()
    twin = osqp.OSQP()
    twin.setup(**qp.setup_problem)
    mu = WEIGHTS.mu
    iterations = set()
    for feet, contact, b, w in _walk_like_inputs():
        result = qp.solve(feet, contact, b, w)
        px, q, _, _ = (t.copy() for t in qp.terms)
        lower, upper = _bounds_with_inf(contact, w)
        update = dict(Px=px, q=q, l=lower, u=upper)
        if w.mu != mu:
            mu = w.mu
            update["Ax"] = friction_matrix(mu).data
        twin.update(**update)
        reference = twin.solve(raise_error=False)
        expected = reference.x * np.repeat(contact, 3)
        assert result.solved and reference.info.status == result.status
        assert reference.info.iter == result.iterations
        assert np.array_equal(expected.view(np.int64), result.forces_n.view(np.int64))  # every bit
        iterations.add(result.iterations)
    assert len(iterations) > 1  # warm starts that converge at once would prove little
