"""Controllability and feedback design of the linearised hover (Sun & Wang 2007, J Exp Biol
210:2714-2722, on this project's quasi-steady A and B).

Continuous model dx/dt = A x + B u (state (du+, dw+, dq+, dtheta), time unit c/U, inputs
(dPhi, dphi_bar, dalpha1, dalpha2) in rad, u = -K x). Pieces, named as in python-control:

* :func:`ctrb`, controllability rank, and the PBH test per mode (:func:`pbh`): a mode with
  eigenvalue lambda is reachable from the inputs S iff rank [lambda I - A, B_S] = n; its strength
  is the cosine |w^H b| / (|w| |b|) with w the left eigenvector (modal controllability).
* :func:`lqr` (scipy's continuous Riccati solver) and :func:`dlqr` (discrete).
* :func:`structured_lqr`: the LQR cost minimised over gains restricted to a sparsity pattern
  (output-feedback LQR, Levine & Athans 1970, IEEE TAC 15:44): the rule by which the gains of
  Sun & Wang's structure are chosen.
* :func:`loop_margins`: per input loop (the other loops closed), the gain margins (lower and upper
  multiplier of the loop gain that keep the closed loop stable), the phase margin and the delay
  margin, exactly from the loop's characteristic polynomials; :func:`delay_margin` for one delay
  common to all loops (det(I + e^{-j w tau} L(j w)) = 0, eigenvalue loci of L on a frequency grid,
  refined by bisection).
* The loop as the node runs it: once per wingbeat (zero-order hold over a wingbeat, switched at
  the stroke reversal where the kinematics blend the change), with the measurement D wingbeats old.
  :func:`wingbeat_map` (x_{k+1} = Phi x_k + Gamma u_k), :func:`delayed_model` (state
  z_k = (x_{k-D}, u_{k-D}, ..., u_{k-1}), the controller knows its own past outputs),
  :func:`sampled_closed_loop` (a controller designed for D run with an actual delay D').
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_continuous_are, solve_continuous_lyapunov, solve_discrete_are
from scipy.optimize import minimize

#: A mode counts as reached by an input set if its PBH cosine exceeds this (the symmetric
#: dronefly's exact zeros come out ~1e-16).
PBH_TOLERANCE = 1e-6


# ---------------------------------------------------------------- controllability

def ctrb(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[B, AB, ..., A^{n-1} B]."""
    a, b = np.asarray(a, float), np.asarray(b, float).reshape(len(a), -1)
    blocks = [b]
    for _ in range(len(a) - 1):
        blocks.append(a @ blocks[-1])
    return np.hstack(blocks)


def controllability_rank(a: np.ndarray, b: np.ndarray) -> int:
    """Numerical rank of :func:`ctrb` with the state scaled by the columns' size (the states
    of Eq. 27 differ by orders of magnitude in their input response); via singular values."""
    c = ctrb(a, b)
    s = np.linalg.svd(c, compute_uv=False)
    return int(np.sum(s > max(c.shape) * np.finfo(float).eps * 1e3 * s[0])) if s[0] > 0 else 0


@dataclass(frozen=True)
class ModeReach:
    eigenvalue: complex          # of A (the Im >= 0 member of a pair)
    cosines: tuple[float, ...]   # |w^H b_j| / (|w| |b_j|) per input
    reached: tuple[bool, ...]    # cosine > PBH_TOLERANCE


