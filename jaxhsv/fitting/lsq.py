"""Least-squares fits of force coefficients: gradient-based (optax) and exact (lstsq).

The fitted objective, identical for both methods, is the weighted ridge least squares

    J(c) = 1/2 * sum_i w_i (y_i - x_i . c)^2 / sum_i w_i  +  1/2 * ridge * sum_{j != const} (s_j c_j)^2

with ``x_i`` the term values of sample i (``jaxhsv.fitting.terms``) and ``s_j`` the weighted RMS
of column j after centring (when the term set has a constant "1", every other column is centred
on its weighted mean and scaled to unit RMS before solving; the ridge acts on these scaled
coefficients and never on the constant). Samples that are invalid (an invalidating regime flag, or any
non-finite term or target) are excluded and counted.

``method="optax"``: a few Adam steps from zero, then optax L-BFGS (zoom line search) until the
gradient norm of J is below ``gtol`` times its initial value (or the iterate stops moving);
``converged`` means it reached ``max(gtol, 1000 eps)`` times the initial gradient norm (the paper's design card asks for
a gradient-based fit). By default J is evaluated from the residuals of all training samples
at every step (``gram=False``). J is a quadratic, so ``gram=True`` evaluates the same function
from the Gram matrix ``Z^T W Z`` and ``Z^T W y`` (one pass over the data, cost independent of n
per iteration) -- faster, but its value suffers cancellation near the minimum, which stalls the
line search at a relative gradient of about 1e-8 (measured), so it is not the default. ``method="lstsq"``: the exact minimiser by ``jnp.linalg.lstsq`` (SVD) of
the scaled, weighted, ridge-augmented system -- the cross-check.

**Anchors** (a trim-consistency term, docs/data.md §6a): ``anchors`` are k extra points (the
physics-based model's coefficients at its trim states, see ``trim_anchors``) that enter the
objective as

    J_a(c) = J(c) + 1/2 * anchor_weight * (1/k) * sum_a (y_a - x_a . c)^2

so that with a large ``anchor_weight`` the fit reproduces the physics-based model's forces at
its trim exactly: the trim equations of the curve-fit model then hold at the physics-based
model's trim, which is what makes the two trims agree. Both methods solve the same J_a (the
anchor rows are appended to the scaled system). Anchors are not samples: they are never held
out and do not enter the goodness of fit; their residuals are in ``stats[force]["anchor"]``.

Goodness of fit (``goodness_of_fit``): R^2, RMSE, max |error|, normalised RMSE and the
"fitting error" = sqrt(SSE / (n - p)) (the regression standard error, what MATLAB's ``fitlm`` /
``regress`` print as "Root Mean Squared Error"), each on the training samples and on held-out
samples. Source of the method: ours (the paper gives no details, section 3.3).
"""

from __future__ import annotations

import math

import numpy as np

from .._contracts.results import INVALID
from ..models.com import CoefficientSet
from .terms import FORCES, PAPER_TERMS, design_matrix, term_variables


class FitError(RuntimeError):
    """The gradient-based fit did not converge (raised only with ``throw=True``)."""


def goodness_of_fit(y, yhat, n_params: int, weights=None) -> dict:
    """Goodness of fit of predictions ``yhat`` for targets ``y``.

    Args:
        y, yhat: 1-D arrays (same units, here dimensionless coefficients).
        n_params: number of fitted coefficients p (for the dof-corrected fitting error).
        weights: optional non-negative sample weights (default all 1).

    Returns:
        dict with ``n``, ``r2`` = 1 - SSE/SST, ``rmse`` = sqrt(SSE / sum w), ``max_error`` =
        max |y - yhat|, ``nrmse`` = rmse / std(y), ``fitting_error`` = sqrt(SSE / (n - p)) (equal
        to rmse when n <= p), ``mean_abs_y``. Weighted sums use ``weights``.
    """
    y = np.asarray(y, dtype=np.float64)
    yhat = np.asarray(yhat, dtype=np.float64)
    w = np.ones_like(y) if weights is None else np.asarray(weights, dtype=np.float64)
    n = int(y.size)
    if n == 0:
        nan = float("nan")
        return {
            "n": 0,
            "r2": nan,
            "rmse": nan,
            "max_error": nan,
            "nrmse": nan,
            "fitting_error": nan,
            "mean_abs_y": nan,
        }
    r = y - yhat
    sw = float(np.sum(w))
    sse = float(np.sum(w * r * r))
    ybar = float(np.sum(w * y) / sw)
    sst = float(np.sum(w * (y - ybar) ** 2))
    rmse = math.sqrt(sse / sw)
    std = math.sqrt(sst / sw)
    dof = n - int(n_params)
    return {
        "n": n,
        "r2": 1.0 - sse / sst if sst > 0 else float("nan"),
        "rmse": rmse,
        "max_error": float(np.max(np.abs(r))),
        "nrmse": rmse / std if std > 0 else float("nan"),
        "fitting_error": math.sqrt(sse * n / (sw * dof)) if dof > 0 else rmse,
        "mean_abs_y": float(np.mean(np.abs(y))),
    }


