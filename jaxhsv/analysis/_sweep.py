"""Uncertainty sweeps: trim, linear model and modes of a batch of vehicles in one program.

``vehicle_sweep(vehicles, mach=..., altitude=...)`` takes a `Vehicle` pytree whose leaves carry a
leading batch axis (`stack_vehicles`, `sample_vehicles`) and runs, per fixed-size chunk of it,
one compiled program: the physics model of every vehicle (its beam modes and surfaces), the
trim (``_trim_core``'s Levenberg-Marquardt loop, vmapped), the linear model A from the trim's
own last evaluation (``TrimResult.A``: no second linearisation, so the program holds one copy of
the model), the eigenvalues with left and right eigenvectors and the mode classification
(`classify_modes_jax`), all inside jit and vmap. The last chunk is padded, so every chunk runs
the same compiled program; it is stored on disk like the envelope's (``compiled(..., store_name=...)``),
so a warm CLI call does not trace it again. Large sweeps (more than `OPTIMIZE_ABOVE` vehicles)
compile it with the library's batched-program options; smaller ones with the point programs'
LLVM O0, whose much shorter compile outweighs its slower run there (``optimize``).

Batched LAPACK and the jaxlib 0.10.2 thread-pool deadlock (docs/performance.md,
scripts/repro_lapack_deadlock.py): a batched LAPACK kernel can block its worker of the intra-op
pool until chunks it scheduled on the same pool finish, so independent batched LAPACK calls
running at once can take every worker and hang. This program therefore makes exactly one
batched LAPACK call: the model of each vehicle is built one vehicle at a time (``lax.map``; the
beam's modes need a solve, a Cholesky, triangular solves and an ``eigh``, unbatched there), the
trim loop has no LAPACK call, and A's eigen-decomposition is one unbatched ``geev`` per vehicle
(``lax.map``, small beside the trim). The one batched call left is the SVD of the trim's condition
number (``TrimResult.cond``), alone, so it cannot wait on a pool that other batched calls hold.
(An ``optimization_barrier`` does not order two calls: XLA:CPU removes the barrier before it
schedules the program.) ``lapack_calls_ordered`` checks a compiled program for this (tested).

The classification (`classify_modes_jax`) follows ``classify_modes``: participation factors
p_kj = |v_kj w_kj| / sum_k |v_kj w_kj| from the right and left eigenvectors, summed over the
state groups (short period alpha, Q; phugoid V, theta; altitude h; flex i eta_i, eta_i_dot)
with capacities 2, 2, 1, 2, ... . The assignment maximising the total grouped participation
with complex-conjugate pairs kept in one group is solved *exactly*, by dynamic programming over
the groups' remaining capacities (3^5 x 2 = 486 states for the 11-state model: a few thousand
operations per vehicle). ``classify_modes`` solves the assignment without the pair constraint
(``scipy.optimize.linear_sum_assignment``) and then swaps partners together; the two agree
whenever the unconstrained optimum keeps the pairs together (the usual case: a pair's two
participation columns are equal), which the tests check at the nominal trim and over perturbed
vehicles.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import typing

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._compile.jit import compiled
from .._contracts.validate import check_range
from ..dynamics._eom import state_names
from ..runtime._io import atomic_path, atomic_write_text
from ._linear import _groups
from ._trim import (
    TrimBounds,
    TrimCode,
    TrimResult,
    _make_solver,
    _trim_core,
    default_tol,
)


#: Vehicles per compiled chunk by default (ours: the vmapped trim keeps its vector width, a
#: resumed run loses little, and the padding of a small sweep costs a fraction of a second).
CHUNK_SIZE = 64

FORMAT = "jaxhsv-sweep-partial"
FORMAT_VERSION = 1


# --- mode classification in JAX ----------------------------------------------------------------


def mode_names(n_modes: int) -> tuple[str, ...]:
    """('short_period', 'phugoid', 'altitude', 'flex1', ...): the groups of ``classify_modes``."""
    return tuple(_groups(list(state_names(n_modes)))[0])


@functools.cache
def _tables(n_modes: int):
    """Static tables of the assignment: group-state incidence S (n_g, n_x), capacities, and the
    dynamic programme's capacity states with their predecessors (``src[k][t, g]``: the state
    with k more places in group g than state t, or -1)."""
    names = list(state_names(n_modes))
    groups, size = _groups(names)
    order = list(groups)
    S = np.zeros((len(order), len(names)))
    for g, k in enumerate(order):
        for s in groups[k]:
            S[g, names.index(s)] = 1.0
    caps = tuple(size[k] for k in order)
    states = list(itertools.product(*[range(c + 1) for c in caps]))
    index = {s: i for i, s in enumerate(states)}
    src = np.full((3, len(states), len(caps)), -1, np.int32)
    for t, s in enumerate(states):
        for g in range(len(caps)):
            for k in (1, 2):
                c = list(s)
                c[g] += k
                if c[g] <= caps[g]:
                    src[k, t, g] = index[tuple(c)]
    offsets = np.concatenate([[0], np.cumsum(caps)[:-1]]).astype(int)
    return S, caps, src, index[caps], index[(0,) * len(caps)], offsets


def sort_roots_jax(z):
    """``jaxhsv.analysis._linear.sort_roots`` in JAX: real part descending (equal within 1e-9
    of the largest magnitude), then imaginary part ascending. ``z``: (n,) complex."""
    tol = 1e-9 * jnp.maximum(jnp.max(jnp.abs(z)), 1e-300)
    key = jnp.round(z.real / tol)
    return jnp.lexsort((z.imag, -key))


class ModalSummary(eqx.Module):
    """Poles and named modes of one linear model (leading batch axes when vmapped).

    Attributes:
        poles: eigenvalues of A [1/s], complex (n_x,), sorted as ``poles``.
        pole_mode: index into ``names`` of the mode each entry of ``poles`` belongs to.
        eigenvalues: complex (n_groups, 2) [1/s]: each mode's eigenvalues (sorted as
            ``sort_roots``), NaN-padded for the one-root altitude mode.
        frequency: (n_groups,) [rad/s] and damping (n_groups,) [-], as ``Mode``: a complex pair
            |lambda| and -Re/|lambda|; two reals sqrt(|l1 l2|) and -(l1 + l2)/(2 sqrt(l1 l2))
            (NaN if l1 l2 <= 0); one real |lambda| and NaN.
        names: mode names (static).
    """

    poles: jax.Array
    pole_mode: jax.Array
    eigenvalues: jax.Array
    frequency: jax.Array
    damping: jax.Array
    names: tuple = eqx.field(static=True, default=())

    @property
    def short_period_unstable(self):
        """Largest real part of the short-period eigenvalues [1/s] (> 0: the unstable root)."""
        return jnp.max(self.eigenvalues[..., 0, :].real, axis=-1)

    @property
    def phugoid_real(self):
        """Largest real part of the phugoid eigenvalues [1/s] (> 0: unstable)."""
        return jnp.max(self.eigenvalues[..., 1, :].real, axis=-1)

    @property
    def altitude_root(self):
        """The altitude mode's (real) eigenvalue [1/s]."""
        return self.eigenvalues[..., 2, 0].real