def pbh(a: np.ndarray, b: np.ndarray) -> tuple[ModeReach, ...]:
    """Per eigenvalue of A (complex pairs once, Im > 0), which single inputs reach it. A set of
    inputs reaches a mode iff one of its members does (for a simple eigenvalue)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    values, left = _left_eigenvectors(a)
    out = []
    for lam, w in zip(values, left.T):
        if lam.imag < 0.0:
            continue
        cos = []
        for j in range(b.shape[1]):
            nb = np.linalg.norm(b[:, j])
            cos.append(float(abs(np.conj(w) @ b[:, j]) / (np.linalg.norm(w) * nb)) if nb > 0 else 0.0)
        out.append(ModeReach(complex(lam), tuple(cos), tuple(c > PBH_TOLERANCE for c in cos)))
    out.sort(key=lambda m: (-m.eigenvalue.real, -m.eigenvalue.imag))
    return tuple(out)


def _left_eigenvectors(a: np.ndarray):
    """Eigenvalues and left eigenvectors w (w^H A = lambda w^H) as columns."""
    values, right = np.linalg.eig(a)
    left = np.linalg.inv(right).conj().T
    return values, left


@dataclass(frozen=True)
class InputSetReach:
    inputs: tuple[str, ...]
    rank: int                    # of ctrb(A, B_S)
    controllable: bool
    modes_reached: tuple[bool, ...]   # per ModeReach of :func:`pbh`, in its order


def controllability_table(a: np.ndarray, b: np.ndarray, names, sizes=(1, 2)) -> tuple[InputSetReach, ...]:
    """Rank and modes reached for every input set of the given sizes (and all inputs)."""
    names = tuple(names)
    modes = pbh(a, b)
    rows = []
    subsets = [c for k in sizes for c in itertools.combinations(range(len(names)), k)]
    subsets.append(tuple(range(len(names))))
    for subset in subsets:
        rank = controllability_rank(a, b[:, list(subset)])
        reached = tuple(any(m.reached[j] for j in subset) for m in modes)
        rows.append(InputSetReach(tuple(names[j] for j in subset), rank, rank == len(a), reached))
    return tuple(rows)


# ---------------------------------------------------------------- designs

def bryson_weights(state_max, input_max) -> tuple[np.ndarray, np.ndarray]:
    """Bryson's rule: Q = diag(1/x_max^2), R = diag(1/u_max^2)."""
    return np.diag(1.0 / np.square(state_max)), np.diag(1.0 / np.square(input_max))


def lqr(a, b, q, r):
    """Continuous LQR, as python-control's ``lqr``: (K, S, E) with u = -K x, S the Riccati
    solution, E the closed-loop eigenvalues."""
    s = solve_continuous_are(a, b, q, r)
    k = np.linalg.solve(r, b.T @ s)
    return k, s, np.linalg.eigvals(a - b @ k)


def dlqr(phi, gamma, q, r):
    """Discrete LQR, as python-control's ``dlqr``: (K, S, E), u_k = -K x_k."""
    s = solve_discrete_are(phi, gamma, q, r)
    k = np.linalg.solve(r + gamma.T @ s @ gamma, gamma.T @ s @ phi)
    return k, s, np.linalg.eigvals(phi - gamma @ k)


def lqr_cost(a, b, k, q, r, x0_cov) -> float:
    """J = trace(P X0), (A-BK)^T P + P (A-BK) + Q + K^T R K = 0; inf if A - BK is unstable."""
    acl = a - b @ k
    if np.max(np.linalg.eigvals(acl).real) >= 0.0:
        return math.inf
    p = solve_continuous_lyapunov(acl.T, -(q + k.T @ r @ k))
    return float(np.trace(p @ x0_cov))