def _scaled_system(X, y, w, const_mask):
    """Centre (when a constant term exists) and scale the columns to unit RMS, then weight.

    Returns (mu, s, Zw, yw) with z_j = (x_j - mu_j) / s_j; the constant column is left as ones.
    Centring removes the near-collinearity of e.g. Ma with the constant, which is what makes
    L-BFGS converge in tens rather than thousands of iterations. Source: ours (standard
    preconditioning of least squares).
    """
    wn = w / np.mean(w)
    has_const = bool(np.any(const_mask))
    mu = np.where(const_mask | (not has_const), 0.0, (wn @ X) / X.shape[0])
    Xc = X - mu
    s = np.sqrt((wn @ (Xc * Xc)) / X.shape[0])
    s = np.where(const_mask, 1.0, np.where(s > 0, s, 1.0))
    sw = np.sqrt(wn)
    Zw = (Xc / s) * sw[:, None]
    yw = y * sw
    return mu, s, Zw, yw


def _unscale(bz, mu, s, const_mask):
    """Coefficients of the original columns from those of the centred/scaled ones."""
    b = bz / s
    if np.any(const_mask):
        b = b.copy()
        b[np.argmax(const_mask)] -= float(np.sum(np.where(const_mask, 0.0, b * mu)))
    return b


def _solve_lstsq(Zw, yw, ridge, const_mask):
    import jax.numpy as jnp

    n, p = Zw.shape
    if ridge > 0:
        pen = np.sqrt(n * ridge) * np.diag((~const_mask).astype(Zw.dtype))
        pen = pen[~const_mask]
        Zw = np.concatenate([Zw, pen])
        yw = np.concatenate([yw, np.zeros(pen.shape[0], Zw.dtype)])
    b, *_ = jnp.linalg.lstsq(jnp.asarray(Zw), jnp.asarray(yw), rcond=None)
    return np.asarray(b)


def _optax_solver(dtype, gram, adam_steps, adam_lr, max_iter, gtol):
    """A jitted optax Adam -> L-BFGS minimiser of J (compiled once per padded size)."""
    import jax
    import jax.numpy as jnp
    import optax

    def make_loss(data, ridge, pen_mask):
        if gram:
            G, c, yy = data

            def loss(b):
                return (
                    0.5 * (b @ G @ b)
                    - c @ b
                    + 0.5 * yy
                    + 0.5 * ridge * jnp.sum((pen_mask * b) ** 2)
                )
        else:
            Zw, yw = data

            def loss(b):
                r = Zw @ b - yw
                return 0.5 * jnp.mean(r * r) + 0.5 * ridge * jnp.sum((pen_mask * b) ** 2)

        return loss

    @jax.jit
    def solve(data, ridge, pen_mask):
        loss = make_loss(data, ridge, pen_mask)
        p = pen_mask.shape[0]
        b0 = jnp.zeros((p,), dtype)
        g0 = jnp.linalg.norm(jax.grad(loss)(b0))
        adam = optax.adam(adam_lr)

        def adam_step(_, carry):
            b, st = carry
            g = jax.grad(loss)(b)
            upd, st = adam.update(g, st, b)
            return optax.apply_updates(b, upd), st

        b, _ = jax.lax.fori_loop(0, adam_steps, adam_step, (b0, adam.init(b0)))

        opt = optax.lbfgs()
        vg = optax.value_and_grad_from_state(loss)
        tol = gtol * jnp.maximum(g0, jnp.finfo(dtype).tiny)
        eps = jnp.finfo(dtype).eps

        def step(carry):
            b, st, it, _, _ = carry
            v, g = vg(b, state=st)
            upd, st = opt.update(g, st, b, value=v, grad=g, value_fn=loss)
            bn = optax.apply_updates(b, upd)
            moved = jnp.linalg.norm(bn - b) > 4 * eps * jnp.linalg.norm(b)
            return bn, st, it + 1, jnp.linalg.norm(g), moved

        def cond(carry):
            b, st, it, gn, moved = carry
            return (it == 0) | ((it < max_iter) & (gn >= tol) & moved)

        init = (b, opt.init(b), jnp.asarray(0), jnp.asarray(jnp.inf, dtype), jnp.asarray(True))
        b, st, it, _, _ = jax.lax.while_loop(cond, step, init)
        gfin = jnp.linalg.norm(jax.grad(loss)(b))
        return b, it, gfin, g0

    return solve


