"""Normal and oblique shocks in a calorically perfect gas.

Normal shock: NACA Report 1135 eqs. 93-100 (Rankine-Hugoniot). Oblique shock: the weak branch of
the theta-beta-M relation from the closed-form (trigonometric) root of the cubic in sin^2(beta)
(NACA 1135 eq. 150; Thompson 1950; Hartley, Brandis & Mossayebi 1991), polished by Newton steps
on the theta-beta-M relation in y = M1^2 sin^2 beta - 1 (NACA 1135 eq. 138), with exact derivatives by the implicit
function theorem (custom_jvp). The maximum deflection is the closed form of NACA 1135 eq. 168.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp

from .._compile.jit import compiled
from .._contracts.results import Regime
from .._contracts.safe import double_where
from .._contracts.validate import check_range
from ._common import as_float, check_gamma, regime_or


class NormalShock(eqx.Module):
    """Downstream/upstream ratios across a normal shock.

    Attributes:
        M2: downstream Mach number [-].
        p_ratio: p2/p1 [-].
        rho_ratio: rho2/rho1 [-].
        T_ratio: T2/T1 [-].
        p0_ratio: p02/p01 [-] (<= 1).
    """

    M2: jax.Array
    p_ratio: jax.Array
    rho_ratio: jax.Array
    T_ratio: jax.Array
    p0_ratio: jax.Array


class ObliqueShock(eqx.Module):
    """Weak attached oblique shock for a deflection theta.

    Attributes:
        beta: shock (wave) angle from the upstream flow [rad].
        M2: downstream Mach number [-].
        p_ratio, rho_ratio, T_ratio, p0_ratio: downstream/upstream ratios [-].
        valid: bool, False (and every other field NaN) if detached, M1 <= 1, theta < 0 or
            an input is not finite.
        regime: int32 ``jaxhsv.Regime`` flags (DETACHED_SHOCK, SUBSONIC, NONFINITE_INPUT).
    """

    beta: jax.Array
    M2: jax.Array
    p_ratio: jax.Array
    rho_ratio: jax.Array
    T_ratio: jax.Array
    p0_ratio: jax.Array
    valid: jax.Array
    regime: jax.Array


def _normal_shock_ratios(M1, gamma):
    """Rankine-Hugoniot ratios for upstream normal Mach M1 >= 1 (no checks, no NaN)."""
    gm1 = gamma - 1.0
    gp1 = gamma + 1.0
    M1s = M1 * M1
    p = 1.0 + 2.0 * gamma / gp1 * (M1s - 1.0)  # NACA 1135 eq. 93
    rho = gp1 * M1s / (gm1 * M1s + 2.0)  # eq. 94
    T = p / rho  # eq. 95 (perfect gas)
    M2s = (gm1 * M1s + 2.0) / (2.0 * gamma * M1s - gm1)  # eq. 96
    # eq. 99: p02/p01 = rho^(gamma/(gamma-1)) * p^(-1/(gamma-1)), in logs for range safety
    p0 = jnp.exp((gamma * jnp.log(rho) - jnp.log(p)) / gm1)
    return jnp.sqrt(M2s), p, rho, T, p0


def normal_shock(M1, gamma=1.4):
    """Normal-shock (Rankine-Hugoniot) relations of a calorically perfect gas.

    Args:
        M1: upstream Mach number [-], M1 >= 1. Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        :class:`NormalShock` (dtype of ``M1``). Under jit, M1 < 1 (an expansion shock, which
        violates the second law) gives NaN.

    Raises:
        ValueError: concrete ``M1`` non-finite or < 1, or ``gamma`` <= 1.

    References:
        NACA Report 1135, eqs. 93-99. Limits M1 -> inf: M2 -> sqrt((gamma-1)/(2 gamma)),
        rho2/rho1 -> (gamma+1)/(gamma-1).
    """
    check_range("M1", M1, 1.0, None)
    check_gamma(gamma)
    return _normal_shock_free(M1, gamma)


@compiled(filter=False)
def _normal_shock_free(M1, gamma):
    M1, gamma = as_float(M1, gamma)
    ok = M1 >= 1
    Ms = double_where(ok, M1, 2.0)
    out = _normal_shock_ratios(Ms, gamma)
    M2, p, rho, T, p0 = (jnp.where(ok, v, jnp.nan) for v in out)
    return NormalShock(M2=M2, p_ratio=p, rho_ratio=rho, T_ratio=T, p0_ratio=p0)


# --- theta-beta-M ------------------------------------------------------------------------------


def deflection_from_wave_angle(M1, beta, gamma=1.4):
    """Flow deflection theta [rad] behind a shock of wave angle ``beta`` (the theta-beta-M relation).

    tan(theta) = 2 cot(beta) (M1^2 sin^2 beta - 1) / (M1^2 (gamma + cos 2 beta) + 2).

    Args:
        M1: upstream Mach number [-], > 1.
        beta: wave angle [rad], asin(1/M1) <= beta <= pi/2 for an attached compression.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        theta [rad]: 0 at the Mach angle and at beta = pi/2, negative for beta below the
        Mach angle. No checks (elementwise, jit-safe).

    References:
        NACA Report 1135, eq. 138.
    """
    M1, beta, gamma = as_float(M1, beta, gamma)
    return _theta_of_beta(beta, M1, gamma)


def _theta_of_beta(beta, M1, gamma):
    M1s = M1 * M1
    s, c = jnp.sin(beta), jnp.cos(beta)
    num = 2.0 * c * (M1s * s * s - 1.0)
    den = s * (M1s * (gamma + c * c - s * s) + 2.0)
    return jnp.arctan2(num, den)


def _sin2_beta_star(M1, gamma):
    """sin^2 of the wave angle at maximum deflection (NACA 1135 eq. 168)."""
    M1s = M1 * M1
    gp1 = gamma + 1.0
    root = jnp.sqrt(gp1 * (gp1 * M1s * M1s / 16.0 + 0.5 * (gamma - 1.0) * M1s + 1.0))
    return (0.25 * gp1 * M1s - 1.0 + root) / (gamma * M1s)


def _beta_star(M1, gamma):
    return jnp.arcsin(jnp.sqrt(jnp.clip(_sin2_beta_star(M1, gamma), 0.0, 1.0)))


def max_deflection(M1, gamma=1.4):
    """Maximum flow deflection theta_max [rad] for an attached oblique shock at Mach ``M1``.

    The wave angle at maximum deflection beta* is closed-form: sin^2 beta* is the positive root of
    a quadratic, sin^2 beta* = [(gamma+1) M^2/4 - 1 + sqrt((gamma+1)((gamma+1) M^4/16 +
    (gamma-1) M^2/2 + 1))]/(gamma M^2); theta_max = theta(beta*) from the theta-beta-M relation.

    Args:
        M1: upstream Mach number [-], >= 1 (theta_max = 0 at M1 = 1). Any shape.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        theta_max [rad] (dtype of ``M1``); NaN for M1 < 1 or non-finite M1. Never raises on
        ``M1`` values (used on traced values by the panel code). M1 -> inf gives 45.58 deg at
        gamma = 1.4.

    Raises:
        ValueError: concrete ``gamma`` <= 1.

    References:
        NACA Report 1135, eqs. 138 and 168; check values scikit-aero tests (NACA 1135 chart).
    """
    check_gamma(gamma)
    return _max_deflection_free(M1, gamma)


@compiled(filter=False)
def _max_deflection_free(M1, gamma):
    M1, gamma = as_float(M1, gamma)
    ok = (M1 >= 1) & jnp.isfinite(M1)
    Ms = double_where(ok, M1, 2.0)
    th = jnp.arctan(_tan_theta_of_y(_y_star(Ms, gamma), Ms, gamma))
    return jnp.where(ok, jnp.maximum(th, 0.0), jnp.nan)


def max_deflection_wave_angle(M1, gamma=1.4):
    """Wave angle beta* [rad] at the maximum deflection (NACA 1135 eq. 168); see
    :func:`max_deflection`. M1 >= 1 [-] (beta* = pi/2 at M1 = 1); NaN otherwise; never raises on M1."""
    check_gamma(gamma)
    M1, gamma = as_float(M1, gamma)
    ok = (M1 >= 1) & jnp.isfinite(M1)
    Ms = double_where(ok, M1, 2.0)
    return jnp.where(ok, _beta_star(Ms, gamma), jnp.nan)


def _weak_sin2beta_closed_form(M1, tt, gamma):
    """Middle root x = sin^2 beta of the cubic of NACA 1135 eq. 150, trigonometric form.

    x^3 + b x^2 + c x + d = 0 with (s2 = sin^2 theta = tt^2/(1 + tt^2), tt = tan theta)
        b = -(M^2 + 2)/M^2 - gamma s2,
        c = (2 M^2 + 1)/M^4 + ((gamma+1)^2/4 + (gamma-1)/M^2) s2,
        d = -(1 - s2)/M^4.
    For an attached shock the three roots are real; the smallest is the entropy-decreasing
    solution, the middle one the weak shock and the largest the strong shock (NACA 1135,
    p. 618). Written for this project from the formulas above (Thompson 1950; Hartley,
    Brandis & Mossayebi 1991 use the same trigonometric solution).
    """
    M2 = M1 * M1
    sth2 = tt * tt / (1.0 + tt * tt)
    b = -(M2 + 2.0) / M2 - gamma * sth2
    c = (2.0 * M2 + 1.0) / (M2 * M2) + (0.25 * (gamma + 1.0) ** 2 + (gamma - 1.0) / M2) * sth2
    d = -(1.0 - sth2) / (M2 * M2)
    # depressed cubic t^3 + P t + Q = 0, x = t - b/3
    P = c - b * b / 3.0
    Q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    Pn = jnp.minimum(P, -jnp.finfo(P.dtype).tiny)
    r = jnp.sqrt(-Pn / 3.0)
    arg = jnp.clip(-0.5 * Q / (r * r * r), -1.0, 1.0)  # = (3Q/(2P)) sqrt(-3/P)
    phi = jnp.arccos(arg)
    t = 2.0 * r * jnp.cos(phi / 3.0 - 2.0 * math.pi / 3.0)
    return jnp.clip(t - b / 3.0, 0.0, 1.0)


def _tan_theta_of_y(y, M1, gamma):
    """tan(theta) for y = M1^2 sin^2 beta - 1 (NACA 1135 eq. 138 in y, no trigonometry)."""
    m = M1 * M1 - 1.0
    q = jnp.sqrt(jnp.maximum(m - y, 0.0) / (1.0 + y))
    return 2.0 * y * q / ((gamma + 1.0) * M1 * M1 - 2.0 * y)


def _y_star(M1, gamma):
    """y* = M1^2 sin^2 beta* - 1 at maximum deflection (NACA 1135 eq. 168)."""
    return jnp.maximum(M1 * M1 * _sin2_beta_star(M1, gamma) - 1.0, 0.0)


def _H(y, M1, tt, gamma):
    """Residual of the theta-beta-M relation in y = Mn1^2 - 1 = M1^2 sin^2 beta - 1 [ours].

    tan(theta) = 2 y sqrt((M^2-1-y)/(1+y)) / ((gamma+1) M^2 - 2 y) is NACA 1135 eq. 138
    rewritten with sin^2 beta = (1+y)/M^2. H = 2 y sqrt((M^2-1-y)/(1+y)) - tt ((gamma+1) M^2 - 2y),
    tt = tan(theta), is concave in y on [0, M^2-1] and, unlike the cubic, has the weak root as a
    *simple* root at theta = 0 (y = 0, H_y = 2 sqrt(M^2-1)) and no spurious root: it is
    well conditioned in every precision, with no cancellation in M^2 sin^2 beta - 1.
    """
    m = M1 * M1 - 1.0
    q = jnp.sqrt(jnp.maximum(m - y, 0.0) / (1.0 + y))
    return 2.0 * y * q - tt * ((gamma + 1.0) * M1 * M1 - 2.0 * y)


_N_NEWTON = 4  # Newton steps on H after the closed form [ours]. The closed-form root is only
# sqrt(eps) accurate near theta = 0 (where the weak and the spurious root of the cubic merge into
# a double root) and near detachment (weak and strong merge); H has a simple root at theta = 0.
# H is concave, so Newton started *left* of the weak root converges monotonically. We start at
# the larger of two lower bounds: the closed-form root moved left by 8 sqrt(eps)(1 + y*) (more
# than its error) and the first Newton step from y = 0, tt A/(2(sqrt(M^2-1) + tt)) (good where
# the closed form is poor, theta -> 0). This makes the iteration safe in float32 as well as
# float64; the accuracy is checked against 12 steps by tests/gas/test_gas_shocks.py.


def _weak_y_solve(M1, tt, gamma):
    ystar = _y_star(M1, gamma)
    x0 = _weak_sin2beta_closed_form(M1, tt, gamma)
    margin = 8.0 * jnp.sqrt(jnp.finfo(ystar.dtype).eps) * (1.0 + ystar)
    m = M1 * M1 - 1.0
    A = (gamma + 1.0) * M1 * M1
    y_first = tt * A / (2.0 * (jnp.sqrt(m) + tt))  # Newton step from 0: a lower bound
    y0 = jnp.clip(jnp.maximum(M1 * M1 * x0 - 1.0 - margin, y_first), 0.0, ystar)
    tiny = jnp.finfo(y0.dtype).tiny

    def body(_, y):
        # H and dH/dy in closed form: q = sqrt((m-y)/(1+y)), dq/dy = -(m+1)/(2 q (1+y)^2)
        q = jnp.sqrt(jnp.maximum(m - y, 0.0) / (1.0 + y))
        h = 2.0 * y * q - tt * (A - 2.0 * y)
        qs = jnp.maximum(q, tiny)
        dh = 2.0 * q - y * (m + 1.0) / (qs * (1.0 + y) ** 2) + 2.0 * tt
        # dh -> 0 only at detachment (then the iterate is already at the double root)
        ok = dh > tiny
        step = jnp.where(ok, h / jnp.where(ok, dh, 1.0), 0.0)
        return jnp.clip(y - step, 0.0, ystar)

    return jax.lax.fori_loop(0, _N_NEWTON, body, y0, unroll=True)  # unrolled: one fused kernel


@jax.custom_jvp
def _weak_y(M1, tt, gamma):
    """y(M1, tan theta, gamma) on the weak branch, with exact implicit derivatives."""
    return _weak_y_solve(
        jax.lax.stop_gradient(M1), jax.lax.stop_gradient(tt), jax.lax.stop_gradient(gamma)
    )


@_weak_y.defjvp
def _weak_y_jvp(primals, tangents):
    # Implicit differentiation of H(y; M1, tt, gamma) = 0: H_y = 2 sqrt(M^2-1) > 0 at
    # theta = 0, so dy is finite there (the one-sided derivative at theta = 0+); it becomes
    # infinite only at detachment, where H_y = 0, as the physics says.
    M1, tt, gamma = primals
    dM, dtt, dg = tangents
    y = _weak_y(M1, tt, gamma)
    _, H_y = jax.jvp(lambda yy: _H(yy, M1, tt, gamma), (y,), (jnp.ones_like(y),))
    _, H_rest = jax.jvp(lambda m, t, g: _H(y, m, t, g), (M1, tt, gamma), (dM, dtt, dg))
    return y, -H_rest / H_y


@compiled(filter=False)
def _oblique_unchecked(M1, theta, gamma):
    M1, theta, gamma = as_float(M1, theta, gamma)
    M1, theta = jnp.broadcast_arrays(M1, theta)
    finite = jnp.isfinite(M1) & jnp.isfinite(theta) & jnp.isfinite(gamma)
    supersonic = M1 > 1
    Ms = double_where(finite & supersonic, M1, 2.0)
    # attached iff 0 <= theta <= theta_max; compared through tan (monotone on [0, pi/2)) so no
    # inverse trigonometry is needed for theta_max here
    tan_max = _tan_theta_of_y(_y_star(Ms, gamma), Ms, gamma)
    in_quadrant = (theta >= 0) & (theta < 0.5 * math.pi)
    ths = double_where(in_quadrant, theta, 0.0)
    # sin/cos rather than jnp.tan: XLA's fusion pass counts tan as cheap and duplicates it into
    # every consumer kernel (hundreds of tan evaluations per model point instead of a few)
    tt_raw = jnp.sin(ths) / jnp.cos(ths)
    # a few ulps of slack so that theta = max_deflection(M1) itself (= atan(tan_max)) is attached
    attached = in_quadrant & (tt_raw <= tan_max * (1.0 + 4.0 * jnp.finfo(tt_raw.dtype).eps))
    valid = finite & supersonic & attached
    tt = jnp.where(valid, tt_raw, 0.0)  # tan(ths), computed once
    y = _weak_y(Ms, tt, gamma)
    Mn1 = jnp.sqrt(1.0 + y)
    Mt1 = jnp.sqrt(Ms * Ms - 1.0 - y)  # tangential Mach number M1 cos(beta), no cancellation
    beta = jnp.arctan2(Mn1, Mt1)  # beta in (0, pi/2); atan2 is cheaper than arcsin in XLA
    sb = Mn1 / Ms
    cb = Mt1 / Ms
    cth = 1.0 / jnp.sqrt(1.0 + tt * tt)
    sin_b_minus_th = (sb - cb * tt) * cth  # sin(beta - theta)
    gm1 = gamma - 1.0
    gp1 = gamma + 1.0
    # normal-shock relations at Mn1 written in y = Mn1^2 - 1 (no cancellation near theta = 0)
    p = 1.0 + 2.0 * gamma / gp1 * y
    rho = gp1 * (1.0 + y) / (gm1 * (1.0 + y) + 2.0)
    T = p / rho
    Mn2 = jnp.sqrt((gm1 * (1.0 + y) + 2.0) / (2.0 * gamma * (1.0 + y) - gm1))
    p0 = jnp.exp((gamma * jnp.log(rho) - jnp.log(p)) / gm1)
    M2 = Mn2 / sin_b_minus_th
    regime = regime_or(
        (~finite, Regime.NONFINITE_INPUT),
        (finite & ~supersonic, Regime.SUBSONIC),
        (finite & supersonic & ~attached, Regime.DETACHED_SHOCK),
    )
    nan = lambda v: jnp.where(valid, v, jnp.nan)
    return ObliqueShock(
        beta=nan(beta),
        M2=nan(M2),
        p_ratio=nan(p),
        rho_ratio=nan(rho),
        T_ratio=nan(T),
        p0_ratio=nan(p0),
        valid=valid,
        regime=regime,
    )


def oblique_shock(M1, theta, gamma=1.4):
    """Weak attached oblique shock for a flow deflection ``theta``.

    The wave angle is the middle root of the cubic in sin^2 beta (closed form, trigonometric
    solution), polished by four Newton steps on the theta-beta-M relation written in
    y = M1^2 sin^2 beta - 1, where the weak root is simple even at theta = 0; derivatives are
    exact (implicit function theorem). The ratios are the normal-shock relations at
    Mn1 = sqrt(1 + y) = M1 sin(beta); M2 = Mn2/sin(beta - theta).

    Args:
        M1: upstream Mach number [-], > 1. Any shape (broadcast with ``theta``).
        theta: flow deflection [rad], 0 <= theta <= max_deflection(M1). theta = 0 gives the
            Mach wave beta = asin(1/M1) and unit ratios, continuously and with finite
            gradients.
        gamma: ratio of specific heats [-], > 1.

    Returns:
        :class:`ObliqueShock`. Detached (theta > theta_max), M1 <= 1, theta < 0 or
        non-finite input: ``valid`` False, NaN values and the reason in ``regime``.
        Never raises on ``M1``/``theta`` values (the panel aerodynamics calls it on traced
        values); raises only for a concrete ``gamma`` <= 1.

    References:
        NACA Report 1135, eqs. 138, 148-150, 168; Thompson, "A method for computing the wave
        angle...", J. Aero. Sci. 17 (1950); Hartley, Brandis & Mossayebi, "Exact and
        approximate solutions to the oblique shock equations for real-time applications",
        NASA CR-187173 (1991).
    """
    check_gamma(gamma)
    return _oblique_unchecked(M1, theta, gamma)