def structured_lqr(a, b, q, r, pattern: np.ndarray, x0_cov=None, start=None):
    """Gains K with K[~pattern] = 0 minimising :func:`lqr_cost` (Levine & Athans 1970).

    Start: the full LQR gain masked to the pattern if that is stabilising, else ``start``. The
    search runs on the free gains scaled by the start's magnitudes (Nelder-Mead, then BFGS).
    Returns (K, J, J_full_lqr)."""
    pattern = np.asarray(pattern, bool)
    x0_cov = np.eye(len(a)) if x0_cov is None else x0_cov
    k_full, s_full, _ = lqr(a, b, q, r)
    j_full = float(np.trace(s_full @ x0_cov))
    k0 = np.where(pattern, k_full, 0.0) if start is None else np.asarray(start, float)
    if not math.isfinite(lqr_cost(a, b, k0, q, r, x0_cov)):
        raise ValueError("the masked LQR gain does not stabilise; give a stabilising start")
    scale = np.where(np.abs(k0[pattern]) > 0, np.abs(k0[pattern]), 1.0)

    def unpack(p):
        k = np.zeros_like(k0)
        k[pattern] = p * scale
        return k

    def cost(p):
        return lqr_cost(a, b, unpack(p), q, r, x0_cov)

    p = k0[pattern] / scale
    res = minimize(cost, p, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12 * j_full,
                                                            "maxiter": 20000, "maxfev": 40000})
    res2 = minimize(cost, res.x, method="BFGS")
    best = res2.x if res2.fun <= res.fun else res.x
    k = unpack(best)
    return k, cost(best), j_full


# ---------------------------------------------------------------- margins

@dataclass(frozen=True)
class LoopMargins:
    loop: str                          # input name
    gain_margin_lower: float           # smallest multiplier of this loop's gain still stable (0 if none)
    gain_margin_upper: float           # largest (inf if none)
    phase_margin_deg: float            # at the crossover that gives the smallest delay margin (nan: none)
    crossover_uc: float                # that crossover frequency (rad per c/U)
    delay_margin_uc: float             # delay of this loop alone that destabilises (c/U; inf: none)


def _poly_at_jw(coeffs: np.ndarray) -> np.ndarray:
    """Coefficients (highest first) in w of c(j w) for a real polynomial c(s) (highest first)."""
    c = np.asarray(coeffs, float)
    deg = len(c) - 1
    return np.array([ck * (1j) ** (deg - i) for i, ck in enumerate(c)])


def _real_nonneg_roots(poly: np.ndarray) -> np.ndarray:
    poly = np.trim_zeros(np.asarray(poly, float), "f")
    if poly.size <= 1:
        return np.array([])
    r = np.roots(poly)
    scale = max(1.0, float(np.max(np.abs(r)))) if r.size else 1.0
    r = r[np.abs(r.imag) < 1e-7 * scale].real
    return np.unique(np.round(r[r >= -1e-12], 14).clip(min=0.0))


def scalar_loop_margins(p: np.ndarray, n: np.ndarray, name: str = "loop") -> LoopMargins:
    """Margins of the loop L(s) = n(s)/p(s) closed with unit negative feedback (1 + L = 0),
    exactly: phase crossovers from Im(n(jw) conj p(jw)) = 0, gain crossovers from
    |n(jw)|^2 = |p(jw)|^2 (polynomials in w), critical gains -1/L(jw)."""
    p = np.asarray(p, float)
    n = np.asarray(n, float)
    pj, nj = _poly_at_jw(p), _poly_at_jw(n)
    cross = np.polymul(nj, np.conj(pj))            # n(jw) conj(p(jw)), as a polynomial in w
    w_phase = np.concatenate([[0.0], _real_nonneg_roots(cross.imag)])
    mag = np.polysub(np.polymul(nj, np.conj(nj)).real, np.polymul(pj, np.conj(pj)).real)
    w_gain = _real_nonneg_roots(mag)

    def loop(w):
        den = np.polyval(p, 1j * w)
        return np.polyval(n, 1j * w) / den if den != 0.0 else complex(math.inf)

    lower, upper = 0.0, math.inf
    for w in w_phase:
        val = loop(w)
        if abs(val) == 0.0 or not np.isfinite(val):
            continue
        k = -1.0 / val
        if abs(k.imag) > 1e-6 * abs(k) or k.real <= 0.0:
            continue
        k = k.real
        if k < 1.0:
            lower = max(lower, k)
        elif k > 1.0:
            upper = min(upper, k)
    best = (math.inf, math.nan, math.nan)
    for w in w_gain:
        if w <= 0.0:
            continue
        pm = math.degrees(np.angle(loop(w))) + 180.0
        pm = (pm + 180.0) % 360.0 - 180.0
        tau = (math.radians(pm) % (2 * math.pi)) / w
        if tau < best[0]:
            best = (tau, pm, w)
    return LoopMargins(name, lower, upper, best[1], best[2], best[0])


