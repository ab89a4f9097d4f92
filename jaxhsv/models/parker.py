"""Parker et al. (2007) rigid control-oriented model of the Bolender-Doman vehicle.

The widely reproduced curve-fit model of J. T. Parker, A. Serrani, S. Yurkovich, M. A. Bolender
and D. B. Doman, "Control-oriented modeling of an air-breathing hypersonic vehicle", JGCD 30(3),
2007, in its rigid form (no elastic states): docs/contract.md §9, tag [parker] (coefficients
transcribed identically by several independent public implementations; the original table could
not be checked here). It is fully known, so it validates the equations of motion, trim and
linearisation independently of our physics-based model.

Forces per unit span:

    q = rho(h) V^2 / 2,  rho(h) = rho0 exp(-(h - h0)/hs)            (exponential atmosphere)
    L = q S C_L,  C_L = CL_a alpha + CL_de delta_e + CL_0
    D = q S C_D,  C_D = CD_a2 alpha^2 + CD_a alpha + CD_de2 delta_e^2 + CD_de delta_e + CD_0
    T = (b1 phi + b2) alpha^3 + (b3 phi + b4) alpha^2 + (b5 phi + b6) alpha + (b7 phi + b8)
    M = z_T T + q S c C_M,  C_M = CM_a2 alpha^2 + CM_a alpha + CM_0 + CM_de delta_e

The thrust coefficients beta_i are the ones Parker et al. evaluate at their trim condition
(85,000 ft, 7702.0808 ft/s); away from it they are a frozen approximation [parker].
"""

import jax
import jax.numpy as jnp
import numpy as np

from .. import units
from .._contracts.results import Regime
from ..atmosphere import us76
from .base import AbstractModel, Breakdown, Forces


class ParkerBreakdown(Breakdown):
    """Breakdown of Parker's COM forces (`ParkerCOM.forces`).

    Attributes (scalars for one flight condition):
        qbar: dynamic pressure [lbf/ft^2].
        CL, CD, CM: lift, drag and pitching-moment coefficients [-].
    """

    qbar: jax.Array
    CL: jax.Array
    CD: jax.Array
    CM: jax.Array


# --- exponential atmosphere [parker] (docs/contract.md §2) ----------------------------------
RHO0 = 6.7429e-5  # slug/ft^3, density at H0 [parker]
H0 = 85000.0  # ft, reference altitude [parker]
HS = 21358.8  # ft, density scale height [parker]

_DEFAULTS = dict(
    m=300.0,  # slug/ft, mass per unit span [parker]
    Iyy=5.0e5,  # slug*ft^2/ft, pitch inertia [parker]
    S=17.0,  # ft^2/ft, reference area per unit span [parker]
    c=17.0,  # ft, mean aerodynamic chord [parker]
    z_T=8.36,  # ft, thrust moment arm [parker]
    g=units.G_PARKER,  # ft/s^2 [parker]
    CL_a=4.6773,  # 1/rad [parker]
    CL_de=0.76224,  # 1/rad [parker]
    CL_0=-0.018714,  # [parker]
    CD_a2=5.8224,  # 1/rad^2 [parker]
    CD_a=-0.045315,  # 1/rad [parker]
    CD_de2=0.81993,  # 1/rad^2 [parker]
    CD_de=2.7699e-4,  # 1/rad [parker]
    CD_0=0.010131,  # [parker]
    CM_a2=6.2926,  # 1/rad^2 [parker]
    CM_a=2.1335,  # 1/rad [parker]
    # +0.18979: one public transcription prints -0.18979; the + sign is the one that trims near
    # the published point (delta_e ~ 12.5 deg), docs/contract.md §9 [parker].
    CM_0=0.18979,
    CM_de=-1.2897,  # 1/rad [parker]
    rho0=RHO0,
    h0=H0,
    hs=HS,
)
# beta_1..beta_8 [lbf/ft] of the thrust fit [parker]
_BETA = (-3.7693e5, -3.7225e4, 2.6814e4, -1.7277e4, 3.5542e4, -2.4216e3, 6.3785e3, -1.0090e2)


def exponential_density(h, rho0=RHO0, h0=H0, hs=HS):
    """Exponential density model of Parker's COM, rho(h) = rho0 exp(-(h - h0)/hs).

    Args:
        h: geometric altitude [ft] (any shape; the fit is meant for roughly 70,000-100,000 ft).
        rho0: density at ``h0`` [slug/ft^3].
        h0: reference altitude [ft].
        hs: scale height [ft].

    Returns:
        Density [slug/ft^3], same shape/dtype as ``h``.

    References:
        docs/contract.md §2 [parker].
    """
    # Same formula as jaxhsv.atmosphere.exponential (checked in tests/models/test_parker.py when that
    # exists); kept here so rho0, h0, hs stay differentiable model parameters.
    return rho0 * jnp.exp(-(h - h0) / hs)


