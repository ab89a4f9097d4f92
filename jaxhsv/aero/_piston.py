"""Unsteady flexible effects by first-order (linear) piston theory (paper eqs. 9-13,
docs/contract.md §6.2).

Derivation (docs/model.md): a surface point at station xi, offset d = zeta - z_beam from the
beam's neutral axis, moves with the Euler-Bernoulli kinematics of w = sum phi_i eta_i (positive
down): velocity (geometry frame) (-d w_dot', w_dot), i.e. body axes (x fwd, z down)
v = (d * sum phi_i' eta_dot_i, sum phi_i eta_dot_i)  -- the slope-rate term of eq. 13 is the
rotation rate times the offset r = d k (r measured from the neutral axis; measured from the nose
as printed it would double-count the translation). Eq. 12: dF = -(P_i + rho_i a_i v.n) dA n with
n the outward normal, so the pressure increment is dp = rho_i a_i (v . n) (surface moving into
the fluid compresses it), with the local post-shock/expansion rho_i, a_i.
"""

import jax.numpy as jnp


def surface_velocity(w_dot, slope_rate, offset, x, z, Q=None):
    """Body-axis velocity (..., 2) [ft/s] of surface points from the structural motion.

    Args:
        w_dot: deflection rate sum phi_i eta_dot_i at the points [ft/s] (positive down).
        slope_rate: sum phi_i' eta_dot_i [rad/s].
        offset: d = zeta - z_beam, offset of the point below the beam axis [ft].
        x, z: body-axis position relative to the CG [ft] (used only with ``Q``).
        Q: pitch rate [rad/s] for the optional rigid-rate term Q x r (None: off,
            docs/contract.md §6.2).

    Returns:
        (..., 2) array (v_x, v_z).

    Source: paper eqs. 9, 10, 13 (our reading, module docstring).
    """
    vx = offset * slope_rate
    vz = w_dot
    if Q is not None:
        vx = vx + Q * z
        vz = vz - Q * x
    return jnp.stack([vx, vz], axis=-1)


def piston_increment(rho, a, v, normal):
    """Linear piston-theory pressure increment dp = rho a (v . n) [psf] (paper eq. 12).

    Args:
        rho: local density behind the wave [slug/ft^3]. a: local speed of sound [ft/s].
        v: surface velocity (..., 2) in body axes [ft/s]. normal: outward normal (..., 2).

    Returns:
        dp [psf], positive where the surface moves into the flow.
    """
    vn = v[..., 0] * normal[..., 0] + v[..., 1] * normal[..., 1]  # no size-2 reduction kernel
    return rho * a * vn
