"""The balance QP of the paper, solved with one OSQP instance kept for life.

World frame. The decision variable F (12,) stacks the four foot forces: the
force the ground applies on each foot [N]. With r_i = p_i - p_c,

    A = [ I3      ...  I3      ]        A F = b_d  (desired wrench on the trunk)
        [ [r_1]x  ...  [r_4]x  ]

    minimise  (A F - b_d)^T S (A F - b_d) + gamma1 |F|^2 + gamma2 |F - F_prev|^2
    s.t.      |F_x|, |F_y| <= mu F_z,  fz_min <= F_z <= fz_max   (stance legs)
              F = 0                                             (swing legs)

In OSQP form: P = 2 (A^T S A + (gamma1 + gamma2) I), q = -2 (A^T S b_d + gamma2 F_prev).
The sparsity pattern never changes: P is stored as its full upper triangle and
swing legs keep their constraint rows, pinned by l = u = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

from a1studio.control.jit import njit

NUM_FORCES = 12
ROWS_PER_LEG = 5  # Fx - mu Fz, Fx + mu Fz, Fy - mu Fz, Fy + mu Fz, Fz
_UPPER_ROWS, _UPPER_COLS = np.triu_indices(NUM_FORCES)
_COLUMN_MAJOR = np.lexsort((_UPPER_ROWS, _UPPER_COLS))
UPPER_ROWS, UPPER_COLS = _UPPER_ROWS[_COLUMN_MAJOR], _UPPER_COLS[_COLUMN_MAJOR]
_SOLVED = (int(osqp.SolverStatus.OSQP_SOLVED), int(osqp.SolverStatus.OSQP_SOLVED_INACCURATE))


@dataclass(frozen=True)
class QPWeights:
    """S (6,) on [force xyz, torque xyz]; gamma1, gamma2; friction and F_z bounds [N]."""

    s: np.ndarray
    gamma1: float
    gamma2: float
    mu: float
    fz_min_n: float
    fz_max_n: float


@dataclass
class QPResult:
    """One QP solve: forces [N, world, ground on foot] (12,), OSQP status, whether it solved, iterations."""

    forces_n: np.ndarray  # (12,) world frame
    status: str
    solved: bool
    iterations: int


@njit
def wrench_matrix(r_feet_m: np.ndarray) -> np.ndarray:
    """A (6x12) for foot positions relative to the COM, world frame (4, 3)."""
    a = np.zeros((6, NUM_FORCES))
    for leg in range(4):
        x, y, z = r_feet_m[leg, 0], r_feet_m[leg, 1], r_feet_m[leg, 2]
        c = 3 * leg
        a[0, c], a[1, c + 1], a[2, c + 2] = 1.0, 1.0, 1.0
        a[3, c + 1], a[3, c + 2] = -z, y
        a[4, c], a[4, c + 2] = z, -x
        a[5, c], a[5, c + 1] = -y, x
    return a


@njit
def fill_qp_terms(
    r_feet_m: np.ndarray,
    s: np.ndarray,
    gamma1: float,
    gamma2: float,
    b_desired: np.ndarray,
    previous_n: np.ndarray,
    contact: np.ndarray,
    fz_min_n: float,
    fz_max_n: float,
    infinity: float,
    px: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:
    """OSQP's P (upper triangle, column-major values (78,)), q (12,) and the bounds l, u (20,), in place.

    Bounds of the 20 friction/normal rows: stance legs bounded, swing legs pinned to 0 (l = u = 0);
    "unbounded" is +-`infinity` (OSQP_INFTY: what `osqp.OSQP.update` clips +-inf to)."""
    a = wrench_matrix(r_feet_m)
    a_s = a.T * s  # A^T S
    hessian = 2.0 * (a_s @ a)
    for k in range(len(UPPER_ROWS)):
        px[k] = hessian[UPPER_ROWS[k], UPPER_COLS[k]]
        if UPPER_ROWS[k] == UPPER_COLS[k]:
            px[k] += 2.0 * (gamma1 + gamma2)
    gradient = a_s @ b_desired
    for k in range(NUM_FORCES):
        q[k] = -2.0 * (gradient[k] + gamma2 * previous_n[k])
    lower[:] = 0.0
    upper[:] = 0.0
    for leg in range(4):
        if contact[leg]:
            r = ROWS_PER_LEG * leg
            lower[r], upper[r + 1] = -infinity, infinity  # Fx - mu Fz <= 0, Fx + mu Fz >= 0
            lower[r + 2], upper[r + 3] = -infinity, infinity
            lower[r + 4], upper[r + 4] = fz_min_n, fz_max_n


@njit
def forces_from_solution(
    x: np.ndarray, contact: np.ndarray, previous_n: np.ndarray, converged: bool
) -> tuple[np.ndarray, bool]:
    """The QP's forces (12,) [N]: OSQP's x with swing legs exactly 0 when it converged to finite values,
    else the previous forces; and whether it did."""
    solved = converged
    for k in range(NUM_FORCES):
        solved = solved and np.isfinite(x[k])
    forces = np.empty(NUM_FORCES)
    for k in range(NUM_FORCES):
        forces[k] = x[k] * (1.0 if contact[k // 3] else 0.0) if solved else previous_n[k]
    return forces, solved


def friction_matrix(mu: float) -> sp.csc_matrix:
    """The friction pyramid rows |F_x|, |F_y| <= mu F_z of all four feet (sparse, 16 x 12)."""
    rows = []
    for leg in range(4):
        block = np.zeros((ROWS_PER_LEG, NUM_FORCES))
        x, y, z = 3 * leg, 3 * leg + 1, 3 * leg + 2
        block[0, x], block[0, z] = 1.0, -mu
        block[1, x], block[1, z] = 1.0, mu
        block[2, y], block[2, z] = 1.0, -mu
        block[3, y], block[3, z] = 1.0, mu
        block[4, z] = 1.0
        rows.append(block)
    return sp.csc_matrix(np.vstack(rows))


class BalanceQP:
    """One balance QP, warm-started from its previous solution every tick.

    The problem is set up once through osqp's public API (`solver`); each tick
    then writes P, q, l and u into preallocated buffers (`terms`) and hands
    them to the compiled solver object `osqp.OSQP` wraps, skipping the
    wrapper's per-call work that changes nothing here: argument clipping
    (done by `fill_qp_terms`), the derivative cache, and the result
    namespace built from every info field. `tests/test_qp.py` checks this
    path against `solver.update` + `solver.solve` bit for bit.
    """

    def __init__(self, eps: float = 1e-4, max_iter: int = 400):
        self._mu = 0.6
        p0 = sp.csc_matrix((np.ones(len(UPPER_ROWS)), (UPPER_ROWS, UPPER_COLS)), shape=(NUM_FORCES, NUM_FORCES))
        self.terms = (
            np.zeros(len(UPPER_ROWS)),
            np.zeros(NUM_FORCES),
            np.zeros(4 * ROWS_PER_LEG),
            np.zeros(4 * ROWS_PER_LEG),
        )  # P values, q, l, u of the latest solve
        _, _, lower, upper = self.terms
        fill_qp_terms(
            np.zeros((4, 3)),
            np.ones(6),
            0.0,
            0.0,
            np.zeros(6),
            np.zeros(NUM_FORCES),
            np.ones(4, np.bool_),
            0.0,
            100.0,
            np.inf,
            *self.terms,
        )  # set up with all four feet down
        self.solver = osqp.OSQP()
        self.setup_problem = dict(
            P=p0,
            q=np.zeros(NUM_FORCES),
            A=friction_matrix(self._mu),
            l=lower.copy(),
            u=upper.copy(),
            verbose=False,
            polishing=False,
            warm_starting=True,
            eps_abs=eps,
            eps_rel=eps,
            max_iter=max_iter,
            adaptive_rho=True,
            check_termination=5,
            scaling=0,
        )  # the arguments of `solver.setup`, for a twin solver driven through the public API
        self.solver.setup(**self.setup_problem)
        self._compiled = self.solver._solver  # the extension's solver: update_data_vec/_mat, solve, info, solution
        self._infinity = float(self.solver.constant("OSQP_INFTY"))
        self.previous_n = np.zeros(NUM_FORCES)

    def reset(self, forces_n: np.ndarray | None = None) -> None:
        """Forget the previous forces (the gamma_2 term), or start from `forces_n`."""
        self.previous_n = np.zeros(NUM_FORCES) if forces_n is None else np.array(forces_n, dtype=float)

    def solve(self, r_feet_m: np.ndarray, contact: np.ndarray, b_desired: np.ndarray, w: QPWeights) -> QPResult:
        """Forces (12,) for foot positions r (4,3) relative to the COM, world frame."""
        contact = np.asarray(contact, bool)
        px, q, lower, upper = self.terms
        fill_qp_terms(
            r_feet_m,
            w.s,
            w.gamma1,
            w.gamma2,
            b_desired,
            self.previous_n,
            contact,
            w.fz_min_n,
            w.fz_max_n,
            self._infinity,
            px,
            q,
            lower,
            upper,
        )
        solver = self._compiled
        solver.update_data_vec(q=q, l=lower, u=upper)
        if w.mu != self._mu:
            self._mu = w.mu
            solver.update_data_mat(P_x=px, P_i=None, A_x=friction_matrix(w.mu).data, A_i=None)
        else:
            solver.update_data_mat(P_x=px, P_i=None, A_x=None, A_i=None)
        solver.solve()
        info = solver.info
        forces, solved = forces_from_solution(solver.solution.x, contact, self.previous_n, info.status_val in _SOLVED)
        self.previous_n = forces
        return QPResult(forces, info.status, solved, info.iter)
