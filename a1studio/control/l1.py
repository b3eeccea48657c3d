"""L1 adaptive compensation u2 for the force-based controller (paper, section III).

Convention, written once and tested:
- The true closed loop is eta' = D eta + H (u + theta): theta [m/s^2, rad/s^2]
  is the acceleration the nominal model fails to predict. A load heavier than
  the nominal model makes the trunk fall short of the commanded acceleration,
  so under an extra load theta_z < 0, theta_hat_z settles negative and
  u2_z = -C(s) theta_hat_z settles positive (more vertical force).
- theta_hat = alpha_hat |eta| + beta_hat (6,).
- Predictor: eta_hat' = D eta_hat + H a_hat, with a_hat = u1_hat + u2 + theta_hat,
  u1_hat = -K_P e_hat - K_D de_hat. With `reference_qp` the predictor's
  acceleration is what its own balance QP (same constraints) can deliver:
  a_hat = M_bar^-1 (A F_hat - G_bar), so force limits shape eta_hat as they
  shape eta. The predictor is discretised exactly for an input held over the
  tick (double integrator: Phi = I + D T, Gd = (T I + D T^2 / 2) H).
- eta_tilde = eta_hat - eta; y_alpha = -H^T P eta_tilde |eta|, y_beta = -H^T P eta_tilde,
  alpha_hat' = Gamma Proj(alpha_hat, y_alpha), beta_hat' = Gamma Proj(beta_hat, y_beta),
  integrated with explicit Euler: the adaptation loop's fastest discrete
  eigenvalue is checked by `adaptation_stiffness` (Gamma lambda_max(H^T P H) T).
- P solves A_m^T P + P A_m = -Q, A_m = [0 I; -K_P -K_D],
  Q = q_scale diag(q_position I6, I6) (the paper leaves Q open; weighting the
  position block makes the slowest adaptation mode ~20x faster than Q = I);
  recomputed when K_P, K_D or Q change and checked symmetric positive definite.
- u2 = -C(s) theta_hat, C(s) = omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2),
  discretised by zero-order hold (matrix exponential) at the control period.
- Projection: each element is kept in the convex set |x_i| <= bound; the
  update is shrunk smoothly over the outer band of relative width eps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from a1studio.control.config import ControllerConfig
from a1studio.control.jit import njit
from a1studio.control.qp import BalanceQP, wrench_matrix

PROJECTION_EPS = 0.1
NOMINAL_DT_S = 0.001  # the 1 kHz control period the checks assume unless told otherwise


def lyapunov_q(q_scale: float, q_position: float) -> np.ndarray:
    """Q = q_scale diag(q_position I6, I6)."""
    return q_scale * np.diag(np.concatenate([np.full(6, q_position), np.ones(6)]))


def lyapunov_p(kp: np.ndarray, kd: np.ndarray, q: np.ndarray) -> np.ndarray:
    """P (12x12) with A_m^T P + P A_m = -Q; raises if P is not positive definite."""
    a_m = closed_loop_matrix(kp, kd)
    # scipy solves a X + X a^H = q: pass a = A_m^T and q = -Q.
    p = scipy.linalg.solve_continuous_lyapunov(a_m.T, -q)
    p = 0.5 * (p + p.T)
    if np.min(np.linalg.eigvalsh(p)) <= 0:
        raise ValueError("Lyapunov P is not positive definite: K_P and K_D must be positive")
    return p


def closed_loop_matrix(kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """A_m = [0 I6; -K_P -K_D]."""
    a = np.zeros((12, 12))
    a[:6, 6:] = np.eye(6)
    a[6:, :6] = -np.diag(kp)
    a[6:, 6:] = -np.diag(kd)
    return a


def lowpass_zoh(omega_n_radps: float, zeta: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation (Ad 2x2, Bd 2,) of C(s) in the state x = [y, y']."""
    a = np.array([[0.0, 1.0], [-(omega_n_radps**2), -2.0 * zeta * omega_n_radps]])
    b = np.array([0.0, omega_n_radps**2])
    block = np.zeros((3, 3))
    block[:2, :2], block[:2, 2] = a, b
    e = scipy.linalg.expm(block * dt_s)
    return e[:2, :2], e[:2, 2]