def loop_margins(a, b, k, names) -> tuple[LoopMargins, ...]:
    """Per input loop j with a non-zero gain row: L_j(s) = K_j (sI - A + B_{-j} K_{-j})^{-1} b_j."""
    a, b, k = (np.asarray(x, float) for x in (a, b, k))
    out = []
    for j, name in enumerate(names):
        if not np.any(k[j]):
            continue
        others = [i for i in range(b.shape[1]) if i != j]
        a_o = a - b[:, others] @ k[others]
        p = np.poly(a_o)
        p_closed = np.poly(a_o - np.outer(b[:, j], k[j]))
        n = p_closed - p
        # n is a difference of two monic polynomials: its leading coefficient is exactly 0 and a
        # coefficient at the level of the cancellation's round-off is a zero too (else it
        # would add spurious crossovers far beyond the loop's bandwidth)
        noise = 1e-10 * np.maximum(np.abs(p), np.abs(p_closed))
        n = np.where(np.abs(n) <= noise, 0.0, n)
        out.append(scalar_loop_margins(p, np.trim_zeros(n, "f"), name))
    return tuple(out)


def delay_margin(a, b, k, w_min=1e-5, w_max=1e3, points=6000) -> tuple[float, float]:
    """The smallest delay tau common to all loops (u(t) = -K x(t - tau)) at which a closed-loop
    root reaches the imaginary axis, and its frequency: e^{-j w tau} mu = -1 for an eigenvalue mu
    of L(jw) = K (jwI - A)^{-1} B with |mu| = 1. (inf, nan) if |mu| never crosses 1."""
    a, b, k = (np.asarray(x, float) for x in (a, b, k))
    eye = np.eye(len(a))

    def mags(w):
        mu = np.linalg.eigvals(k @ np.linalg.solve(1j * w * eye - a, b))
        return np.sort(np.abs(mu)), mu

    grid = np.logspace(math.log10(w_min), math.log10(w_max), points)
    m = np.array([mags(w)[0] for w in grid]) - 1.0
    best = (math.inf, math.nan)
    for idx in range(m.shape[1]):
        for i in np.flatnonzero(np.sign(m[:-1, idx]) * np.sign(m[1:, idx]) < 0):
            lo, hi = grid[i], grid[i + 1]
            flo = m[i, idx]
            for _ in range(80):
                mid = math.sqrt(lo * hi)
                fm = mags(mid)[0][idx] - 1.0
                if np.sign(fm) == np.sign(flo):
                    lo, flo = mid, fm
                else:
                    hi = mid
            w = math.sqrt(lo * hi)
            mu = mags(w)[1]
            mu = mu[np.argmin(np.abs(np.abs(mu) - 1.0))]
            tau = ((np.angle(mu) + math.pi) % (2 * math.pi)) / w
            if tau < best[0]:
                best = (float(tau), float(w))
    return best


# ---------------------------------------------------------------- the sampled, delayed loop