def _mode_numbers(ev, k):
    """Frequency and damping of one mode with ``k`` (1 or 2) eigenvalues ``ev`` sorted by
    ``sort_roots``, by the definitions of ``Mode`` (``_linear._mode``)."""
    nan = jnp.asarray(jnp.nan, ev.real.dtype)
    if k == 1:
        return jnp.abs(ev[0]), nan
    cplx = jnp.abs(ev.imag) > 1e-9 * jnp.maximum(1.0, jnp.abs(ev))
    e = jnp.where(cplx[0], ev[0], ev[1])
    mag = jnp.abs(e)
    f_c = mag
    d_c = -e.real / jnp.where(mag > 0, mag, 1.0)
    prod = ev[0].real * ev[1].real
    f_r = jnp.sqrt(jnp.abs(prod))
    d_r = jnp.where(prod > 0, -(ev[0].real + ev[1].real) / (2.0 * jnp.where(f_r > 0, f_r, 1.0)),
                    nan)
    any_c = jnp.any(cplx)
    return jnp.where(any_c, f_c, f_r), jnp.where(any_c, d_c, d_r)


def _check_square(A):
    n = A.shape[-1]
    n_modes = (n - 5) // 2
    if A.shape[-2:] != (n, n) or n != 5 + 2 * n_modes or n_modes < 0:
        raise ValueError(f"A must have shape (5 + 2 n_modes, 5 + 2 n_modes); got {A.shape}")
    return n, n_modes


def _eig(A):
    """Eigenvalues and left/right eigenvectors of one matrix (LAPACK geev)."""
    return tuple(jax.lax.linalg.eig(A, compute_left_eigenvectors=True,
                                    compute_right_eigenvectors=True))


def classify_modes_jax(A) -> ModalSummary:
    """``classify_modes`` for one state matrix, in JAX (jit-, vmap-compatible; module docstring).

    Args:
        A: (n_x, n_x) state matrix of a model with ``(n_x - 5) / 2`` elastic modes, states in
            the order of ``jaxhsv.dynamics.state_names``.

    Returns:
        ``ModalSummary``: sorted poles, each pole's mode, and every mode's eigenvalues,
        frequency and damping.
    """
    A = jnp.asarray(A)
    _check_square(A)
    return _classify_eig(*_eig(A))


