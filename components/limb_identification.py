"""Identifying the limb model of :mod:`components.limb_model` from training records (numpy and scipy; the FMUs never
import this).

In the training runs x_Hd and its derivatives are known (the paper's training is supervised by x_Hd), so eq. (8)

    f = M_H ÿ + C_H ẏ + K_H(x) y,   y = x − x_Hd,   K_H(x) = Σ_i w_i s_i(x)

is linear in the unknowns (M_H, C_H, w_1 … w_l), with s_i the Gaussians of an RBF network of x. One bounded linear
least-squares solve (scipy's lsq_linear) gives them, with M_H, C_H ≥ 0 (a limb does not feed energy in) and a ridge
term on w.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.optimize import lsq_linear

from .limb_model import LimbModel
from .rbf_training import basis, grid_for_data

#: the stiffness floor, as a fraction of the least stiffness identified over the training range
FLOOR_FRACTION = 0.25


def identify_limb(
    f: Sequence[float],
    x: Sequence[float],
    x_dot: Sequence[float],
    x_ddot: Sequence[float],
    x_Hd: Sequence[float],
    x_Hd_dot: Sequence[float],
    x_Hd_ddot: Sequence[float],
    nodes: int = 11,
    width_scale: float = 0.8,
    margin: float = 0.05,
    ridge: float = 1e-10,
) -> LimbModel:
    """M̂_H, Ĉ_H and K̂_H(x) from recorded samples of the force, the limb's motion and the intention (all along the
    interaction axis, SI units). The report says how well eq. (8) explains the force."""
    columns = [np.asarray(v, dtype=float).ravel() for v in (f, x, x_dot, x_ddot, x_Hd, x_Hd_dot, x_Hd_ddot)]
    n = columns[0].shape[0]
    if n == 0 or any(c.shape[0] != n for c in columns):
        raise ValueError(
            f"identifying the limb needs as many samples of each signal, got {[c.shape[0] for c in columns]}"
        )
    if not all(np.all(np.isfinite(c)) for c in columns):
        raise ValueError("the limb's training data hold NaN or infinite values")
    if not (ridge >= 0.0 and math.isfinite(ridge)):
        raise ValueError(f"ridge must be a non-negative number, got {ridge!r}")
    f_, x_, xd, xdd, s, sd, sdd = columns
    y, y_dot, y_ddot = x_ - s, xd - sd, xdd - sdd
    stiffness = grid_for_data(("x",), x_.reshape(-1, 1), nodes, width_scale, margin)
    S = basis(stiffness, x_.reshape(-1, 1))  # (n, n_nodes)
    A = np.column_stack([y_ddot, y_dot, S * y[:, None]])
    n_nodes = stiffness.nodes
    # ‖A θ − f‖²/n + ridge ‖w‖², with the ridge as extra rows; M_H, C_H ≥ 0
    A_aug = np.vstack([A / math.sqrt(n), np.hstack([np.zeros((n_nodes, 2)), math.sqrt(ridge) * np.eye(n_nodes)])])
    b_aug = np.concatenate([f_ / math.sqrt(n), np.zeros(n_nodes)])
    lower = np.concatenate([[0.0, 0.0], np.full(n_nodes, -np.inf)])
    solution = lsq_linear(A_aug, b_aug, bounds=(lower, np.full(n_nodes + 2, np.inf)), method="bvls")
    M_H, C_H, w = float(solution.x[0]), float(solution.x[1]), solution.x[2:]
    stiffness = stiffness.with_weights(w)
    residual = A @ solution.x - f_
    grid = np.linspace(x_.min(), x_.max(), 201).reshape(-1, 1)
    K_grid = basis(stiffness, grid) @ w
    if not K_grid.min() > 0.0:
        raise ValueError(
            f"the identified stiffness is not positive over the training range (least "
            f"{K_grid.min():.4g} N/m): the training data do not determine the limb"
        )
    rms_f = float(np.sqrt(np.mean(f_**2)))
    report = {
        "method": "bounded least squares (eq. 8)",
        "samples": int(n),
        "nodes": int(n_nodes),
        "ridge": ridge,
        "M_H": M_H,
        "C_H": C_H,
        "K_H_range": [float(K_grid.min()), float(K_grid.max())],
        "rms_force_residual": float(np.sqrt(np.mean(residual**2))),
        "relative_force_residual": float(np.sqrt(np.mean(residual**2))) / rms_f if rms_f > 0 else 0.0,
    }
    return LimbModel(
        M_H, C_H, stiffness, FLOOR_FRACTION * float(K_grid.min()), (float(s.min()), float(s.max())), report
    )