def wingbeat_map(a, b, period):
    """Zero-order hold over one period: Phi = e^{A T}, Gamma = int_0^T e^{A s} ds B."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a, b
    e = expm(big * period)
    return e[:n, :n], e[:n, n:]


@dataclass(frozen=True)
class WingbeatPlant:
    """The once-per-wingbeat design plant on all four inputs (rad), non-dimensional states:
    x_{k+1} = Phi x_k + Gamma_prev u_{k-1} + Gamma u_k + Gamma_next u_{k+1}. ``source``
    "cycle_average": Phi = e^{AT}, Gamma = int_0^T e^{As} ds B from the derivatives, no
    Gamma_prev / Gamma_next (:func:`cycle_average_plant`); "wingbeat": the linearised map of
    the wingbeat-resolved simulation (insect_sim.dynamics.wingbeat_plant)."""

    phi: np.ndarray                     # (n, n)
    gamma: np.ndarray                   # (n, 4) on u_k
    gamma_prev: np.ndarray              # (n, 4) on u_{k-1}
    gamma_next: np.ndarray              # (n, 4) on u_{k+1}
    period_nd: float                    # wingbeat period, c/U
    source: str

    def columns(self, cols) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Gamma, Gamma_prev, Gamma_next) of the inputs ``cols`` (indices into the four)."""
        return self.gamma[:, cols], self.gamma_prev[:, cols], self.gamma_next[:, cols]


def cycle_average_plant(a, b, period) -> WingbeatPlant:
    phi, gamma = wingbeat_map(a, b, period)
    zero = np.zeros_like(gamma)
    return WingbeatPlant(phi, gamma, zero, zero.copy(), float(period), "cycle_average")


def delayed_model(phi, gamma, delay: int, gamma_prev=None, gamma_next=None):
    """z_{k+1} = F z_k + G u_k with z_k = (x_{k-D}, u_{k-D}, ..., u_{k-1}): the measurement is
    D steps old and the controller knows the D inputs it has sent since (D = 0: z = x).

    With ``gamma_prev`` / ``gamma_next`` the plant is x_{k+1} = Phi x_k + Gamma_prev u_{k-1} +
    Gamma u_k + Gamma_next u_{k+1} (an input felt over three steps, as the kinematics' blend
    makes it); then D >= 1 and z_k = (x_{k-D}, u_{k-D-1}, u_{k-D}, ..., u_{k-1}): u_{k-D+1},
    the Gamma_next term of x_{k-D+1}, is the newest input for D = 1 (G's state block) and in
    the memory for D >= 2."""
    n, m = gamma.shape
    if gamma_prev is None and gamma_next is None:
        size = n + delay * m
        f = np.zeros((size, size))
        g = np.zeros((size, m))
        f[:n, :n] = phi
        if delay == 0:
            g[:n] = gamma
            return f, g
        f[:n, n:n + m] = gamma                      # x_{k-D+1} = Phi x_{k-D} + Gamma u_{k-D}
        for i in range(delay - 1):                  # shift the input memory
            f[n + i * m:n + (i + 1) * m, n + (i + 1) * m:n + (i + 2) * m] = np.eye(m)
        g[n + (delay - 1) * m:] = np.eye(m)
        return f, g
    if delay < 1:
        raise ValueError("a plant with Gamma_prev / Gamma_next needs a delay >= 1")
    gp = np.zeros_like(gamma) if gamma_prev is None else np.asarray(gamma_prev, float)
    gn = np.zeros_like(gamma) if gamma_next is None else np.asarray(gamma_next, float)
    mem = delay + 1                                 # u_{k-D-1} .. u_{k-1}
    size = n + mem * m

    def u(i):                                       # block of u_{k-D-1+i}
        return slice(n + i * m, n + (i + 1) * m)

    f = np.zeros((size, size))
    g = np.zeros((size, m))
    f[:n, :n] = phi
    f[:n, u(0)] = gp
    f[:n, u(1)] = gamma
    if delay == 1:
        g[:n] = gn
    else:
        f[:n, u(2)] = gn
    for i in range(mem - 1):
        f[u(i), u(i + 1)] = np.eye(m)
    g[u(mem - 1)] = np.eye(m)
    return f, g