def _classify_eig(lam, vl, vr) -> ModalSummary:
    """The classification of `classify_modes_jax` from the eigen-decomposition of A."""
    n = lam.shape[-1]
    n_modes = (n - 5) // 2
    S, caps, src, full, empty, offsets = _tables(n_modes)
    n_g = len(caps)
    rdt = lam.real.dtype
    P = jnp.abs(vr) * jnp.abs(vl)
    P = P / jnp.maximum(jnp.sum(P, axis=0, keepdims=True), jnp.finfo(rdt).tiny)
    G = jnp.asarray(S, rdt) @ P  # (n_g, n): grouped participation of each eigenvalue
    # Items of the assignment: a real root takes one place, the member of a conjugate pair
    # with positive imaginary part takes two (the pair), its partner none (it follows).
    tol = 1e-8 * jnp.maximum(1.0, jnp.max(jnp.abs(lam)))
    real = jnp.abs(lam.imag) <= tol
    size = jnp.where(real, 1, jnp.where(lam.imag > 0, 2, 0))
    dist = jnp.abs(lam[None, :] - jnp.conj(lam)[:, None]) + jnp.where(jnp.eye(n, dtype=bool),
                                                                        jnp.inf, 0.0)
    partner = jnp.argmin(dist, axis=1)
    neg = jnp.asarray(-jnp.inf, rdt)
    src1, src2 = (jnp.asarray(src[k]) for k in (1, 2))
    best = jnp.full((src.shape[1],), neg).at[full].set(0.0)
    choice = []
    for j in range(n):
        one = size[j] == 1
        val = jnp.where(one, G[:, j], G[:, j] + G[:, partner[j]])
        pred = jnp.where(one, src1, src2)  # predecessors for this item's size
        cand = jnp.where(pred >= 0, best[jnp.maximum(pred, 0)] + val[None, :], neg)
        choice.append(jnp.argmax(cand, axis=1))
        best = jnp.where(size[j] == 0, best, jnp.max(cand, axis=1))
    t = jnp.asarray(empty)
    group = [None] * n
    for j in reversed(range(n)):
        g = choice[j][t]
        group[j] = g
        t = jnp.where(size[j] == 1, src1[t, g], jnp.where(size[j] == 2, src2[t, g], t))
    group = jnp.stack(group)
    group = jnp.where(size == 0, group[partner], group).astype(jnp.int32)
    by_group = jnp.argsort(group * n + jnp.arange(n))  # group-major; capacities are exact
    ev = lam[by_group]
    eigs, freq, damp = [], [], []
    cnan = jnp.asarray(jnp.nan + 0j, lam.dtype)
    for g in range(n_g):
        k = caps[g]
        e = ev[offsets[g]: offsets[g] + k]
        e = e[sort_roots_jax(e)]
        f, d = _mode_numbers(e, k)
        eigs.append(jnp.concatenate([e, jnp.full((2 - k,), cnan)]) if k < 2 else e)
        freq.append(f)
        damp.append(d)
    order = sort_roots_jax(lam)
    return ModalSummary(poles=lam[order], pole_mode=group[order], eigenvalues=jnp.stack(eigs),
                        frequency=jnp.stack(freq), damping=jnp.stack(damp),
                        names=mode_names(n_modes))


# --- batches of vehicles -----------------------------------------------------------------------


def _is_vehicle(v):
    from ..vehicle import Vehicle

    return isinstance(v, Vehicle)


def stack_vehicles(vehicles) -> typing.Any:
    """One `Vehicle` pytree with a leading batch axis from a list of vehicles.

    Args:
        vehicles: non-empty sequence of concrete `Vehicle` with the same structure (options,
            beam basis size, array shapes).

    Returns:
        A `Vehicle` whose array leaves have shape (len(vehicles), ...).

    Raises:
        ValueError: an empty list, an entry that is not a valid `Vehicle`, or entries whose
            structure or shapes differ (named by index).
    """
    from ..vehicle import canonical, validate

    vehicles = list(vehicles)
    if not vehicles:
        raise ValueError("vehicles must be a non-empty list of jaxhsv.vehicle.Vehicle")
    for i, v in enumerate(vehicles):
        if not _is_vehicle(v):
            raise ValueError(f"vehicles[{i}] is a {type(v).__name__}, not a jaxhsv.vehicle.Vehicle")
        if np.ndim(v.m) != 0:
            raise ValueError(f"vehicles[{i}] already has a batch axis (m has shape "
                             f"{np.shape(v.m)}); give unbatched vehicles")
    vs = [validate(canonical(v)) for v in vehicles]
    flat0, tree0 = jax.tree_util.tree_flatten(vs[0])
    flats = []
    for i, v in enumerate(vs):
        flat, tree = jax.tree_util.tree_flatten(v)
        if tree != tree0:
            raise ValueError(f"vehicles[{i}] differs in structure from vehicles[0] (options, "
                             "beam basis or point masses); a batch needs one structure")
        for a, b in zip(flat0, flat):
            if eqx.is_array(a) != eqx.is_array(b) or np.shape(a) != np.shape(b):
                raise ValueError(f"vehicles[{i}] has a leaf of shape {np.shape(b)} where "
                                 f"vehicles[0] has {np.shape(a)}; a batch needs equal shapes")
            if not eqx.is_array(a) and a != b:
                raise ValueError(f"vehicles[{i}] has the static value {b!r} where vehicles[0] "
                                 f"has {a!r}")
        flats.append(flat)
    leaves = [jnp.asarray(np.stack([np.asarray(f[j]) for f in flats]))
              if eqx.is_array(flat0[j]) else flat0[j] for j in range(len(flat0))]
    return jax.tree_util.tree_unflatten(tree0, leaves)


def batch_size(vehicles) -> int:
    """The leading batch size of a batched `Vehicle` (ValueError if it has none)."""
    if not _is_vehicle(vehicles):
        raise ValueError(f"vehicles must be a batched jaxhsv.vehicle.Vehicle (stack_vehicles, "
                         f"sample_vehicles); got {type(vehicles).__name__}")
    arrs = [x for x in jax.tree_util.tree_leaves(vehicles) if eqx.is_array(x)]
    sizes = {np.shape(x)[0] if np.ndim(x) else None for x in arrs}
    if None in sizes:
        raise ValueError("vehicles has no leading batch axis (a leaf is a scalar); build the "
                         "batch with stack_vehicles([...]) or sample_vehicles(...)")
    if len(sizes) != 1:
        raise ValueError(f"vehicles' leaves have different leading sizes {sorted(sizes)}; "
                         "build the batch with stack_vehicles or sample_vehicles")
    n = sizes.pop()
    if n < 1:
        raise ValueError("vehicles is an empty batch (leading size 0)")
    return int(n)