class ParkerCOM(AbstractModel):
    """Parker et al. (2007) rigid control-oriented model (n_modes = 0, 5 states).

    Every coefficient is a field (a NumPy scalar at construction, so it is a differentiable
    leaf): build a variant with ``eqx.tree_at`` or keyword arguments, e.g.
    ``ParkerCOM(m=310.0)``. Units: slug/ft, slug*ft^2/ft, ft^2/ft, ft, lbf/ft, rad.

    Valid range: the fit was made around 85,000 ft and Mach 8 (about 7,700 ft/s);
    |alpha| and |delta_e| of a few degrees to ~20 deg, 0 < phi <= ~1. Outside that it is a
    frozen polynomial extrapolation.

    References:
        Parker et al., JGCD 30(3), 2007; docs/contract.md §9 [parker].
    """

    n_modes = 0
    m: np.ndarray
    Iyy_: np.ndarray
    S: np.ndarray
    c: np.ndarray
    z_T: np.ndarray
    g_: np.ndarray
    CL_a: np.ndarray
    CL_de: np.ndarray
    CL_0: np.ndarray
    CD_a2: np.ndarray
    CD_a: np.ndarray
    CD_de2: np.ndarray
    CD_de: np.ndarray
    CD_0: np.ndarray
    CM_a2: np.ndarray
    CM_a: np.ndarray
    CM_0: np.ndarray
    CM_de: np.ndarray
    beta: np.ndarray
    rho0: np.ndarray
    h0: np.ndarray
    hs: np.ndarray

    def __init__(self, *, beta=None, **kwargs):
        """Build the model; keyword arguments override the [parker] defaults (same names as
        the attributes, with ``Iyy`` and ``g`` for inertia and gravity)."""
        vals = dict(_DEFAULTS)
        unknown = set(kwargs) - set(vals)
        if unknown:
            raise ValueError(f"unknown ParkerCOM parameters {sorted(unknown)}; "
                             f"allowed: {sorted(vals)}")
        vals.update(kwargs)
        for k, v in vals.items():
            setattr(self, {"Iyy": "Iyy_", "g": "g_"}.get(k, k), _as_param(v))
        self.beta = _as_param(_BETA if beta is None else beta)
        if self.beta.shape != (8,):
            raise ValueError(f"beta must have shape (8,); got {self.beta.shape}")

    @property
    def mass(self):
        """Mass per unit span [slug/ft]."""
        return self.m

    @property
    def Iyy(self):
        """Pitch inertia per unit span [slug*ft^2/ft]."""
        return self.Iyy_

    @property
    def g(self):
        """Gravity [ft/s^2] (32.17, [parker])."""
        return self.g_

    @property
    def omega(self):
        """No elastic modes: shape (0,)."""
        return np.zeros((0,))

    @property
    def zeta(self):
        """No elastic modes: shape (0,)."""
        return np.zeros((0,))

    def density(self, h):
        """Exponential-atmosphere density [slug/ft^3] at altitude ``h`` [ft] (docs/contract.md
        §2)."""
        dt = _dtype(h)
        return exponential_density(h, *(jnp.asarray(p, dt) for p in (self.rho0, self.h0, self.hs)))

    def speed_of_sound(self, h):
        """Speed of sound [ft/s] from US76 (used only to convert Mach <-> V).

        Args:
            h: geometric altitude [ft], valid -16,404 ... 282,152 ft (NaN outside).
        """
        return us76(h).a

    def forces(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi) -> Forces:
        """Forces of Parker's COM at one point (see the module docstring for the formulas).

        Args:
            V: airspeed [ft/s] (> 0).
            h: altitude [ft].
            alpha: angle of attack [rad].
            Q: pitch rate [rad/s] (unused: the model has no rate damping) [parker].
            eta, eta_dot: empty, shape (0,).
            delta_e: elevator [rad], trailing edge down positive.
            phi: fuel equivalence ratio [-].

        Returns:
            ``Forces`` with L, D, T [lbf/ft], M [lbf*ft/ft], N shape (0,), regime
            (NONFINITE_INPUT where an input is not finite, then the outputs are NaN).

        References:
            docs/contract.md §9 [parker].
        """
        dt = _dtype(V, h, alpha, delta_e, phi)
        p = {k: jnp.asarray(getattr(self, k), dt) for k in (
            "S", "c", "z_T", "CL_a", "CL_de", "CL_0", "CD_a2", "CD_a", "CD_de2", "CD_de", "CD_0",
            "CM_a2", "CM_a", "CM_0", "CM_de")}
        b = jnp.asarray(self.beta, dt)
        V, h, a, de, phi = (jnp.asarray(v, dt) for v in (V, h, alpha, delta_e, phi))
        qbar = 0.5 * self.density(h) * V**2
        CL = p["CL_a"] * a + p["CL_de"] * de + p["CL_0"]
        CD = p["CD_a2"] * a**2 + p["CD_a"] * a + p["CD_de2"] * de**2 + p["CD_de"] * de + p["CD_0"]
        CM = p["CM_a2"] * a**2 + p["CM_a"] * a + p["CM_0"] + p["CM_de"] * de
        T = ((b[0] * phi + b[1]) * a**3 + (b[2] * phi + b[3]) * a**2
             + (b[4] * phi + b[5]) * a + (b[6] * phi + b[7]))
        L = qbar * p["S"] * CL
        D = qbar * p["S"] * CD
        M = p["z_T"] * T + qbar * p["S"] * p["c"] * CM
        finite = jnp.isfinite(V) & jnp.isfinite(h) & jnp.isfinite(a) & jnp.isfinite(de)
        finite = finite & jnp.isfinite(phi)
        regime = jnp.where(finite, 0, int(Regime.NONFINITE_INPUT)).astype(jnp.int32)
        L, D, T, M = (jnp.where(finite, v, jnp.nan) for v in (L, D, T, M))
        return Forces(L=L, D=D, T=T, M=M, N=jnp.zeros((0,), dt), regime=regime,
                      breakdown=ParkerBreakdown(qbar=qbar, CL=CL, CD=CD, CM=CM))


def _as_param(v):
    return np.asarray(v, dtype=np.float64) if not hasattr(v, "dtype") else v


def _dtype(*xs):
    """The floating dtype of the inputs (float32 in -> float32 out; weak Python floats follow)."""
    return jnp.result_type(*xs, float)


__all__ = ["ParkerCOM", "exponential_density", "RHO0", "H0", "HS"]