@njit
def projection(estimate: np.ndarray, direction: np.ndarray, bound: float, eps: float = PROJECTION_EPS) -> np.ndarray:
    """Proj(x, y) elementwise for the convex set |x_i| <= bound.

    f(x) = ((1 + eps) x^2 - bound^2) / (eps bound^2) is <= 0 well inside and 1 on
    the bound; where f > 0 and y points outward the update is scaled by 1 - f.
    """
    if bound <= 0:
        return np.zeros_like(direction)
    f = ((1.0 + eps) * estimate**2 - bound**2) / (eps * bound**2)
    outward = (f > 0) & (direction * estimate > 0)
    return np.where(outward, direction * (1.0 - np.minimum(f, 1.0)), direction)


def adaptation_stiffness(p: np.ndarray, gamma: np.ndarray, dt_s: float) -> float:
    """lambda_max(Gamma^1/2 H^T P H Gamma^1/2) T: must be well below 1 for explicit Euler."""
    root = np.sqrt(gamma)
    return float(np.max(np.linalg.eigvalsh(root[:, None] * p[6:, 6:] * root[None, :])) * dt_s)


def adaptation_spectral_radius(kp: np.ndarray, kd: np.ndarray, gamma: np.ndarray, p: np.ndarray, dt_s: float) -> float:
    """Spectral radius of the discrete loop (eta_tilde, beta_tilde) as this module integrates it.

    With the input held over a tick, eta_tilde[k+1] = (Phi - Gd K) eta_tilde[k] + Gd beta_tilde[k] and
    beta_tilde[k+1] = beta_tilde[k] - T Gamma H^T P eta_tilde[k]; below 1 means the adaptation converges.
    """
    phi = np.eye(12)
    phi[:6, 6:] = dt_s * np.eye(6)
    gd = np.vstack([0.5 * dt_s**2 * np.eye(6), dt_s * np.eye(6)])
    k = np.hstack([np.diag(kp), np.diag(kd)])
    loop = np.block([[phi - gd @ k, gd], [-dt_s * gamma[:, None] * p[6:, :], np.eye(6)]])
    return float(np.max(np.abs(np.linalg.eigvals(loop))))


def reference_model_p(config: ControllerConfig, dt_s: float = NOMINAL_DT_S) -> dict[str, np.ndarray]:
    """P of the reference model for each gain set ("walk" = pd.*, "trot"), checked usable.

    Raises ValueError naming the gain set when P is not positive definite (a K_P or K_D of zero)
    or when the adaptation loop, integrated as `_advance` does at `dt_s`, would be unstable
    (spectral radius >= 1: Gamma or Q too large for the control period)."""
    q = lyapunov_q(config.l1.q_scale, config.l1.q_position)
    p_by_gait = {}
    for gait in ("walk", "trot"):
        kp, kd = config.pd_gains(gait)
        label = "pd.*" if gait == "walk" else "trot.* (with pd.*)"
        try:
            p = lyapunov_p(kp, kd, q)
        except ValueError:
            raise ValueError(
                f"gains {label}: every K_P and K_D must be positive for the L1 reference model "
                f"(K_P {kp.tolist()}, K_D {kd.tolist()})"
            ) from None
        radius = adaptation_spectral_radius(kp, kd, config.l1.gamma, p, dt_s)
        if radius >= 1.0:
            raise ValueError(
                f"gains {label}: the adaptation loop would diverge at a {1e3 * dt_s:g} ms tick "
                f"(spectral radius {radius:.4f} >= 1): lower Gamma, l1.q_scale or l1.q_position"
            )
        p_by_gait[gait] = p
    return p_by_gait


@dataclass
class L1State:
    """The L1 internals of one tick: predictor eta_hat, estimates alpha_hat, beta_hat, theta_hat, the filter state,
    eta_tilde, u2, u1_hat and the reference QP's forces."""

    eta_hat: np.ndarray = field(default_factory=lambda: np.zeros(12))
    alpha_hat: np.ndarray = field(default_factory=lambda: np.zeros(6))
    beta_hat: np.ndarray = field(default_factory=lambda: np.zeros(6))
    filter_x: np.ndarray = field(default_factory=lambda: np.zeros((2, 6)))  # [y; y'] per axis
    theta_hat: np.ndarray = field(default_factory=lambda: np.zeros(6))
    eta_tilde: np.ndarray = field(default_factory=lambda: np.zeros(12))
    u2: np.ndarray = field(default_factory=lambda: np.zeros(6))
    u1_hat: np.ndarray = field(default_factory=lambda: np.zeros(6))
    forces_hat_n: np.ndarray = field(default_factory=lambda: np.zeros(12))
    qp_status: str = ""