def vehicle_at(vehicles, i: int):
    """Sample ``i`` of a batched `Vehicle`, as an ordinary (validated) vehicle."""
    from ..vehicle import validate

    n = batch_size(vehicles)
    if not 0 <= int(i) < n:
        raise ValueError(f"sample index {i} is outside [0, {n - 1}]")
    v = jax.tree_util.tree_map(lambda a: a[int(i)] if eqx.is_array(a) else a, vehicles)
    return validate(v)


class VehicleSamples(typing.NamedTuple):
    """Sampled vehicles (from `sample_vehicles`).

    Attributes:
        vehicles: batched `Vehicle`, leading axis n.
        names: the varied parameters (resolved names of the parameter table), k.
        values: (n, k) the sampled values, in the units of the parameter table (vehicle files).
        nominal: (k,) the base vehicle's values.
        percent: (k,) the half-widths [%].
    """

    vehicles: typing.Any
    names: tuple
    values: np.ndarray
    nominal: np.ndarray
    percent: np.ndarray


def resolve_vary(vary) -> dict:
    """Check ``{name: pct}`` for `sample_vehicles`: names of scalar parameters of the table
    (aliases resolved), each once, pct finite and > 0. Returns ``{name: float(pct)}``."""
    from ..vehicle._params import TABLE, resolve_name

    if not isinstance(vary, dict):
        raise ValueError(f"vary must be a dict NAME -> percent; got {type(vary).__name__}")
    out = {}
    for key, pct in vary.items():
        name = resolve_name(key)
        if name in out:
            raise ValueError(f"vary: parameter {name!r} is given twice")
        p = TABLE[name]
        if p.kind != "scalar":
            raise ValueError(f"vary: {name!r} is not a scalar parameter ({p.kind}: "
                             f"{p.description}); only scalar parameters can be varied")
        try:
            f = float(pct)
        except (TypeError, ValueError):
            raise ValueError(f"vary: {name}={pct!r}: the percentage must be a number") from None
        if not math.isfinite(f) or f <= 0:
            raise ValueError(f"vary: {name}={pct!r}: the percentage must be finite and > 0")
        out[name] = f
    return out


def sample_vehicles(base, vary: dict, n: int, seed: int = 0) -> VehicleSamples:
    """``n`` vehicles with each named parameter uniform within +-pct % of ``base``'s value.

    Sample i, parameter j: ``nominal_j * (1 + pct_j / 100 * u_ij)``, u_ij uniform in [-1, 1)
    from ``numpy.random.default_rng(seed)`` (row by row, so the first samples do not depend on
    ``n``). Every sample is built with ``jaxhsv.vehicle.apply_overrides`` (checked: ranges,
    outline closure, CG inside the outline), so sample i is re-made exactly by
    ``apply_overrides(base, dict(zip(names, values[i])))`` (or the CLI's ``--set``).

    Args:
        base: the nominal `Vehicle` (unbatched).
        vary: ``{"x_cg": 2.0, "m": 5.0, "beam.ei": 10.0}``: scalar parameters of the table
            (``jaxhsv.vehicle.PARAMETERS``; aliases allowed) -> half-width in percent (> 0).
            Empty: n copies of ``base``.
        n: number of samples (>= 1).
        seed: NumPy random seed.

    Returns:
        `VehicleSamples` (batched vehicles, names, values (n, k), nominal, percent).

    Raises:
        ValueError: bad names/percentages, n < 1, a parameter whose nominal value is 0, or a
            sample that is not a valid vehicle (its index and the reason; narrow the range).
    """
    from ..vehicle import apply_overrides
    from ..vehicle._vehicle import _get_path

    if not _is_vehicle(base) or np.ndim(base.m) != 0:
        raise ValueError("base must be one (unbatched) jaxhsv.vehicle.Vehicle")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n={n!r} must be an integer >= 1")
    vary = resolve_vary(vary)
    names = tuple(vary)
    pct = np.array([vary[k] for k in names], float)
    nominal = np.array([float(np.asarray(_get_path(base, k))) for k in names], float)
    for k, v in zip(names, nominal):
        if v == 0.0:
            raise ValueError(f"vary: {k} is 0 on the base vehicle, so a percentage of it is 0; "
                             "vary another parameter or set a non-zero value first")
    rng = np.random.default_rng(int(seed))
    u = rng.uniform(-1.0, 1.0, size=(int(n), len(names)))
    values = nominal[None, :] * (1.0 + pct[None, :] / 100.0 * u)
    out = []
    for i in range(int(n)):
        try:
            out.append(apply_overrides(base, dict(zip(names, values[i]))))
        except ValueError as exc:
            raise ValueError(f"sample {i} is not a valid vehicle ({exc}); narrow the "
                             "percentage of that parameter") from None
    return VehicleSamples(stack_vehicles(out), names, values, nominal, pct)


# --- the compiled program ----------------------------------------------------------------------


