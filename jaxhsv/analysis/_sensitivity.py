"""Design sensitivities: exact derivatives of the trim and of the stability quantities with
respect to vehicle parameters, through the implicit trim, the linearisation and the
eigenproblem (docs/analysis.md, "Design sensitivities").

With H(p, x, u) = (xdot, A, B) the equations of motion and their Jacobians for the physics
model built from vehicle parameters p, the trim residual xdot[rows](p, x(z), u(z)) = 0 in the
unknowns z = (alpha, delta_e, phi, eta) gives, for a parameter direction t (implicit function
theorem),

    dz = -(A[rows] Px + B[rows] Pu)^-1 (d xdot / dp . t)[rows],
    dA = (dA/dp) t + (dA/dx) Px dz + (dA/du) Pu dz      (and dB likewise),

where Px, Pu map the unknowns into the state and the input (theta = alpha). Both right-hand
sides are one forward-mode derivative of H, ``jax.jvp`` of the shared value-and-Jacobian kernel
``dynamics.eom_jacobian`` with respect to (p, x, u): one compiled program, called twice per
parameter with tangents (t, 0, 0) and (0, Px dz, Pu dz). (The trim residual's row scaling drops
out: its derivative multiplies xdot[rows], which is zero at the trim.) The solver's loop is never
differentiated and the model is never linearised a second time: A and B at the trim are the
trim's own last evaluation.

The eigenvalue derivatives are closed form. For a simple eigenvalue lambda of A with right and
left eigenvectors v, w: d lambda = w^H dA v / (w^H v). For a finite transmission zero s of the
Rosenbrock pencil M - s E, M = [[A, b], [c, d]], E = diag(I, 0): ds = w^H dM v / (w^H E v) with
the pencil's left and right eigenvectors (Magnus & Neudecker, "Matrix Differential Calculus",
ch. 8; the same first-order perturbation result for the generalised problem). Natural frequency
omega = |lambda| and damping zeta = -Re(lambda)/|lambda| of a complex pair follow by the chain
rule: d omega = Re(conj(lambda) d lambda)/omega, d zeta = -(d Re lambda)/omega + Re(lambda)
d omega/omega^2.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import difflib
import re

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._compile.jit import compiled
from .._contracts.validate import is_concrete
from ..dynamics._eom import eom_jacobian
from ..units import RAD
from ..vehicle._vehicle import _get_path
from ._linear import StateSpace, _output_matrix, classify_modes, rosenbrock_pencil, sort_roots
from ._trim import TrimResult, _residual_scale, _unknown_maps, trim


#: Outputs of ``sensitivity`` (keys of ``Sensitivity.values`` and ``.derivatives``), with units.
#: The flexible-mode entries exist for every elastic mode of the model (flex1..flexN).
OUTPUT_UNITS = {
    "alpha_deg": "deg",
    "delta_e_deg": "deg",
    "phi": "-",
    "eta1": "ft*slug^0.5",
    "eta2": "ft*slug^0.5",
    "eta3": "ft*slug^0.5",
    "short_period_unstable": "1/s",
    "phugoid_real": "1/s",
    "flex1_frequency": "rad/s",
    "flex1_damping": "-",
    "flex2_frequency": "rad/s",
    "flex2_damping": "-",
    "flex3_frequency": "rad/s",
    "flex3_damping": "-",
    "zero_delta_e_V": "1/s",
}


_NAME = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*)(?:\[(\d+)\])?$")


def _parameter_names(vehicle) -> list[str]:
    """Dotted paths of the vehicle's differentiable (inexact array) leaves."""
    params = eqx.filter(vehicle, eqx.is_inexact_array)
    out = []
    from ..vehicle import DERIVED

    for path, _ in jax.tree_util.tree_flatten_with_path(params)[0]:
        out.append(".".join(str(getattr(k, "name", k)) for k in path))
    return [n for n in out if n not in DERIVED]


def _resolve(vehicle, name: str):
    """(canonical dotted path, index or None, leaf) of a parameter name (``x_cg``,
    ``beam.ei[3]``, or an alias of ``jaxhsv.vehicle.ALIASES`` such as ``tau_2``)."""
    if not isinstance(name, str):
        raise ValueError(f"wrt entry {name!r} must be a parameter name (a string)")
    m = _NAME.match(name.strip())
    if m is None:
        raise ValueError(f"wrt={name!r} is not a parameter name (expected e.g. 'x_cg' or "
                         "'beam.ei[3]')")
    from ..vehicle import ALIASES, DERIVED

    path, idx = m.group(1), m.group(2)
    path = ALIASES.get(path, path)
    if path in DERIVED:
        raise ValueError(f"wrt={name!r} is derived, not a parameter: {DERIVED[path]}")
    valid = _parameter_names(vehicle)
    if path not in valid:
        close = difflib.get_close_matches(path, valid, n=4, cutoff=0.5)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ValueError(f"wrt={name!r} is not a differentiable vehicle parameter{hint} "
                         f"(valid: {', '.join(valid)})")
    leaf = _get_path(vehicle, path)
    size = int(np.size(leaf))
    if idx is None and size != 1:
        raise ValueError(f"wrt={name!r} is an array of {size} entries: name one entry, e.g. "
                         f"'{path}[0]' ... '{path}[{size - 1}]'")
    if idx is not None and not 0 <= int(idx) < size:
        raise ValueError(f"wrt={name!r}: index {idx} is outside 0 ... {size - 1}")
    return path, None if idx is None else int(idx), leaf


