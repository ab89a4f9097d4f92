"""Vehicle pytree, derived geometry, validation and overrides (docs/contract.md §4, §7)."""

import json
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxhsv import units
from jaxhsv.vehicle import (
    TAU_2_QUOTED_DEG,
    Vehicle,
    apply_overrides,
    calibrated_vehicle,
    canonical,
    geometry,
    literature_vehicle,
    validate,
)


@pytest.fixture(scope="module")
def veh():
    return literature_vehicle()


def test_closure_angle_matches_spec(veh):
    # docs/contract.md §4: closure of upper surface, forebody and aftbody gives 14.41 deg (quoted
    # 14.342 deg). Independent arithmetic: atan((47 tan 6.2 + 100 tan 3)/33) - 3 deg.
    expected = math.degrees(math.atan((47 * math.tan(math.radians(6.2))
                                       + 100 * math.tan(math.radians(3))) / 33)) - 3
    g = geometry(veh)
    assert float(g.tau_2) / units.DEG == pytest.approx(expected, rel=1e-12)
    assert round(float(g.tau_2) / units.DEG, 2) == 14.41
    assert abs(float(g.tau_2) / units.DEG - TAU_2_QUOTED_DEG) < 0.1


def test_outline_closes_and_lengths(veh):
    g = geometry(veh)
    pts = np.asarray(g.outline_geo)
    assert pts[0].tolist() == [0.0, 0.0]
    assert pts[-1][0] == pytest.approx(100.0)
    # panel lengths: forebody = L_f / cos(tau_1L), upper = L / cos(tau_1U)
    S = g.surfaces
    assert float(S["forebody"]["length"]) == pytest.approx(47 / math.cos(6.2 * units.DEG))
    assert float(S["upper"]["length"]) == pytest.approx(100 / math.cos(3 * units.DEG))
    # aftbody end points are the nozzle-exit top and the tail
    np.testing.assert_allclose(S["aftbody"]["start"], pts[4])
    np.testing.assert_allclose(S["aftbody"]["end"], pts[5])


def test_normals_outward_and_unit(veh):
    S = geometry(veh).surfaces
    for _k, sf in S.items():
        n, t = np.asarray(sf["normal"]), np.asarray(sf["tangent"])
        assert np.linalg.norm(n) == pytest.approx(1.0)
        assert abs(n @ t) < 1e-12
    # body axes x fwd, z down: upper faces up (z < 0), lower forebody down-forward,
    # nacelle down, aftbody down-aft.
    assert S["upper"]["normal"][1] < 0 and S["upper"]["normal"][0] > 0
    assert S["forebody"]["normal"][1] > 0 and S["forebody"]["normal"][0] > 0
    # nacelle floor descends aft from the cowl lip (h_i) to the nozzle exit (A_d A_n h_i)
    eps_n = math.atan((1.5 - 1.0) * 3.5 / 20.0)
    np.testing.assert_allclose(S["nacelle"]["normal"], [math.sin(eps_n), math.cos(eps_n)],
                               rtol=1e-12)
    assert S["aftbody"]["normal"][1] > 0 and S["aftbody"]["normal"][0] < 0


def _bad(veh, **kw):
    for k, v in kw.items():
        veh = eqx.tree_at(lambda x, k=k: getattr(x, k), veh, jnp.asarray(v, float))
    return veh


@pytest.mark.parametrize("field,value,match", [
    ("L_f", -1.0, "L_f"),
    ("m", 0.0, "m="),
    ("Iyy", -5.0, "Iyy"),
    ("x_cg", 150.0, "CG"),
    ("z_cg", -20.0, "CG"),
    ("L_a", 30.0, "does not close"),
    ("eta_c", 1.5, "eta_c"),
    ("tau_1U", -0.01, "tau_1U"),
])
def test_invalid_vehicle_raises(veh, field, value, match):
    with pytest.raises(ValueError, match=match):
        validate(_bad(veh, **{field: value}))


def test_invalid_beam_stiffness_raises(veh):
    bad = eqx.tree_at(lambda v: v.beam.ei, veh, -veh.beam.ei)
    with pytest.raises(ValueError, match="ei"):
        validate(bad)


def test_constructor_validates(veh):
    kw = {f: getattr(veh, f) for f in veh.__dataclass_fields__ if f not in ("beam", "options")}
    kw["m"] = jnp.asarray(-1.0)
    with pytest.raises(ValueError, match="m="):
        Vehicle(beam=veh.beam, **kw)