def _sweep_core_impl(vehicles, V, h, lo, hi, solver, max_steps, tol):
    """One chunk: models (one vehicle at a time), vmapped trim, ordered batched LAPACK calls,
    classification. Returns (TrimResult, ModalSummary), leading axis the chunk."""
    from ..models.fpm import PhysicsModel

    vd, vs = eqx.partition(vehicles, eqx.is_array)
    static = []

    def build(d):
        arrays, st = eqx.partition(PhysicsModel(eqx.combine(d, vs)), eqx.is_array)
        static.append(st)
        return arrays

    # The model's beam modes call LAPACK (solve, Cholesky, triangular solves, eigh); built one
    # vehicle at a time those calls are unbatched and cannot block the pool (module docstring).
    models = eqx.combine(jax.lax.map(build, vd), static[0])
    n_modes = models.n_modes
    nan = jnp.full((3 + n_modes,), jnp.nan, V.dtype)
    res = eqx.filter_vmap(
        lambda m: _trim_core(m, V, h, nan, lo, hi, solver, max_steps, tol))(models)
    A = res.A
    n_x = A.shape[-1]
    ok = (res.result == TrimCode.SUCCESS) & jnp.all(jnp.isfinite(A), axis=(-2, -1))
    dummy = jnp.diag(-jnp.arange(1.0, n_x + 1.0, dtype=A.dtype))  # distinct real roots
    A_safe = jnp.where(ok[:, None, None], A, dummy)
    # One matrix at a time (an unbatched geev each): the trim's SVD stays the only batched
    # LAPACK call of the program. The classification itself is vmapped.
    lam, vl, vr = jax.lax.map(_eig, A_safe)
    return res, jax.vmap(_classify_eig)(lam, vl, vr)


# Two compiled forms of the same program (jaxhsv._compile.xla): the library's batched-program options
# (XLA's optimisation level: slower to compile, faster to run on CPU) and the point programs'
# LLVM O0 (faster to compile); `vehicle_sweep` picks by the sweep's size (docs/analysis.md).
_sweep_core = compiled(_sweep_core_impl, kind="bulk", store_name="vehicle_sweep_core",
                       inline_under_trace=False)
_sweep_core_o0 = compiled(_sweep_core_impl, kind="point", store_name="vehicle_sweep_core_o0",
                          inline_under_trace=False)

#: Sweeps of more vehicles than this compile the optimised program by default (ours: about
#: where its faster run repays its longer compile, measured on CPU; docs/analysis.md).
OPTIMIZE_ABOVE = 4096


def lapack_calls_ordered(hlo_text: str) -> tuple[int, bool]:
    """(number of batched LAPACK custom calls, whether each pair of them is ordered by a data
    dependency) in the optimised HLO text of a compiled program (``compiled.as_text()``).

    Batched: an operand of rank >= 3. Only calls in the same computation are compared (a call
    inside a loop body runs while its loop runs, and this program keeps batched calls out of
    loops: a batched call inside a computation other than the entry counts as unordered).
    """
    import re

    comps, cur = {}, None
    for line in hlo_text.splitlines():
        s = line.strip()
        instr = re.match(r"^(?:ROOT\s+)?%([\w.\-]+)\s*=\s(.*)$", s)
        if instr is None:
            head = re.match(r"^(ENTRY\s+)?%([\w.\-]+)\s*\(", s)
            if head and s.endswith("{"):
                cur = ("ENTRY " if head.group(1) else "") + head.group(2)
                comps[cur] = []
            continue
        if cur is not None:
            comps[cur].append((instr.group(1), instr.group(2)))
    n_calls, ordered = 0, True
    for comp, lines in comps.items():
        deps, lapack = {}, []
        for name, rhs in lines:
            deps[name] = set(re.findall(r"%([\w.\-]+)", rhs))
            if 'custom_call_target="lapack_' in rhs:
                shapes = re.findall(r"\[([\d,]*)\]", rhs.split("custom-call(", 1)[0])
                ranks = [len([d for d in sh.split(",") if d]) for sh in shapes]
                if ranks and max(ranks) >= 3:
                    lapack.append(name)
        if not lapack:
            continue
        n_calls += len(lapack)
        if not comp.startswith("ENTRY") and len(lapack) > 0:
            ordered = False

        @functools.cache
        def reach(a, _deps=deps):
            out = set()
            stack = list(_deps.get(a, ()))
            while stack:
                x = stack.pop()
                if x not in out:
                    out.add(x)
                    stack.extend(_deps.get(x, ()))
            return frozenset(out)

        for a, b in itertools.combinations(lapack, 2):
            if a not in reach(b) and b not in reach(a):
                ordered = False
    return n_calls, ordered


# --- results -----------------------------------------------------------------------------------


_QUANTITIES = ("short_period_unstable", "phugoid_real", "altitude_root")


