"""A cheap analytic toy model used by the data/fitting tests (its own checks are in
tests/database/test_data_toy.py).

The toy's force coefficients are planted polynomials in eq. 30 terms (``PLANTED``), so a fit of
its database must recover them exactly; points with phi > PHI_CHOKE are flagged as thermal
choking and return NaN (to test exclusion of invalid samples).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from jaxhsv._contracts.results import Regime
from jaxhsv.models.base import AbstractModel, Forces


PHI_CHOKE = 1.4
RHO0, H0, HS = 6.7429e-5, 85000.0, 21358.8  # exponential atmosphere [parker]
S, CBAR, ZT = 17.0, 17.0, 8.36

# Planted coefficients on the paper's eq. 30 term sets (values: arbitrary, paper-like).
PLANTED = {
    "C_L": {
        "Ma": -0.006,
        "alpha": 5.8,
        "delta_e": 0.75,
        "eta1": -0.05,
        "eta3": -0.1,
        "eta_dot2": -0.004,
        "1": 0.06,
    },
    "C_D": {
        "Ma": 0.02,
        "alpha": 0.2,
        "delta_e": 0.03,
        "eta1": 0.0025,
        "eta3": 0.005,
        "Ma*alpha": -0.024,
        "Ma*delta_e": -0.0038,
        "alpha*delta_e": 2.0,
        "alpha^2": 7.7,
        "delta_e^2": 0.95,
        "1": 0.01,
    },
    "C_T": {
        "Ma": 0.006,
        "alpha": -0.4,
        "phi": 0.07,
        "alpha^3*phi": 0.8,
        "alpha^2*phi": 0.1,
        "alpha*phi": 0.15,
        "Ma*phi": 0.005,
        "eta1": 0.13,
        "eta2": -0.9,
        "eta3": 0.12,
        "1": -0.04,
    },
    "C_M": {
        "Ma": 0.005,
        "alpha": 0.31,
        "delta_e": -0.25,
        "eta1": -0.003,
        "eta_dot2": -0.0012,
        "eta_dot3": -0.0009,
        "1": 0.009,
    },
    "C_N1": {
        "Ma": -0.0003,
        "alpha": -0.45,
        "delta_e": -0.15,
        "eta1": 0.004,
        "eta2": 0.001,
        "eta3": 0.0087,
        "1": -0.0027,
    },
    "C_N2": {
        "Ma": -0.0006,
        "alpha": -0.12,
        "delta_e": -0.087,
        "eta1": 0.0009,
        "eta2": -0.0012,
        "eta3": 0.0021,
        "1": 0.0015,
    },
    "C_N3": {
        "Ma": 0.0005,
        "alpha": -0.14,
        "delta_e": -0.053,
        "eta1": 0.0009,
        "eta2": 0.0003,
        "eta3": 0.002,
        "1": -0.0044,
    },
}


def _poly(cf, v):
    out = 0.0
    for term, c in cf.items():
        val = 1.0
        if term != "1":
            for fac in term.split("*"):
                name, _, k = fac.partition("^")
                val = val * v[name] ** int(k or 1)
        out = out + c * val
    return out


class ToyModel(AbstractModel):
    """Analytic flexible toy model (n_modes = 3) with planted eq. 30 coefficients."""

    n_modes = 3
    scale: jax.Array = eqx.field(default_factory=lambda: np.asarray(1.0))

    @property
    def mass(self):
        return jnp.asarray(300.0)

    @property
    def Iyy(self):
        return jnp.asarray(5e5)

    @property
    def g(self):
        return jnp.asarray(32.174)

    @property
    def omega(self):
        return jnp.asarray([19.7437, 47.7851, 94.8203])

    @property
    def zeta(self):
        return jnp.asarray([0.02, 0.02, 0.02])

    def speed_of_sound(self, h):
        return 980.95 + 1e-3 * (h - H0)

    def density(self, h):
        return RHO0 * jnp.exp(-(h - H0) / HS)

    def forces(self, V, h, alpha, Q, eta, eta_dot, delta_e, phi):
        v = {
            "Ma": V / self.speed_of_sound(h),
            "alpha": alpha,
            "delta_e": delta_e,
            "phi": phi,
            "eta1": eta[0],
            "eta2": eta[1],
            "eta3": eta[2],
            "eta_dot1": eta_dot[0],
            "eta_dot2": eta_dot[1],
            "eta_dot3": eta_dot[2],
        }
        qS = 0.5 * self.density(h) * V**2 * S * self.scale
        C = {k: _poly(cf, v) for k, cf in PLANTED.items()}
        T = qS * C["C_T"]
        bad = phi > PHI_CHOKE
        nan = lambda x: jnp.where(bad, jnp.nan, x)
        return Forces(
            L=nan(qS * C["C_L"]),
            D=nan(qS * C["C_D"]),
            T=nan(T),
            M=nan(ZT * T + qS * CBAR * C["C_M"]),
            N=nan(jnp.stack([qS * C["C_N1"], qS * C["C_N2"], qS * C["C_N3"]])),
            regime=jnp.where(bad, int(Regime.THERMAL_CHOKING), 0).astype(jnp.int32),
        )