def _tangent(vehicle, path, idx):
    """The vehicle-shaped tangent that is zero except a unit entry at ``path[idx]``."""
    params = eqx.filter(vehicle, eqx.is_inexact_array)
    zeros = jax.tree_util.tree_map(jnp.zeros_like, params)
    get = lambda v: _get_path(v, path)
    old = get(zeros)
    flat = np.zeros(int(np.size(old)))
    flat[0 if idx is None else idx] = 1.0
    return eqx.tree_at(get, zeros, jnp.asarray(flat.reshape(np.shape(old)), old.dtype))


def _h_jvp_impl(vehicle, x, u, t_params, t_x, t_u):
    """``jax.jvp`` of (xdot, A, B) = eom_jacobian(PhysicsModel(vehicle), x, u) with respect to
    the vehicle's inexact leaves, x and u along (t_params, t_x, t_u) (module docstring)."""
    from ..models.fpm import PhysicsModel

    params, static = eqx.partition(vehicle, eqx.is_inexact_array)

    def H(p, x, u):
        xdot, A, B, _ = eom_jacobian(PhysicsModel(eqx.combine(p, static)), x, u)
        return xdot, A, B

    return jax.jvp(H, (params, x, u), (t_params, t_x, t_u))[1]


_h_jvp = compiled(_h_jvp_impl, kind="point", store_name="sensitivity_h_jvp",
                  inline_under_trace=False)


@dataclasses.dataclass
class Sensitivity:
    """Derivatives of trim and stability quantities with respect to vehicle parameters.

    Attributes:
        trim: the ``TrimResult`` at which they hold.
        state_space: the linearisation at the trim (``StateSpace``).
        wrt: the parameter names (k), as given (units: those of the vehicle file).
        values: output name -> value at the trim (names and units: ``OUTPUT_UNITS``).
        derivatives: output name -> array (k,) of d value / d parameter, per unit of each
            parameter.
        poles: eigenvalues of A (n,), sorted as ``poles``; dpoles: (n, k) their derivatives.
        dA: (k, n, n), dB: (k, n, 2): total derivatives of A and B through the moved trim.
        dx: (k, n), du: (k, 2): derivatives of the trim state and input.
        modes: the classified modes at the trim (``classify_modes``).
    """

    trim: TrimResult
    state_space: StateSpace
    wrt: tuple
    values: dict
    derivatives: dict
    poles: np.ndarray
    dpoles: np.ndarray
    dA: np.ndarray
    dB: np.ndarray
    dx: np.ndarray
    du: np.ndarray
    modes: list

    def table(self) -> str:
        """The derivatives as a text table (outputs by rows, parameters by columns)."""
        w = max(12, *(len(n) for n in self.wrt))
        head = f"{'output':24s} {'value':>13s} " + " ".join(f"{'d/d ' + n:>{w + 4}s}"
                                                             for n in self.wrt)
        lines = [head]
        for k, v in self.values.items():
            d = self.derivatives[k]
            lines.append(f"{k:24s} {v:13.6g} " + " ".join(f"{x:>{w + 4}.6g}" for x in d))
        return "\n".join(lines)


def _eig_lr(A):
    import scipy.linalg  # lazy: keeps `import jaxhsv` short

    lam, W, V = scipy.linalg.eig(A, left=True, right=True)
    return lam, W, V


def _dlam(W, V, i, dA):
    w, v = W[:, i], V[:, i]
    return (w.conj() @ dA @ v) / (w.conj() @ v)