class SweepResult(eqx.Module):
    """Trims, poles and modes of a batch of vehicles (from `vehicle_sweep`); NumPy arrays with
    leading axis N (the samples). Every linear quantity is NaN where the trim did not converge
    (``converged`` False; ``failures()`` says why).

    Attributes:
        alpha, delta_e, phi: trim unknowns (N,) [rad, rad, -]; eta: (N, n_modes).
        result: ``TrimCode`` (N,); converged: (N,) bool; regime: model regime flags (N,).
        iterations, residual_norm: (N,) solver steps and max scaled residual.
        A, B: (N, n_x, n_x), (N, n_x, 2) linear model at the trim (``TrimResult.A``, ``.B``).
        poles: (N, n_x) complex [1/s], sorted as ``poles``; pole_mode: (N, n_x) index into
            ``mode_names`` of each pole's mode (-1 where unconverged).
        mode_eigenvalues: (N, n_groups, 2) complex, NaN-padded; mode_frequency [rad/s],
            mode_damping [-]: (N, n_groups), definitions of ``Mode``.
        short_period_unstable: (N,) largest real part of the short-period roots [1/s].
        phugoid_real: (N,) largest real part of the phugoid roots [1/s].
        altitude_root: (N,) the altitude mode's real root [1/s].
        flex_frequency, flex_damping: (N, n_modes) the elastic modes' frequency and damping.
        trim: the batched ``TrimResult`` (every field, unmasked).
        V, h: airspeed [ft/s] and altitude [ft] of the sweep.
        mode_names: ('short_period', 'phugoid', 'altitude', 'flex1', ...).
        chunks_computed, chunks_skipped: chunks run and chunks taken from a resumed run.
    """

    alpha: np.ndarray
    delta_e: np.ndarray
    phi: np.ndarray
    eta: np.ndarray
    result: np.ndarray
    converged: np.ndarray
    regime: np.ndarray
    iterations: np.ndarray
    residual_norm: np.ndarray
    A: np.ndarray
    B: np.ndarray
    poles: np.ndarray
    pole_mode: np.ndarray
    mode_eigenvalues: np.ndarray
    mode_frequency: np.ndarray
    mode_damping: np.ndarray
    short_period_unstable: np.ndarray
    phugoid_real: np.ndarray
    altitude_root: np.ndarray
    flex_frequency: np.ndarray
    flex_damping: np.ndarray
    trim: TrimResult
    V: float = eqx.field(static=True, default=float("nan"))
    h: float = eqx.field(static=True, default=float("nan"))
    mode_names: tuple = eqx.field(static=True, default=())
    chunks_computed: int = eqx.field(static=True, default=0)
    chunks_skipped: int = eqx.field(static=True, default=0)

    @property
    def n_samples(self) -> int:
        return int(self.converged.shape[0])

    @property
    def n_converged(self) -> int:
        return int(np.count_nonzero(self.converged))

    @property
    def failed(self) -> np.ndarray:
        """Indices of the samples whose trim did not converge."""
        return np.flatnonzero(~self.converged)

    def take(self, index) -> SweepResult:
        """The samples ``index`` (an index array, slice or mask) as a `SweepResult`."""
        return jax.tree_util.tree_map(lambda a: np.asarray(a)[index], self)

    def trim_at(self, i: int) -> TrimResult:
        """The unbatched ``TrimResult`` of sample ``i``."""
        return jax.tree_util.tree_map(lambda a: np.asarray(a)[int(i)], self.trim)

    def failures(self) -> list[dict]:
        """``[{index, result, code, reason}]`` for every sample whose trim did not converge."""
        out = []
        for i in self.failed:
            code = TrimCode(int(self.result[i]))
            out.append({"index": int(i), "result": int(code), "code": code.name,
                        "reason": self.trim_at(i).message()})
        return out

    def quantities(self) -> dict:
        """``{name: (N,) array}`` of the scalar classified quantities: short_period_unstable,
        phugoid_real, altitude_root, flex{i}_frequency, flex{i}_damping."""
        out = {k: np.asarray(getattr(self, k)) for k in _QUANTITIES}
        for i in range(self.flex_frequency.shape[1]):
            out[f"flex{i + 1}_frequency"] = self.flex_frequency[:, i]
            out[f"flex{i + 1}_damping"] = self.flex_damping[:, i]
        return out

    def summary(self) -> dict:
        """``{name: {mean, std, min, max, n}}`` over the converged samples with a finite value
        (None where there is none), and ``fraction_phugoid_unstable``: the fraction of the
        converged samples with ``phugoid_real > 0`` (None if none converged)."""
        out = {}
        for k, v in self.quantities().items():
            a = np.asarray(v, float)[self.converged]
            a = a[np.isfinite(a)]
            out[k] = ({"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()),
                       "max": float(a.max()), "n": int(a.size)} if a.size else
                      {"mean": None, "std": None, "min": None, "max": None, "n": 0})
        ph = self.phugoid_real[self.converged]
        frac = float(np.mean(ph > 0)) if ph.size else None
        return {"quantities": out, "fraction_phugoid_unstable": frac}

    def arrays(self) -> dict:
        """The per-sample arrays by name (the CLI's ``.npz`` entries)."""
        out = {k: np.asarray(getattr(self, k)) for k in (
            "converged", "alpha", "delta_e", "phi", "eta", "result", "regime", "iterations",
            "residual_norm", "poles", "pole_mode", "mode_eigenvalues", "mode_frequency",
            "mode_damping", "short_period_unstable", "phugoid_real", "altitude_root",
            "flex_frequency", "flex_damping", "A", "B")}
        out["mode_names"] = np.array(self.mode_names)
        return out


def _assemble(res: TrimResult, modal: ModalSummary, V, h, computed, skipped) -> SweepResult:
    ok = np.asarray(res.result) == int(TrimCode.SUCCESS)
    n_modes = int(res.n_modes)

    def mask(a, fill=np.nan):
        a = np.asarray(a)
        m = ok.reshape(ok.shape + (1,) * (a.ndim - 1))
        return np.where(m, a, fill)

    cnan = complex(np.nan, np.nan)
    eig = mask(modal.eigenvalues, cnan)
    sp = np.max(eig[:, 0, :].real, axis=-1)
    ph = np.max(eig[:, 1, :].real, axis=-1)
    alt = eig[:, 2, 0].real
    freq = mask(modal.frequency)
    damp = mask(modal.damping)
    return SweepResult(
        alpha=np.asarray(res.alpha), delta_e=np.asarray(res.delta_e), phi=np.asarray(res.phi),
        eta=np.asarray(res.eta), result=np.asarray(res.result), converged=ok,
        regime=np.asarray(res.regime), iterations=np.asarray(res.iterations),
        residual_norm=np.asarray(res.residual_norm), A=mask(res.A), B=mask(res.B),
        poles=mask(modal.poles, cnan), pole_mode=mask(modal.pole_mode, -1).astype(np.int8),
        mode_eigenvalues=eig, mode_frequency=freq, mode_damping=damp,
        short_period_unstable=sp, phugoid_real=ph, altitude_root=alt,
        flex_frequency=freq[:, 3:3 + n_modes], flex_damping=damp[:, 3:3 + n_modes],
        trim=res, V=float(V), h=float(h), mode_names=tuple(modal.names),
        chunks_computed=int(computed), chunks_skipped=int(skipped),
    )