_SOLVER_CACHE: dict = {}
_PAD = 16  # coefficient vectors are padded to a multiple of this: one compilation for eq. 30


def _solve_optax(Zw, yw, ridge, const_mask, *, gram, adam_steps, adam_lr, max_iter, gtol):
    import jax.numpy as jnp

    n, p = Zw.shape
    dtype = Zw.dtype
    key = (np.dtype(dtype).name, gram, adam_steps, adam_lr, max_iter, gtol)
    if key not in _SOLVER_CACHE:
        _SOLVER_CACHE[key] = _optax_solver(dtype, gram, adam_steps, adam_lr, max_iter, gtol)
    solve = _SOLVER_CACHE[key]
    P = _PAD * math.ceil(p / _PAD)
    # zero columns: their gradient is identically zero, so the padded coefficients stay 0
    Zp = np.concatenate([Zw, np.zeros((n, P - p), dtype)], axis=1)
    if gram:
        data = (
            jnp.asarray(Zp.T @ Zp / n),
            jnp.asarray(Zp.T @ yw / n),
            jnp.asarray(yw @ yw / n),
        )
    else:
        data = (jnp.asarray(Zp), jnp.asarray(yw))
    pen = np.zeros(P, dtype)
    pen[:p] = (~const_mask).astype(dtype)
    b, it, gfin, g0 = solve(data, jnp.asarray(ridge, dtype), jnp.asarray(pen))
    gtol_conv = max(gtol, 1e3 * float(np.finfo(dtype).eps))
    return np.asarray(b)[:p], {
        "iterations": int(it),
        "grad_norm": float(gfin),
        "grad_norm_initial": float(g0),
        "converged": bool(float(gfin) <= gtol_conv * max(float(g0), np.finfo(dtype).tiny)),
    }


def valid_mask(data) -> np.ndarray:
    """Samples usable for fitting: no invalidating regime flag (``jaxhsv.is_valid``)."""
    arrays = data.arrays if hasattr(data, "arrays") else data
    if "regime" not in arrays:
        return np.ones(len(next(iter(arrays.values()))), dtype=bool)
    return (np.asarray(arrays["regime"]) & int(INVALID)) == 0


