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

NUM_FORCES = 12
ROWS_PER_LEG = 5  # Fx - mu Fz, Fx + mu Fz, Fy - mu Fz, Fy + mu Fz, Fz
_UPPER_ROWS, _UPPER_COLS = np.triu_indices(NUM_FORCES)
_COLUMN_MAJOR = np.lexsort((_UPPER_ROWS, _UPPER_COLS))
UPPER_ROWS, UPPER_COLS = _UPPER_ROWS[_COLUMN_MAJOR], _UPPER_COLS[_COLUMN_MAJOR]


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
    forces_n: np.ndarray  # (12,) world frame
    status: str
    solved: bool
    iterations: int


_FORCE_ROWS = np.tile(np.eye(3), (1, 4))
_IDENTITY = np.eye(NUM_FORCES)
_SOLVED = (int(osqp.SolverStatus.OSQP_SOLVED), int(osqp.SolverStatus.OSQP_SOLVED_INACCURATE))
# Positions in A of the entries of the four [r_i]x blocks: (row, column, component, sign).
_SKEW_ENTRIES = [(3 + i, 3 * leg + j, k, sign) for leg in range(4)
                 for (i, j, k, sign) in ((0, 1, 2, -1.0), (0, 2, 1, 1.0), (1, 0, 2, 1.0),
                                         (1, 2, 0, -1.0), (2, 0, 1, -1.0), (2, 1, 0, 1.0))]
_SKEW_ROWS = np.array([e[0] for e in _SKEW_ENTRIES])
_SKEW_COLS = np.array([e[1] for e in _SKEW_ENTRIES])
_SKEW_LEGS = np.repeat(np.arange(4), 6)
_SKEW_COMPONENTS = np.array([e[2] for e in _SKEW_ENTRIES])
_SKEW_SIGNS = np.array([e[3] for e in _SKEW_ENTRIES])


def wrench_matrix(r_feet_m: np.ndarray) -> np.ndarray:
    """A (6x12) for foot positions relative to the COM, world frame (4, 3)."""
    a = np.zeros((6, NUM_FORCES))
    a[0:3] = _FORCE_ROWS
    a[_SKEW_ROWS, _SKEW_COLS] = _SKEW_SIGNS * np.asarray(r_feet_m)[_SKEW_LEGS, _SKEW_COMPONENTS]
    return a


def friction_matrix(mu: float) -> sp.csc_matrix:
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


_STANCE_LOWER = np.array([-np.inf, 0.0, -np.inf, 0.0, 1.0])  # last entry scaled by fz_min
_STANCE_UPPER = np.array([0.0, np.inf, 0.0, np.inf, 1.0])  # last entry scaled by fz_max
_FZ_ROW = np.array([0, 0, 0, 0, 1], bool)


def constraint_bounds(contact: np.ndarray, fz_min_n: float, fz_max_n: float) -> tuple[np.ndarray, np.ndarray]:
    """(l, u) of the 20 friction/normal rows: stance legs bounded, swing legs pinned to 0."""
    lower = np.where(_FZ_ROW, fz_min_n, _STANCE_LOWER)
    upper = np.where(_FZ_ROW, fz_max_n, _STANCE_UPPER)
    stance = np.repeat(np.asarray(contact, bool), ROWS_PER_LEG)
    return np.where(stance, np.tile(lower, 4), 0.0), np.where(stance, np.tile(upper, 4), 0.0)


class BalanceQP:
    """One balance QP, warm-started from its previous solution every tick."""

    def __init__(self, eps: float = 1e-4, max_iter: int = 400):
        self._mu = 0.6
        p0 = sp.csc_matrix((np.ones(len(UPPER_ROWS)), (UPPER_ROWS, UPPER_COLS)), shape=(NUM_FORCES, NUM_FORCES))
        self._a_constraint = friction_matrix(self._mu)
        lower, upper = constraint_bounds(np.ones(4, bool), 0.0, 100.0)
        self.solver = osqp.OSQP()
        self.solver.setup(
            p0, np.zeros(NUM_FORCES), self._a_constraint, lower, upper,
            verbose=False, polishing=False, warm_starting=True,
            eps_abs=eps, eps_rel=eps, max_iter=max_iter, adaptive_rho=True, check_termination=5,
        )
        self.previous_n = np.zeros(NUM_FORCES)
        self._bounds_cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def _bounds(self, contact: np.ndarray, fz_min_n: float, fz_max_n: float) -> tuple[np.ndarray, np.ndarray]:
        key = (tuple(bool(c) for c in contact), fz_min_n, fz_max_n)
        if key not in self._bounds_cache:
            if len(self._bounds_cache) > 64:
                self._bounds_cache.clear()
            self._bounds_cache[key] = constraint_bounds(contact, fz_min_n, fz_max_n)
        return self._bounds_cache[key]

    def reset(self, forces_n: np.ndarray | None = None) -> None:
        self.previous_n = np.zeros(NUM_FORCES) if forces_n is None else np.array(forces_n, dtype=float)

    def solve(self, r_feet_m: np.ndarray, contact: np.ndarray, b_desired: np.ndarray, w: QPWeights) -> QPResult:
        """Forces (12,) for foot positions r (4,3) relative to the COM, world frame."""
        a = wrench_matrix(r_feet_m)
        a_s = a.T * w.s  # A^T S
        hessian = 2.0 * (a_s @ a) + (2.0 * (w.gamma1 + w.gamma2)) * _IDENTITY
        gradient = -2.0 * (a_s @ b_desired + w.gamma2 * self.previous_n)
        lower, upper = self._bounds(contact, w.fz_min_n, w.fz_max_n)
        update = dict(Px=hessian[UPPER_ROWS, UPPER_COLS], q=gradient, l=lower, u=upper)
        if w.mu != self._mu:
            self._mu = w.mu
            update["Ax"] = friction_matrix(w.mu).data
        self.solver.update(**update)
        result = self.solver.solve(raise_error=False)
        status = result.info.status
        solved = result.info.status_val in _SOLVED and bool(np.isfinite(result.x).all())
        if solved:
            forces = result.x * np.repeat(contact, 3)
        else:
            forces = self.previous_n.copy()
        self.previous_n = forces
        return QPResult(forces, status, bool(solved), int(result.info.iter))