# --- the driver --------------------------------------------------------------------------------


def _flight_condition(mach, velocity, altitude):
    from ..atmosphere import us76

    if (mach is None) == (velocity is None):
        raise ValueError("give exactly one of mach= or velocity= (ft/s)")
    check_range("altitude", altitude, -16404.0, 282152.0, unit="ft")
    h = float(altitude)
    a = float(np.asarray(us76(jnp.asarray(h, float)).a))
    if mach is not None:
        check_range("mach", mach, 1.0, None, lo_open=True)
        return float(mach) * a, h
    check_range("velocity", velocity, 0.0, None, lo_open=True, unit="ft/s")
    check_range("mach (velocity / speed of sound)", float(velocity) / a, 1.0, None, lo_open=True)
    return float(velocity), h


def _fingerprint(leaves, treedef, V, h, lo, hi, solver, max_steps, tol, chunk_size,
                 optimized) -> str:
    import jaxhsv

    hsh = hashlib.sha256()
    for part in (FORMAT, str(FORMAT_VERSION), jaxhsv.__version__, jax.__version__,
                 str(treedef), repr([float(V), float(h), list(map(float, lo)),
                                     list(map(float, hi)), solver, int(max_steps),
                                     float(tol), int(chunk_size), bool(optimized)])):
        hsh.update(part.encode())
        hsh.update(b"\0")
    for a in leaves:
        a = np.ascontiguousarray(a)
        hsh.update(f"{a.dtype.str}{a.shape}".encode())
        hsh.update(a.tobytes())
    return hsh.hexdigest()


def _chunk_path(pdir, i):
    return os.path.join(pdir, f"chunk_{i:06d}.npz")


_TRIM_FIELDS = tuple(f.name for f in dataclasses.fields(TrimResult) if f.name != "n_modes")
_MODAL_FIELDS = ("poles", "pole_mode", "eigenvalues", "frequency", "damping")


def _to_named(out) -> dict:
    res, modal = out
    d = {f"trim.{k}": np.asarray(getattr(res, k)) for k in _TRIM_FIELDS}
    d.update({f"modal.{k}": np.asarray(getattr(modal, k)) for k in _MODAL_FIELDS})
    return d


def _from_named(d: dict):
    n_modes = int(d["trim.eta"].shape[-1])
    res = TrimResult(**{k: d[f"trim.{k}"] for k in _TRIM_FIELDS}, n_modes=n_modes)
    modal = ModalSummary(**{k: d[f"modal.{k}"] for k in _MODAL_FIELDS},
                         names=mode_names(n_modes))
    return res, modal


def _save_chunk(path, named, fp, i):
    with atomic_path(path, ".npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, __fingerprint__=np.array(fp), __chunk__=np.array(i), **named)


def _load_chunk(path, fp, i, length):
    """The chunk's named outputs, or None if the file is missing, foreign, stale or damaged."""
    keys = [f"trim.{k}" for k in _TRIM_FIELDS] + [f"modal.{k}" for k in _MODAL_FIELDS]
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["__fingerprint__"]) != fp or int(z["__chunk__"]) != i:
                return None
            d = {k: z[k] for k in keys}
    except Exception:  # missing, truncated (BadZipFile, EOFError), a key missing, ...
        return None
    if any(a.shape[:1] != (length,) for a in d.values()):
        return None
    return d


def _check_manifest(old, new, where):
    args_old, args_new = old.get("arguments") or {}, new.get("arguments") or {}
    diff = [k for k in sorted(set(args_old) | set(args_new)) if args_old.get(k) != args_new.get(k)]
    if diff:
        k = diff[0]
        raise ValueError(f"refusing to resume from {where}: {k} differs from the interrupted run "
                         f"({args_old.get(k)!r} there, {args_new.get(k)!r} now); rerun without "
                         "--resume (resume=False) to start over")
    for key in ("n_samples", "chunk_size", "fingerprint"):
        if old.get(key) != new.get(key):
            what = {"fingerprint": "vehicles, flight condition or trim options"}.get(key, key)
            raise ValueError(f"refusing to resume from {where}: the {what} differ from the "
                             "interrupted run; rerun without --resume (resume=False) to start "
                             "over")