def fit(
    data,
    terms=None,
    *,
    method: str = "optax",
    weights=None,
    ridge: float = 0.0,
    holdout: float = 0.0,
    seed: int = 0,
    forces=None,
    cross_check: bool = True,
    gram: bool = False,
    adam_steps: int = 20,
    adam_lr: float = 0.05,
    max_iter: int = 2000,
    gtol: float = 1e-12,
    throw: bool = False,
    provenance: dict | None = None,
    anchors=None,
    anchor_weight: float = 1e4,
) -> CoefficientSet:
    """Fit linear-in-coefficients curve fits to a database (paper eq. 30).

    Args:
        data: ``jaxhsv.data.Database`` (or mapping field -> 1-D array) with the variables used
            by ``terms`` and the targets (``C_L`` ... ``C_N3``).
        terms: ``{force: [term, ...]}``; default the paper's eq. 30 sets (``PAPER_TERMS``). A
            list of terms fits that list to every force.
        method: ``"optax"`` (Adam then L-BFGS) or ``"lstsq"`` (exact).
        weights: optional per-sample weights (>= 0, 1-D, n_samples).
        ridge: ridge penalty >= 0 on the scaled coefficients (not on the constant).
        holdout: fraction in [0, 1) of the valid samples held out for test statistics (a
            reproducible random split from ``seed``).
        seed: seed of the hold-out split.
        forces: subset of forces to fit (default: every force of ``terms`` present in data).
        cross_check: with ``method="optax"`` also solve exactly and store the relative
            difference ``lstsq_rel_diff`` = max|c_optax - c_lstsq| / max|c_lstsq| in the stats.
        gram, adam_steps, adam_lr, max_iter, gtol: optax settings (see module docstring).
        throw: raise ``FitError`` if an optax fit does not reach ``gtol``.
        provenance: extra provenance merged into the set's (the database header's is added).
        anchors: optional mapping field -> 1-D array of k points (the variables of ``terms``
            and the targets), e.g. from ``trim_anchors``: the trim-consistency term of the
            module docstring. Default None (no anchors; the objective is J).
        anchor_weight: weight of the anchor term relative to the data term (> 0; default 1e4).

    Returns:
        ``CoefficientSet`` with ``stats[force]`` = ``{"train": {...}, "test": {...},
        "n_excluded": k, "optax": {...}}`` and ranges = the training data's min/max of every
        variable used (plus ``h``).

    Raises:
        ValueError: bad arguments or missing fields.
    """
    import jax.numpy as jnp  # noqa: F401  (ensures jax is importable before work starts)

    if method not in ("optax", "lstsq"):
        raise ValueError(f"method={method!r} must be 'optax' or 'lstsq'")
    if not (isinstance(ridge, (int, float)) and ridge >= 0 and math.isfinite(ridge)):
        raise ValueError(f"ridge={ridge} must be a finite number >= 0")
    if not (0.0 <= holdout < 1.0):
        raise ValueError(f"holdout={holdout} is outside the valid range [0, 1)")
    arrays = data.arrays if hasattr(data, "arrays") else dict(data)
    n = len(next(iter(arrays.values())))
    if terms is None:
        terms = {k: list(v) for k, v in PAPER_TERMS.items()}
    elif isinstance(terms, (list, tuple)):
        terms = {f: list(terms) for f in (forces or FORCES)}
    if forces is None:
        forces = [f for f in terms if f in arrays]
    if not forces:
        raise ValueError(f"no target among {list(terms)} is in the data ({sorted(arrays)})")
    for f in forces:
        if f not in arrays:
            raise ValueError(f"target {f!r} is not in the data")
        if f not in terms:
            raise ValueError(f"no terms given for {f!r}")
    if weights is not None:
        weights = np.asarray(weights, dtype=np.float64)
        if weights.shape != (n,):
            raise ValueError(f"weights must have shape ({n},); got {weights.shape}")
        if not np.all(np.isfinite(weights)) or np.any(weights < 0):
            raise ValueError("weights must be finite and >= 0")

    if anchors is not None:
        anchors = {k: np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in anchors.items()}
        k_anchor = {len(v) for v in anchors.values()}
        if len(k_anchor) != 1:
            raise ValueError(f"anchors: every field needs the same length; got {k_anchor}")
        if not (anchor_weight > 0 and math.isfinite(anchor_weight)):
            raise ValueError(f"anchor_weight={anchor_weight} must be a finite number > 0")

    import jax

    fdtype = np.float64 if jax.config.jax_enable_x64 else np.float32
    base_ok = valid_mask(arrays)
    if weights is not None:
        base_ok &= weights > 0
    rng = np.random.default_rng([int(seed), 0x464954])
    is_test = rng.random(n) < holdout

    coeffs, stats = {}, {}
    used_vars = set()
    train_all = np.zeros(n, dtype=bool)
    for f in forces:
        ts = list(terms[f])
        X = np.asarray(design_matrix(arrays, ts), dtype=np.float64)
        y = np.asarray(arrays[f], dtype=np.float64)
        ok = base_ok & np.isfinite(y) & np.all(np.isfinite(X), axis=1)
        n_excl = int(n - ok.sum())
        tr, te = ok & ~is_test, ok & is_test
        p = len(ts)
        if tr.sum() < p:
            raise ValueError(
                f"{f}: only {int(tr.sum())} valid training samples for {p} terms "
                f"({n_excl} of {n} excluded as invalid)"
            )
        w = np.ones(n) if weights is None else weights
        const = np.array([t.replace(" ", "") == "1" for t in ts])
        Xt, yt, wt = X[tr].astype(fdtype), y[tr].astype(fdtype), w[tr].astype(fdtype)
        mu, s, Zw, yw = _scaled_system(Xt, yt, wt, const)
        st = {"n_excluded": n_excl, "method": method, "ridge": ridge}
        ridge_f = ridge
        if anchors is not None:
            if f not in anchors:
                raise ValueError(f"anchors: target {f!r} is missing")
            Xa = np.asarray(design_matrix(anchors, ts), dtype=np.float64)
            ya = anchors[f]
            if not (np.all(np.isfinite(Xa)) and np.all(np.isfinite(ya))):
                raise ValueError(f"anchors: non-finite terms or target for {f}")
            na, ka = Zw.shape[0], Xa.shape[0]
            # rows scaled so that the mean over all rows is J_a * n / (n + k), ridge likewise
            fac = math.sqrt(na * anchor_weight / ka)
            Zw = np.concatenate([Zw, (fac * (Xa - mu) / s).astype(fdtype)])
            yw = np.concatenate([yw, (fac * ya).astype(fdtype)])
            ridge_f = ridge * na / (na + ka)
        b_exact = None
        if method == "lstsq" or cross_check:
            b_exact = _unscale(_solve_lstsq(Zw, yw, ridge_f, const), mu, s, const)
        if method == "optax":
            b, info = _solve_optax(
                Zw,
                yw,
                ridge_f,
                const,
                gram=gram,
                adam_steps=adam_steps,
                adam_lr=adam_lr,
                max_iter=max_iter,
                gtol=gtol,
            )
            b = _unscale(b, mu, s, const)
            st["optax"] = info
            if b_exact is not None:
                st["lstsq_rel_diff"] = float(
                    np.max(np.abs(b - b_exact)) / max(np.max(np.abs(b_exact)), np.finfo(float).tiny)
                )
            if throw and not info["converged"]:
                raise FitError(
                    f"{f}: optax L-BFGS stopped after {info['iterations']} iterations with "
                    f"gradient norm {info['grad_norm']:.3g} (initial {info['grad_norm_initial']:.3g}); "
                    "increase max_iter or use method='lstsq'"
                )
        else:
            b = b_exact
        b = np.asarray(b, dtype=np.float64)
        yhat = X @ b
        st["train"] = goodness_of_fit(y[tr], yhat[tr], p, w[tr])
        st["test"] = goodness_of_fit(y[te], yhat[te], p, w[te])
        if anchors is not None:
            st["anchor"] = {
                "weight": float(anchor_weight),
                "target": anchors[f].tolist(),
                "residual": (anchors[f] - Xa @ b).tolist(),
            }
        coeffs[f] = dict(zip(ts, b.tolist()))
        stats[f] = st
        used_vars |= set(term_variables(ts))
        train_all |= tr

    ranges = {}
    for v in sorted(used_vars | ({"h"} & set(arrays))):
        a = np.asarray(arrays[v])[train_all]
        ranges[v] = (float(np.min(a)), float(np.max(a)))
    prov = {
        "source": "jaxhsv.fitting.fit",
        "method": method,
        "ridge": ridge,
        "holdout": holdout,
        "seed": int(seed),
        "weighted": weights is not None,
        "n_samples": int(n),
    }
    if anchors is not None:
        prov["anchors"] = {
            "weight": float(anchor_weight),
            "points": {k: v.tolist() for k, v in anchors.items()},
        }
    header = getattr(data, "header", None)
    if header:
        dprov = header.get("provenance", {})
        prov["database"] = {
            k: dprov.get(k)
            for k in (
                "package_version",
                "jax_version",
                "model_class",
                "vehicle_class",
                "design",
                "seed",
                "n_samples",
                "dtype",
                "reference",
            )
        }
        prov["database"]["created"] = header.get("created")
        prov["database"]["sha256"] = {
            k: m.get("sha256") for k, m in header.get("fields", {}).items()
        }
        if "model_constants" in dprov:
            prov["model_constants"] = dprov["model_constants"]
    prov.update(provenance or {})
    return CoefficientSet.from_dict(coeffs, ranges=ranges, stats=stats, provenance=prov)
