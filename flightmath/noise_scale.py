"""A stick noise whose size follows the state (issue 19: "noise fitted to the expert's
residuals", with the variance a Gaussian head would learn; docs/likeness.md "A noise that
follows the state").

A policy's residual on its demonstrations (the pilot's stick minus the policy's answer) is
not equally large everywhere: on our dev sets the aileron's is about 0.065 in steady flight
and about 0.11 while the aircraft rolls fast (the pilot's reaction delay, drawn every
frame, moves its stick most where the state moves most). A noise of one size is then too
large in calm flight and too small in the manoeuvres.

Model, per stick axis a (pure functions; no I/O):

    log sigma_a^2(x) = clip(b_a + w_a . z(x), lo_a, hi_a),   z(x) = (|x| - m) / s

``|x|`` is the absolute value of every network input, so a state and its mirror image (the
sign of roll, roll rate, yaw rate and the lateral waypoint coordinates flipped) get the same
size, as the mirrored training data asks. m and s standardise |x| over the fitted rows.
(b_a, w_a) maximise the Gaussian likelihood of the residual r_a ~ N(0, sigma_a^2(x))
(``fit_log_variance``: a convex problem, solved by Newton's method with a small ridge on
w), and [lo_a, hi_a] is the central 99 % of the fitted log variance over those rows
(``CLIP_PERCENTILES``), so a state the demonstrations seldom or never visited gets no larger or
smaller noise than the ones they visit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Ridge on the weights (not the intercept), per fitted row: keeps the Newton steps
#: well-posed when two inputs move together.
RIDGE_PER_ROW = 1e-2
#: Newton iterations at most, and the change of the mean negative log-likelihood per row
#: below which the fit has converged.
MAX_ITER = 100
TOL = 1e-10
#: Smallest residual variance the fit works with (stick units^2): a constant axis (zero
#: residual) would otherwise push the log variance to minus infinity.
MIN_VAR = 1e-10
#: The clip range of the log variance: these percentiles of its fitted values.
CLIP_PERCENTILES = (0.5, 99.5)


@dataclass(frozen=True)
class LogVarianceModel:
    """log sigma^2(x) per axis = clip(intercept + weights . z(x), lo, hi) (module docstring)."""

    abs_mean: np.ndarray
    """m: the mean of |x| over the fitted rows, (F,)."""
    abs_std: np.ndarray
    """s: the standard deviation of |x| over the fitted rows (1 where it is 0), (F,)."""
    intercept: np.ndarray
    """b, (A,)."""
    weights: np.ndarray
    """w, (A, F)."""
    log_var_range: np.ndarray
    """[[lo, hi]] per axis, (A, 2)."""

    def __post_init__(self) -> None:
        f = np.shape(self.abs_mean)
        a = np.shape(self.intercept)
        shapes_ok = (
            len(f) == 1 and len(a) == 1 and np.shape(self.abs_std) == f
            and np.shape(self.weights) == (a[0], f[0])
            and np.shape(self.log_var_range) == (a[0], 2)
        )  # fmt: skip
        if not shapes_ok:
            raise ValueError(
                f"log-variance model shapes do not fit: abs_mean {f}, abs_std "
                f"{np.shape(self.abs_std)}, intercept {a}, weights {np.shape(self.weights)}, "
                f"log_var_range {np.shape(self.log_var_range)}"
            )
        arrays = (self.abs_mean, self.abs_std, self.intercept, self.weights, self.log_var_range)
        if not all(np.all(np.isfinite(v)) for v in arrays):
            raise ValueError("log-variance model values must be finite")
        if np.any(np.asarray(self.abs_std) <= 0):
            raise ValueError("log-variance model abs_std must be > 0")
        lo, hi = np.asarray(self.log_var_range, dtype=float).T
        if np.any(lo > hi):
            raise ValueError("log-variance model log_var_range needs lo <= hi on every axis")

    @property
    def n_inputs(self) -> int:
        return int(np.shape(self.abs_mean)[0])

    def log_var(self, x: np.ndarray) -> np.ndarray:
        """log sigma^2 per axis for one state (F,) -> (A,), or rows (N, F) -> (N, A)."""
        x = np.asarray(x, dtype=float)
        z = (np.abs(x) - self.abs_mean) / self.abs_std
        eta = z @ np.asarray(self.weights).T + self.intercept
        lo, hi = np.asarray(self.log_var_range, dtype=float).T
        return np.clip(eta, lo, hi)

    def sigma(self, x: np.ndarray) -> np.ndarray:
        """sigma per axis (stick units) for one state (F,) -> (A,), or rows -> (N, A)."""
        return np.exp(0.5 * self.log_var(x))

    def to_record(self) -> dict:
        """JSON-ready lists (``from_record`` reads them back)."""
        return {
            "abs_mean": np.asarray(self.abs_mean, dtype=float).tolist(),
            "abs_std": np.asarray(self.abs_std, dtype=float).tolist(),
            "intercept": np.asarray(self.intercept, dtype=float).tolist(),
            "weights": np.asarray(self.weights, dtype=float).tolist(),
            "log_var_range": np.asarray(self.log_var_range, dtype=float).tolist(),
        }

    @classmethod
    def from_record(cls, rec: dict) -> LogVarianceModel:
        """The model of a ``to_record`` dict (KeyError, TypeError or ValueError when it is
        not one)."""
        keys = {"abs_mean", "abs_std", "intercept", "weights", "log_var_range"}
        if not isinstance(rec, dict) or set(rec) != keys:
            got = sorted(rec) if isinstance(rec, dict) else type(rec).__name__
            raise ValueError(f"log-variance model needs exactly {sorted(keys)}, got {got}")
        return cls(**{k: np.asarray(rec[k], dtype=float) for k in keys})


def _nll(y: np.ndarray, eta: np.ndarray) -> float:
    """Mean Gaussian negative log-likelihood per row, less constants: y e^-eta + eta."""
    return float(np.mean(y * np.exp(-eta) + eta))


def fit_axis(y: np.ndarray, z: np.ndarray, ridge: float) -> tuple[float, np.ndarray]:
    """(b, w) minimising sum_i [y_i exp(-eta_i) + eta_i] + ridge/2 ||w||^2 with eta = b + z w,
    y >= 0 the squared residuals: the Gaussian log-likelihood of r ~ N(0, exp(eta)). Newton's
    method with step halving from the constant fit (b = log mean y, w = 0), so the result
    is never worse than a constant variance."""
    n, f = z.shape
    zz = np.c_[np.ones(n), z]
    beta = np.zeros(f + 1)
    beta[0] = np.log(max(float(y.mean()), MIN_VAR))
    pen = np.full(f + 1, ridge)
    pen[0] = 0.0

    def objective(b: np.ndarray) -> float:
        return _nll(y, zz @ b) + 0.5 * float(pen @ (b * b)) / n

    cur = objective(beta)
    for _ in range(MAX_ITER):
        eta = zz @ beta
        q = y * np.exp(-eta)  # the weights of the Hessian
        grad = zz.T @ (1.0 - q) / n + pen * beta / n
        hess = (zz * q[:, None]).T @ zz / n + np.diag(pen) / n
        try:
            step = np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            break
        t, new = 1.0, None
        while t > 1e-6:
            cand = beta - t * step
            val = objective(cand)
            if np.isfinite(val) and val <= cur:
                new = (cand, val)
                break
            t *= 0.5
        if new is None:
            break
        beta, prev = new[0], cur
        cur = new[1]
        if prev - cur < TOL:
            break
    return float(beta[0]), beta[1:]


def fit_log_variance(
    r: np.ndarray, x: np.ndarray, *, ridge_per_row: float = RIDGE_PER_ROW
) -> LogVarianceModel:
    """The Gaussian-likelihood log-variance model of a centred residual ``r`` (N, A) on the
    states ``x`` (N, F) it was taken at (module docstring). ValueError on mismatched shapes,
    non-finite values or fewer than 10 rows."""
    r = np.asarray(r, dtype=float)
    x = np.asarray(x, dtype=float)
    if r.ndim != 2 or x.ndim != 2 or len(r) != len(x):
        raise ValueError(f"residual {r.shape} and states {x.shape} do not match")
    if len(r) < 10:
        raise ValueError(f"a log-variance fit needs at least 10 rows, got {len(r)}")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(x))):
        raise ValueError("residual and states must be finite")
    ax = np.abs(x)
    m = ax.mean(axis=0)
    s = ax.std(axis=0)
    s = np.where(s > 0, s, 1.0)
    z = (ax - m) / s
    b, w, ranges = [], [], []
    for a in range(r.shape[1]):
        y = np.maximum(r[:, a] ** 2, MIN_VAR)
        ba, wa = fit_axis(y, z, ridge_per_row * len(r))
        eta = ba + z @ wa
        b.append(ba)
        w.append(wa)
        lo, hi = np.percentile(eta, CLIP_PERCENTILES)
        ranges.append([float(lo), float(hi)])
    return LogVarianceModel(abs_mean=m, abs_std=s, intercept=np.array(b), weights=np.array(w),
                            log_var_range=np.array(ranges))  # fmt: skip