def _zero_and_derivative(A, B, C, dA, dB, j_in=0, i_out=0):
    """The delta_e -> V transmission zero of largest real part and its derivatives (k,)."""
    import scipy.linalg

    n = A.shape[0]
    M, E = rosenbrock_pencil(A, B, C, np.zeros((C.shape[0], B.shape[1])), j_in, i_out)
    lam, W, V = scipy.linalg.eig(M, E, left=True, right=True)
    finite = np.isfinite(lam) & (np.abs(lam) < 1e8)
    if not finite.any():
        return float("nan"), np.full(dA.shape[0], np.nan)
    idx = np.flatnonzero(finite)
    i = idx[np.argmax(lam[idx].real - 1e-12 * np.abs(lam[idx].imag))]
    w, v = W[:, i], V[:, i]
    den = w.conj() @ E @ v
    d = []
    for k in range(dA.shape[0]):
        dM = np.zeros_like(M)
        dM[:n, :n], dM[:n, n] = dA[k], dB[k][:, j_in]
        d.append(((w.conj() @ dM @ v) / den).real)
    return float(lam[i].real), np.asarray(d)


_COMPILED: set = set()  # vehicle structures whose derivative program has been compiled


def _structure_key(vehicle):
    """What the derivative program's compiled form depends on: the tree structure (static
    options included) and the leaves' shapes and dtypes."""
    leaves, treedef = jax.tree_util.tree_flatten(vehicle)
    return (str(treedef), tuple((np.shape(x), str(jnp.result_type(x))) for x in leaves))


def _check_model(model):
    from ..models.fpm import PhysicsModel

    if not isinstance(model, PhysicsModel):
        raise ValueError("sensitivity needs the physics-based model (a jaxhsv.PhysicsModel), "
                         f"whose parameters are the vehicle's; got {type(model).__name__}")
    if not is_concrete(eqx.filter(model, eqx.is_array)):
        raise ValueError("sensitivity works on a concrete model (it composes compiled "
                         "programs); under jit/vmap, differentiate trim and linearize directly")


def sensitivity(model, wrt, *, mach=None, velocity=None, altitude, guess=None,
                max_steps: int = 100, tol: float | None = None) -> Sensitivity:
    """Exact derivatives of the trim and the stability quantities with respect to vehicle
    parameters, through the implicit trim, the linearisation and the eigenproblem.

    Args:
        model: a ``PhysicsModel`` (its vehicle's parameters are differentiated).
        wrt: parameter names: dotted paths as in the vehicle file (``"x_cg"``,
            ``"beam.ei[3]"`` for one entry of an array, ``"zeta[0]"``); one or more.
        mach, velocity, altitude, guess, max_steps, tol: the flight condition and trim
            options, as for ``trim``.

    Returns:
        ``Sensitivity``: values and derivatives (per unit of each parameter, in the units of
        the vehicle file) of alpha_deg, delta_e_deg, phi, eta1..3, the short-period root of
        largest real part (the unstable one at the usual trims) ``short_period_unstable``, the
        phugoid's real part ``phugoid_real``, each flexible mode's natural frequency and
        damping, and the delta_e -> V transmission zero of largest real part
        ``zero_delta_e_V`` (the right-half-plane zero); plus every pole's derivative.

    Raises:
        ValueError: a model other than the physics-based one, a traced model, an unknown
            parameter name (close names listed), or a trim that does not converge (its
            message).

    References:
        docs/analysis.md, "Design sensitivities"; the module docstring for the formulas.
    """
    _check_model(model)
    names = [wrt] if isinstance(wrt, str) else list(wrt)
    if not names:
        raise ValueError("wrt must name at least one vehicle parameter")
    vehicle = model.vehicle
    resolved = [_resolve(vehicle, n) for n in names]
    tangents = [_tangent(vehicle, p, i) for p, i, _ in resolved]
    n_x = 5 + 2 * model.n_modes
    dt = jnp.result_type(vehicle.m)
    zx, zu = jnp.zeros((n_x,), dt), jnp.zeros((2,), dt)
    # The first time for a vehicle structure, the derivative program compiles while the trim
    # runs (two threads, one per core; the compile releases the interpreter lock). Its first
    # call needs only the shapes, so it runs on placeholder values.
    key = _structure_key(vehicle)
    warm = None
    if key not in _COMPILED:
        pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
        warm = pool.submit(lambda: jax.block_until_ready(
            _h_jvp(vehicle, zx + 1.0, zu + 0.1, tangents[0], zx, zu)))
    try:
        tr = trim(model, mach=mach, velocity=velocity, altitude=altitude, guess=guess,
                  max_steps=max_steps, tol=tol)
    finally:
        if warm is not None:
            warm_exc = warm.exception()
            pool.shutdown(wait=True)
            if warm_exc is not None:
                raise warm_exc
            _COMPILED.add(key)
    if not bool(tr.converged):
        raise ValueError("no sensitivity without a trim: " + tr.message())
    return _from_trim(model, tr, names, tangents, zx, zu)