class L1Adaptation:
    """The state predictor, adaptation law and filter of the L1 controller."""

    p: np.ndarray  # the Lyapunov P (12x12) of the current gains

    def __init__(self, config: ControllerConfig):
        self.state = L1State()
        self.reference_qp = BalanceQP()
        self._gains_key: tuple | None = None
        self._filter_key: tuple | None = None
        self._p_by_gait: dict[str, np.ndarray] = {}
        self.dt_s = NOMINAL_DT_S  # the control period of the latest tick [s]
        self.configure(config)

    def configure(self, config: ControllerConfig) -> None:
        """Take a new configuration, all or nothing.

        P and H^T P of each gain set (pd.*, and the trot's) and the filter are
        computed and checked first (P positive definite, the discrete adaptation
        loop stable at the control period of the latest tick, 1 ms before the
        first: `reference_model_p`); only when every check passes is anything
        stored. Raises ValueError, naming the gain set and the cause, and keeps
        the old configuration otherwise.
        """
        key = (
            tuple(config.kp),
            tuple(config.kd),
            tuple(config.kp_trot),
            tuple(config.kd_trot),
            config.l1.q_scale,
            config.l1.q_position,
            tuple(config.l1.gamma),
            self.dt_s,
        )
        p_by_gait = self._p_by_gait if key == self._gains_key else reference_model_p(config, self.dt_s)
        filter_key = (config.l1.omega_n_radps, config.l1.zeta, self.dt_s)
        ad, bd = lowpass_zoh(*filter_key)
        self.config = config
        self._p_by_gait, self._gains_key = p_by_gait, key
        self._pt_h_by_gait = {gait: np.ascontiguousarray(p[:, 6:].T) for gait, p in p_by_gait.items()}  # H^T P
        self.p = p_by_gait["walk"]
        self._ad, self._bd, self._filter_key = ad, bd, filter_key

    def _filter(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        key = (self.config.l1.omega_n_radps, self.config.l1.zeta, dt_s)
        if key != self._filter_key:
            self._ad, self._bd = lowpass_zoh(*key)
            self._filter_key = key
            self.dt_s = dt_s
        return self._ad, self._bd

    def reseed(self, eta: np.ndarray) -> None:
        """Start the adaptation afresh when the adaptive controller is switched on.

        theta_hat = 0 (alpha_hat, beta_hat and the filter at rest) and the
        predictor at the measured eta, so u2 grows from zero through C(s).
        Estimates left from an earlier adaptive spell are dropped, never
        applied: they describe the robot as it was then, and applying them at
        once would be a step in u2.
        """
        self.reset(eta)

    def reset(self, eta: np.ndarray | None = None) -> None:
        """Forget the adaptation: theta_hat = 0, filter at rest, predictor at eta."""
        self.state = L1State()
        if eta is not None:
            self.state.eta_hat = np.array(eta, dtype=float)
        self.reference_qp.reset()

    def step(
        self,
        eta: np.ndarray,
        feet_rel_m: np.ndarray,
        contact: np.ndarray,
        mass_matrix: np.ndarray,
        gravity_wrench: np.ndarray,
        dt_s: float,
        gait: str = "walk",
    ) -> np.ndarray:
        """One tick: returns u2 (6,) and advances predictor, adaptation and filter. `gait` picks
        the PD gains of the reference model (and so P), as the controller does."""
        cfg, s = self.config, self.state
        ad, bd = self._filter(dt_s)
        gains_gait = "trot" if gait == "trot" else "walk"
        kp, kd = cfg.pd_gains(gains_gait)
        self.p = self._p_by_gait[gains_gait]
        pt_h = self._pt_h_by_gait[gains_gait]
        projector, theta_hat, u2, u1_hat, acceleration_hat, wrench_hat = _prediction(
            eta,
            feet_rel_m,
            contact,
            mass_matrix,
            gravity_wrench,
            s.alpha_hat,
            s.beta_hat,
            s.filter_x,
            s.eta_hat,
            kp,
            kd,
        )
        through_qp = cfg.l1.reference_qp
        if through_qp:
            result = self.reference_qp.solve(feet_rel_m, contact, wrench_hat, cfg.qp)
            s.forces_hat_n, s.qp_status = result.forces_n, result.status
        s.eta_tilde = _adaptation(
            eta,
            theta_hat,
            acceleration_hat,
            through_qp,
            feet_rel_m,
            s.forces_hat_n,
            mass_matrix,
            gravity_wrench,
            pt_h,
            cfg.l1.gamma,
            cfg.l1.alpha_bound,
            cfg.l1.beta_bound,
            ad,
            bd,
            dt_s,
            s.alpha_hat,
            s.beta_hat,
            s.eta_hat,
            s.filter_x,
            projector,
        )
        s.theta_hat, s.u2, s.u1_hat = theta_hat, u2, u1_hat
        return u2


SPANNING_TWICE_AREA_M2 = 0.01  # stance feet spanning a triangle this large (|cross|, m^2) are far from collinear


@njit
def actuated_projector(feet_rel_m, contact, mass_matrix):
    """M_bar-orthogonal projector (6x6) onto the accelerations the stance feet can produce.

    Twists n with n^T A_s = 0 (A_s the stance columns of the wrench matrix) are the motions no foot
    force does work on: with two feet down, the rotation about the line through them. Accelerations
    along them cannot be commanded; Pi = I - N (N^T M N)^-1 N^T M removes them (identity for three or
    more feet not on one line, zero in flight). Three stance feet spanning a triangle of twice-area at least
    `SPANNING_TWICE_AREA_M2` give the identity at once; otherwise `projector_by_eigen` finds N."""
    if stance_spans_plane(feet_rel_m, contact):
        return np.eye(6)
    return projector_by_eigen(feet_rel_m, contact, mass_matrix)


@njit
def stance_spans_plane(feet_rel_m, contact):
    """Whether three of the stance feet span a triangle with |(p2 - p1) x (p3 - p1)| >= SPANNING_TWICE_AREA_M2."""
    for i in range(4):
        for j in range(i + 1, 4):
            for k in range(j + 1, 4):
                if contact[i] and contact[j] and contact[k]:
                    if (
                        np.linalg.norm(np.cross(feet_rel_m[j] - feet_rel_m[i], feet_rel_m[k] - feet_rel_m[i]))
                        >= SPANNING_TWICE_AREA_M2
                    ):
                        return True
    return False


@njit
def projector_by_eigen(feet_rel_m, contact, mass_matrix):
    """`actuated_projector` with N from the eigenvectors of A_s A_s^T whose eigenvalues are below 1e-9 of
    the largest (any stance set, flight included)."""
    a = wrench_matrix(feet_rel_m)
    for leg in range(4):
        if not contact[leg]:
            a[:, 3 * leg : 3 * leg + 3] = 0.0
    gram = a @ a.T
    w, v = np.linalg.eigh(gram)
    tol = 1e-9 * max(w[-1], 1e-12)
    count = 0
    for i in range(6):
        if w[i] <= tol:
            count += 1
    projector = np.eye(6)
    if count == 0:
        return projector
    null = np.ascontiguousarray(v[:, :count])
    mn = mass_matrix @ null
    projector -= null @ np.linalg.solve(null.T @ mn, mn.T)
    return projector


@njit
def _prediction(eta, feet_rel_m, contact, mass_matrix, gravity_wrench, alpha_hat, beta_hat, filter_x, eta_hat, kp, kd):
    """The tick up to the reference QP: the actuated projector, the predictor tied to the measurement along
    unactuated directions (in place), theta_hat, u2, u1_hat, the predictor's acceleration and the wrench
    M_bar a_hat + G_bar the reference QP is asked for."""
    projector = actuated_projector(feet_rel_m, contact, mass_matrix)
    _drop_unactuated(eta_hat, eta, projector)
    theta_hat, u2, u1_hat, acceleration_hat = _predict(eta, alpha_hat, beta_hat, filter_x, eta_hat, kp, kd, projector)
    return projector, theta_hat, u2, u1_hat, acceleration_hat, mass_matrix @ acceleration_hat + gravity_wrench


@njit
def _adaptation(
    eta,
    theta_hat,
    acceleration_hat,
    through_qp,
    feet_rel_m,
    forces_hat_n,
    mass_matrix,
    gravity_wrench,
    pt_h,
    gamma,
    alpha_bound,
    beta_bound,
    ad,
    bd,
    dt_s,
    alpha_hat,
    beta_hat,
    eta_hat,
    filter_x,
    projector,
):
    """The tick after the reference QP: with `through_qp` the predictor accelerates as the QP's forces
    `forces_hat_n` do; then `_advance` (in place). Returns eta_tilde."""
    if through_qp:
        acceleration_hat = _achieved_acceleration(feet_rel_m, forces_hat_n, mass_matrix, gravity_wrench)
    return _advance(
        eta,
        theta_hat,
        acceleration_hat,
        pt_h,
        gamma,
        alpha_bound,
        beta_bound,
        ad,
        bd,
        dt_s,
        alpha_hat,
        beta_hat,
        eta_hat,
        filter_x,
        projector,
    )


@njit
def _drop_unactuated(eta_hat, eta, projector):
    """Tie the predictor to the measurement along unactuated directions (both e and de blocks)."""
    tilde = eta_hat - eta
    eta_hat[:6] = eta[:6] + projector @ tilde[:6]
    eta_hat[6:] = eta[6:] + projector @ tilde[6:]


@njit
def _predict(eta, alpha_hat, beta_hat, filter_x, eta_hat, kp, kd, projector):
    """theta_hat, u2 = -C(s) theta_hat (the filter's output), u1_hat and the predictor's acceleration."""
    theta_hat = projector @ (alpha_hat * np.linalg.norm(eta) + beta_hat)
    u2 = -filter_x[0].copy()
    u1_hat = -kp * eta_hat[:6] - kd * eta_hat[6:]
    return theta_hat, u2, u1_hat, u1_hat + u2 + theta_hat


@njit
def _achieved_acceleration(feet_rel_m, forces_n, mass_matrix, gravity_wrench):
    """M_bar^-1 (A F_hat - G_bar): what the reference QP's forces accelerate the nominal trunk by."""
    return np.linalg.solve(mass_matrix, wrench_matrix(feet_rel_m) @ forces_n - gravity_wrench)


@njit
def _advance(
    eta,
    theta_hat,
    acceleration_hat,
    pt_h,
    gamma,
    alpha_bound,
    beta_bound,
    ad,
    bd,
    dt_s,
    alpha_hat,
    beta_hat,
    eta_hat,
    filter_x,
    projector,
):
    """Adaptation (with projection), exact predictor step and filter step, in place; returns eta_tilde."""
    eta_tilde = eta_hat - eta
    y_beta = -(projector @ (pt_h @ eta_tilde))
    eta_norm = np.linalg.norm(eta)
    alpha_hat += dt_s * gamma * projection(alpha_hat, y_beta * eta_norm, alpha_bound)
    beta_hat += dt_s * gamma * projection(beta_hat, y_beta, beta_bound)
    for i in range(6):
        alpha_hat[i] = min(max(alpha_hat[i], -alpha_bound), alpha_bound)
        beta_hat[i] = min(max(beta_hat[i], -beta_bound), beta_bound)
        # Exact ZOH step of the predictor (double integrator per axis).
        eta_hat[i] += dt_s * eta_hat[6 + i] + 0.5 * dt_s * dt_s * acceleration_hat[i]
        eta_hat[6 + i] += dt_s * acceleration_hat[i]
        y, dy = filter_x[0, i], filter_x[1, i]
        filter_x[0, i] = ad[0, 0] * y + ad[0, 1] * dy + bd[0] * theta_hat[i]
        filter_x[1, i] = ad[1, 0] * y + ad[1, 1] * dy + bd[1] * theta_hat[i]
    return eta_tilde