def vehicle_sweep(
    vehicles,
    *,
    mach=None,
    velocity=None,
    altitude,
    chunk_size: int = CHUNK_SIZE,
    bounds: TrimBounds | None = None,
    max_steps: int = 100,
    solver=None,
    tol: float | None = None,
    progress: bool | None = None,
    partial_dir=None,
    resume: bool = False,
    arguments: dict | None = None,
    callback=None,
    optimize: bool | None = None,
) -> SweepResult:
    """Trim, linear model, poles and modes of every vehicle of a batch (module docstring).

    Args:
        vehicles: a `Vehicle` whose array leaves have a leading batch axis N
            (`stack_vehicles`, `sample_vehicles`).
        mach: flight Mach number (> 1; the speed of sound of US76 at ``altitude``), or
        velocity: airspeed [ft/s] (give exactly one).
        altitude: geometric altitude [ft], -16,404 ... 282,152 ft.
        chunk_size: vehicles per compiled call (the last chunk is padded; every chunk runs the
            same program, so any N compiles once for a given chunk size).
        bounds, max_steps, solver, tol: as for ``trim`` (default tolerance sqrt(eps)).
        progress: a progress bar on stderr (default: when there is more than one chunk).
        partial_dir: a folder for finished chunks (``chunk_NNNNNN.npz`` and ``manifest.json``,
            written atomically); with ``resume`` valid chunks found there are not recomputed.
        resume: continue an interrupted run from ``partial_dir``; a run with other vehicles,
            condition, options, chunking or ``arguments`` is refused (ValueError).
        arguments: JSON-able record of how the batch was made (e.g. the CLI's arguments),
            compared key by key on resume for a clear message.
        callback: called as ``callback(chunk_index, n_chunks)`` after each computed chunk (and,
            with ``partial_dir``, once it is on disk); raising in it stops the run cleanly.
        optimize: compile the program with XLA's optimisation (the library's batched-program
            options: on CPU longer to compile, faster to run; docs/analysis.md) instead of LLVM
            O0 (the point programs' options). Default: only for more than `OPTIMIZE_ABOVE`
            vehicles. Same numbers to rounding either way.

    Returns:
        `SweepResult` (NumPy arrays, NaN where a trim failed; ``failures()`` lists them).

    Raises:
        ValueError: not a batched vehicle, bad condition or chunk size, or a refused resume.
    """
    from ..data.generate import _Progress

    n = batch_size(vehicles)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) \
            or chunk_size < 1:
        raise ValueError(f"chunk_size={chunk_size!r} must be an integer >= 1")
    chunk_size = int(chunk_size)
    V, h = _flight_condition(mach, velocity, altitude)
    bounds = TrimBounds() if bounds is None else bounds
    lo, hi = bounds.arrays()
    slv = _make_solver(solver)
    dt = jnp.result_type(float)
    tol = default_tol(dt) if tol is None else float(tol)
    max_steps = int(max_steps)
    flat, treedef = jax.tree_util.tree_flatten(vehicles)
    is_arr = [eqx.is_array(x) for x in flat]
    np_flat = [np.asarray(x) if a else x for x, a in zip(flat, is_arr)]
    bounds_ = [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]
    Vj, hj = jnp.asarray(V, dt), jnp.asarray(h, dt)
    optimized = n > OPTIMIZE_ABOVE if optimize is None else bool(optimize)
    core = _sweep_core if optimized else _sweep_core_o0

    def chunk(a, b):
        idx = np.minimum(np.arange(a, a + chunk_size), b - 1)  # pad with the last vehicle
        leaves = [x[idx] if ar else x for x, ar in zip(np_flat, is_arr)]
        out = core(jax.tree_util.tree_unflatten(treedef, leaves), Vj, hj, lo, hi, slv,
                   max_steps, tol)
        return jax.tree_util.tree_map(lambda y: np.asarray(y)[: b - a], out)

    fp = None
    pdir = None if partial_dir is None else os.fspath(partial_dir)
    if pdir is not None:
        fp = _fingerprint([x for x, a in zip(np_flat, is_arr) if a], treedef, V, h, lo, hi, slv,
                          max_steps, tol, chunk_size, optimized)
        manifest = {"format": FORMAT, "format_version": FORMAT_VERSION, "fingerprint": fp,
                    "n_samples": n, "chunk_size": chunk_size, "n_chunks": len(bounds_),
                    "arguments": json.loads(json.dumps(arguments or {}))}
        mpath = os.path.join(pdir, "manifest.json")
        if resume and os.path.exists(mpath):
            with open(mpath) as f:
                _check_manifest(json.load(f), manifest, pdir)
        else:
            _clear_partial(pdir)
            os.makedirs(pdir, exist_ok=True)
            atomic_write_text(mpath, json.dumps(manifest, indent=1, sort_keys=True))
    show = (len(bounds_) > 1) if progress is None else bool(progress)
    bar = _Progress(n, quiet=not show, label="vehicles")
    parts, computed, skipped = [], 0, 0
    for i, (a, b) in enumerate(bounds_):
        got = None
        if pdir is not None and resume:
            got = _load_chunk(_chunk_path(pdir, i), fp, i, b - a)
        if got is None:
            got = _to_named(chunk(a, b))
            computed += 1
            if pdir is not None:
                _save_chunk(_chunk_path(pdir, i), got, fp, i)
            bar.update(b, b - a)
            if callback is not None:
                callback(i, len(bounds_))
        else:
            skipped += 1
            bar.update(b, 0)
        parts.append(got)
    named = {k: np.concatenate([p[k] for p in parts], axis=0) for k in parts[0]}
    res, modal = _from_named(named)
    return _assemble(res, modal, V, h, computed, skipped)


def _clear_partial(pdir):
    """Remove this module's files from a partial folder (never anything else)."""
    if not os.path.isdir(pdir):
        return
    for name in os.listdir(pdir):
        if name == "manifest.json" or (name.startswith("chunk_") and name.endswith(".npz")) \
                or name.startswith(".tmp-"):
            os.unlink(os.path.join(pdir, name))