def _from_trim(model, tr, names, tangents, zx, zu) -> Sensitivity:
    vehicle = model.vehicle
    n = model.n_modes
    A = np.asarray(tr.A, float)
    B = np.asarray(tr.B, float)
    _, rows = _residual_scale(model, tr.V, jnp.result_type(tr.V))
    Px, Pu = _unknown_maps(n)
    Jz = A[rows] @ Px + B[rows] @ Pu
    k = len(names)
    dA, dB, dx, du, dzs = [], [], [], [], []
    zero_tree = jax.tree_util.tree_map(jnp.zeros_like, tangents[0])
    for t in tangents:
        dxdot, dA_p, dB_p = (np.asarray(a) for a in _h_jvp(vehicle, tr.x, tr.u, t, zx, zu))
        dz = -np.linalg.solve(Jz, dxdot[rows])
        tx, tu = Px @ dz, Pu @ dz
        _, dA_z, dB_z = (np.asarray(a) for a in _h_jvp(vehicle, tr.x, tr.u, zero_tree,
                                                        jnp.asarray(tx, zx.dtype),
                                                        jnp.asarray(tu, zu.dtype)))
        dA.append(dA_p + dA_z)
        dB.append(dB_p + dB_z)
        dx.append(tx)
        du.append(tu)
        dzs.append(dz)
    dA, dB, dx, du, dzs = (np.stack(a) for a in (dA, dB, dx, du, dzs))
    C = _output_matrix(A.shape[0])
    ss = StateSpace(A=jnp.asarray(A), B=jnp.asarray(B), C=jnp.asarray(C),
                    D=jnp.zeros((C.shape[0], 2)), x0=tr.x, u0=tr.u,
                    fd_max_rel_diff=jnp.asarray(jnp.nan),
                    states=_state_names(n))
    lam, W, V = _eig_lr(A)
    dlam = np.array([[_dlam(W, V, i, dA[j]) for j in range(k)] for i in range(len(lam))])
    modes = classify_modes(ss)

    def index_of(ev):
        return int(np.argmin(np.abs(lam - ev)))

    values, derivs = {}, {}
    values["alpha_deg"], derivs["alpha_deg"] = float(tr.alpha) * RAD, dzs[:, 0] * RAD
    values["delta_e_deg"], derivs["delta_e_deg"] = float(tr.delta_e) * RAD, dzs[:, 1] * RAD
    values["phi"], derivs["phi"] = float(tr.phi), dzs[:, 2]
    for i in range(n):
        values[f"eta{i + 1}"], derivs[f"eta{i + 1}"] = float(tr.eta[i]), dzs[:, 3 + i]
    by = {m.name: m for m in modes}
    sp = max(by["short_period"].eigenvalues, key=lambda e: (e.real, e.imag))
    i = index_of(sp)
    values["short_period_unstable"], derivs["short_period_unstable"] = (float(lam[i].real),
                                                                        dlam[i].real)
    ph = max(by["phugoid"].eigenvalues, key=lambda e: (e.real, e.imag))
    i = index_of(ph)
    values["phugoid_real"], derivs["phugoid_real"] = float(lam[i].real), dlam[i].real
    for j in range(1, n + 1):
        mode = by[f"flex{j}"]
        e = max(mode.eigenvalues, key=lambda e: e.imag)
        i = index_of(e)
        lm, dl = lam[i], dlam[i]
        if abs(lm.imag) > 1e-9 * max(1.0, abs(lm)):
            om = abs(lm)
            dom = (np.conj(lm) * dl).real / om
            zeta = -lm.real / om
            dzeta = -dl.real / om + lm.real * dom / om**2
        else:  # two real roots: frequency and damping as in ``Mode`` are not smooth here
            om, dom, zeta, dzeta = mode.frequency, np.full(k, np.nan), mode.damping, np.full(
                k, np.nan)
        values[f"flex{j}_frequency"], derivs[f"flex{j}_frequency"] = float(om), dom
        values[f"flex{j}_damping"], derivs[f"flex{j}_damping"] = float(zeta), dzeta
    values["zero_delta_e_V"], derivs["zero_delta_e_V"] = _zero_and_derivative(A, B, C, dA, dB)
    perm = _sorted_order(lam)
    return Sensitivity(trim=tr, state_space=ss, wrt=tuple(names), values=values,
                       derivatives={k_: np.asarray(v, float) for k_, v in derivs.items()},
                       poles=lam[perm], dpoles=dlam[perm], dA=dA, dB=dB, dx=dx, du=du,
                       modes=modes)


def _sorted_order(lam):
    """Indices that put ``lam`` in ``sort_roots`` order (each index used once)."""
    free = list(range(len(lam)))
    perm = []
    for s in sort_roots(lam):
        j = min(free, key=lambda i: abs(lam[i] - s))
        free.remove(j)
        perm.append(j)
    return perm


def _state_names(n):
    from ..dynamics._eom import state_names

    return state_names(n)