@dataclass(frozen=True)
class SampledController:
    """u_k = -K_x y_k - sum_i K_u[i] u_{k-M+i} (i = 0..M-1), y_k the measured state (D steps
    old) and M = len(k_inputs) the inputs remembered: M = D for a plant with the input felt in
    one step, D + 1 with Gamma_prev (:func:`delayed_model`)."""

    k_state: np.ndarray                 # (m, n)
    k_inputs: tuple[np.ndarray, ...]    # M gains (m, m) on u_{k-M}, ..., u_{k-1}
    design_delay: int

    @classmethod
    def from_augmented(cls, k_aug: np.ndarray, n: int, delay: int) -> "SampledController":
        m = k_aug.shape[0]
        mem = (k_aug.shape[1] - n) // m
        return cls(k_aug[:, :n], tuple(k_aug[:, n + i * m:n + (i + 1) * m] for i in range(mem)), delay)

    @property
    def memory(self) -> int:
        return len(self.k_inputs)

    def control(self, measured: np.ndarray, past_inputs) -> np.ndarray:
        """``past_inputs`` = (u_{k-1}, u_{k-2}, ...), at least M of them."""
        u = -self.k_state @ measured
        for i, k in enumerate(self.k_inputs):
            u = u - k @ past_inputs[self.memory - 1 - i]
        return u


def sampled_closed_loop(phi, gamma, controller: SampledController, actual_delay: int,
                        gamma_prev=None, gamma_next=None) -> np.ndarray:
    """Transition matrix of the plant x_{k+1} = Phi x_k + Gamma u_k (+ Gamma_prev u_{k-1}
    + Gamma_next u_{k+1}, e.g. an identified model or :class:`WingbeatPlant`) with the
    controller fed y_k = x_{k - actual_delay}. State xi_k = (x_k, ..., x_{k-L}, u_{k-1}, ...,
    u_{k-M}). The Gamma_next term is the controller's u_{k+1}, a row of xi_{k+1}: with L >= 1
    it does not read x_{k+1}; with L = 0 the x_{k+1} it reads is solved for."""
    n, m = gamma.shape
    lx, mu = actual_delay, max(controller.memory, 1)
    size = n * (lx + 1) + m * mu

    def xs(i):
        return slice(n * i, n * (i + 1))

    def us(i):                                  # u_{k-1-i}
        return slice(n * (lx + 1) + m * i, n * (lx + 1) + m * (i + 1))

    # u_k as a row block of xi_k
    u_row = np.zeros((m, size))
    u_row[:, xs(lx)] -= controller.k_state
    for i, k in enumerate(controller.k_inputs):     # gain on u_{k-M+i} = u_{k-1-(M-1-i)}
        u_row[:, us(controller.memory - 1 - i)] -= k
    t = np.zeros((size, size))
    t[xs(0), xs(0)] = phi
    t[xs(0)] += gamma @ u_row
    if gamma_prev is not None:
        t[xs(0), us(0)] += gamma_prev
    for i in range(lx):
        t[xs(i + 1), xs(i)] = np.eye(n)
    t[us(0)] = u_row
    for i in range(mu - 1):
        t[us(i + 1), us(i)] = np.eye(m)
    if gamma_next is not None and np.any(gamma_next):
        # x_{k+1} = t_x xi_k + Gamma_next (U_x x_{k+1} + U_r t xi_k), U_x the row's x_{k+1} block
        u_x = u_row[:, xs(0)]
        rest = u_row.copy()
        rest[:, xs(0)] = 0.0
        t[xs(0)] = np.linalg.solve(np.eye(n) - gamma_next @ u_x, t[xs(0)] + gamma_next @ (rest @ t))
    return t


def spectral_radius(t: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(t)))) if t.size else 0.0


def tolerated_delays(phi, gamma, controller: SampledController, max_delay: int = 8,
                     gamma_prev=None, gamma_next=None) -> tuple[int, ...]:
    """The actual delays 0..max_delay (wingbeats) for which the sampled closed loop is stable."""
    return tuple(d for d in range(max_delay + 1)
                 if spectral_radius(sampled_closed_loop(phi, gamma, controller, d, gamma_prev, gamma_next)) < 1.0)