def test_construction_under_jit_is_not_checked(veh):
    # __check_init__ must not break tracing: build a vehicle from traced fields.
    @jax.jit
    def f(x):
        kw = {k: getattr(veh, k) for k in veh.__dataclass_fields__ if k not in ("beam",
                                                                                "options")}
        kw["x_cg"] = x
        v = Vehicle(beam=veh.beam, options=veh.options, **kw)
        return geometry(v).surfaces["forebody"]["centroid"][0]

    assert float(f(55.0)) == pytest.approx(55.0 - 23.5)  # centroid of the forebody at 23.5 ft


def test_grad_wrt_whole_vehicle(veh):
    def scalar(v):
        g = geometry(v)
        c = g.surfaces["aftbody"]["centroid"]
        return g.tau_2 * 10 + jnp.sum(c ** 2) + v.m * 1e-3 + g.z_thrust

    grads = eqx.filter_grad(scalar)(veh)
    leaves = jax.tree_util.tree_leaves(eqx.filter(grads, eqx.is_inexact_array))
    assert all(np.all(np.isfinite(np.asarray(x))) for x in leaves)
    # d tau_2 / d L_a by central difference
    h = 1e-5
    fd = (float(geometry(_bad(veh, L_a=33 + h, L=100 + h)).tau_2)
          - float(geometry(_bad(veh, L_a=33 - h, L=100 - h)).tau_2)) / (2 * h)
    g_la = jax.grad(lambda la: geometry(eqx.tree_at(lambda v: v.L_a, veh, la)).tau_2)(veh.L_a)
    assert float(g_la) == pytest.approx(fd, rel=1e-7)


def test_apply_overrides_and_json(tmp_path, veh):
    v2 = apply_overrides(veh, {"x_cg": 56.5, "zeta": [0.01, 0.02, 0.03]})
    assert float(v2.x_cg) == 56.5 and float(veh.x_cg) == 57.7
    np.testing.assert_allclose(v2.zeta, [0.01, 0.02, 0.03])
    with pytest.raises(ValueError, match="unknown"):
        apply_overrides(veh, {"nope": 1.0})
    with pytest.raises(ValueError, match="shape"):
        apply_overrides(veh, {"zeta": [1.0]})
    with pytest.raises(ValueError, match="CG"):
        apply_overrides(veh, {"x_cg": -5.0})
    p = tmp_path / "cal.json"
    p.write_text(json.dumps({"parameters": {"eta_c": 0.8, "T_wall": 2200.0},
                             "provenance": {"by": "test"}}))
    v3 = calibrated_vehicle(path=str(p))
    assert float(v3.eta_c) == pytest.approx(0.8) and float(v3.T_wall) == 2200.0
    with pytest.raises(FileNotFoundError, match="path="):  # an explicit path is never skipped
        calibrated_vehicle(path=str(tmp_path / "missing.json"))


def test_dtype_follows_default(veh):
    assert veh.m.dtype == jnp.float64  # tests run with x64 on


def test_plot_vehicle(tmp_path, veh):
    from jaxhsv.plotting.vehicle import plot_vehicle

    out = plot_vehicle(veh, tmp_path / "veh.png")
    assert out.exists() and out.stat().st_size > 1000


def test_canonical_makes_float_and_weak_leaves_strong_arrays(veh):
    """eqx.tree_at with a Python float (static to filter_jit) or a weakly typed array (a new
    abstract signature) would make every program of the model compile again."""
    v_float = eqx.tree_at(lambda v: v.x_cg, veh, 57.0)
    v_weak = eqx.tree_at(lambda v: v.z_cg, veh, jnp.asarray(1.5))
    assert isinstance(v_float.x_cg, float) and v_weak.z_cg.aval.weak_type  # the hazard is real
    for v, name, value in ((v_float, "x_cg", 57.0), (v_weak, "z_cg", 1.5)):
        c = canonical(v)
        leaf = getattr(c, name)
        assert isinstance(leaf, jax.Array) and not leaf.aval.weak_type
        assert leaf.dtype == veh.m.dtype and float(leaf) == value
        # the signature filter_jit sees equals the original vehicle's
        assert (jax.tree_util.tree_structure(eqx.partition(c, eqx.is_array)[1])
                == jax.tree_util.tree_structure(eqx.partition(veh, eqx.is_array)[1]))
        assert ([(x.shape, x.dtype, x.aval.weak_type) for x in jax.tree_util.tree_leaves(c)]
                == [(x.shape, x.dtype, x.aval.weak_type) for x in jax.tree_util.tree_leaves(veh)])
    assert canonical(veh) is veh  # nothing to change: the same object
