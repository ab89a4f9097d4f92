"""Design sensitivities (jaxhsv.analysis.sensitivity, `jaxhsv sensitivity`) against central
differences of re-solved trims, linearisations and eigenproblems."""

import json
import subprocess
import sys

import equinox as eqx
import numpy as np
import pytest

from jaxhsv.analysis import classify_modes, linearize, poles, sensitivity, transmission_zeros, trim
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.models.parker import ParkerCOM
from jaxhsv.units import RAD
from jaxhsv.vehicle import calibrated_vehicle


COND = {"mach": 8.0, "altitude": 85000.0}
WRT = ("x_cg", "m", "beam.ei")


@pytest.fixture(scope="module")
def sens(fpm_model):
    return sensitivity(fpm_model, WRT, **COND)


def _outputs(vehicle):
    """Every output of ``sensitivity`` recomputed from scratch for one vehicle."""
    m = PhysicsModel(vehicle)
    tr = trim(m, **COND, throw=True)
    ss = linearize(m, tr)
    by = {md.name: md for md in classify_modes(ss)}
    out = {"alpha_deg": float(tr.alpha) * RAD, "delta_e_deg": float(tr.delta_e) * RAD,
           "phi": float(tr.phi)}
    out.update({f"eta{i + 1}": float(tr.eta[i]) for i in range(3)})
    out["short_period_unstable"] = max(e.real for e in by["short_period"].eigenvalues)
    out["phugoid_real"] = max(e.real for e in by["phugoid"].eigenvalues)
    for j in (1, 2, 3):
        out[f"flex{j}_frequency"] = by[f"flex{j}"].frequency
        out[f"flex{j}_damping"] = by[f"flex{j}"].damping
    out["zero_delta_e_V"] = float(np.max(transmission_zeros(ss, "delta_e", "V").real))
    out["_poles"] = poles(ss)
    return out


def _moved(path, value):
    veh = calibrated_vehicle()
    parts = path.split(".")

    def where(v):
        for p in parts:
            v = getattr(v, p)
        return v

    return eqx.tree_at(where, veh, np.asarray(value, float))


@pytest.mark.parametrize("j", range(len(WRT)))
def test_derivatives_equal_central_differences_of_resolved_trims(sens, j):
    name = WRT[j]
    x0 = _value(name)
    h = 1e-5 * abs(x0)
    up, dn = _outputs(_moved(name, x0 + h)), _outputs(_moved(name, x0 - h))
    for key, d in sens.derivatives.items():
        fd = (up[key] - dn[key]) / (2 * h)
        # Relative to the output's own size per unit relative change of the parameter, so a
        # derivative that is structurally tiny is compared at the scale that matters.
        scale = max(abs(sens.values[key]), 1e-12) / abs(x0)
        assert abs(d[j] - fd) <= 2e-5 * max(abs(fd), 1e-3 * scale), (key, name, d[j], fd)
    # The short-period root and the RHP zero really move (not a comparison of zeros).
    assert abs(sens.derivatives["short_period_unstable"][j]) * abs(x0) > 1e-4
    # Every pole's derivative (sorted as `poles`).
    dp = (up["_poles"] - dn["_poles"]) / (2 * h)
    np.testing.assert_allclose(sens.dpoles[:, j], dp, rtol=1e-4,
                               atol=1e-5 * np.max(np.abs(dp)))


def _value(name):
    v = calibrated_vehicle()
    for p in name.split("."):
        v = getattr(v, p)
    return float(np.asarray(v))


def test_values_are_the_trim_and_its_modes(sens):
    ref = _outputs(calibrated_vehicle())
    for key, v in sens.values.items():
        assert v == pytest.approx(ref[key], rel=1e-9, abs=1e-12), key
    assert sens.values["short_period_unstable"] > 0  # the unstable short period
    assert sens.values["zero_delta_e_V"] > 0  # the non-minimum-phase zero
    np.testing.assert_allclose(sens.poles, ref["_poles"], rtol=1e-10)
    assert sens.dA.shape == (3, 11, 11) and sens.dB.shape == (3, 11, 2)


def test_aliases_name_the_same_parameter(fpm_model):
    """The paper's symbol tau_2 (an alias of the lower forebody angle tau_1L) differentiates
    the same parameter."""
    a = sensitivity(fpm_model, ["tau_2"], **COND)
    b = sensitivity(fpm_model, ["tau_1L"], **COND)
    assert a.wrt == ("tau_2",)
    for key, d in b.derivatives.items():
        np.testing.assert_array_equal(a.derivatives[key], d)
    assert abs(b.derivatives["alpha_deg"][0]) > 0


def test_bad_requests_name_their_cause(fpm_model):
    m = fpm_model
    with pytest.raises(ValueError, match="did you mean x_cg"):
        sensitivity(m, ["x_cgg"], **COND)
    with pytest.raises(ValueError, match=r"zeta\[0\]"):
        sensitivity(m, ["zeta"], **COND)
    with pytest.raises(ValueError, match="index 7"):
        sensitivity(m, ["zeta[7]"], **COND)
    with pytest.raises(ValueError, match="at least one"):
        sensitivity(m, [], **COND)
    with pytest.raises(ValueError, match="physics-based model"):
        sensitivity(ParkerCOM(), ["x_cg"], **COND)


def _strict(text):
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def test_cli_json_is_strict_and_equals_the_api(sens, tmp_path):
    cmd = [sys.executable, "-m", "jaxhsv", "sensitivity", "--model", "fpm", "--mach", "8",
           "--altitude-ft", "85000", "--wrt", "x_cg", "--wrt", "m", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = _strict(proc.stdout)
    assert out["wrt"] == ["x_cg", "m"]
    assert set(out["outputs"]) >= {"alpha_deg", "delta_e_deg", "phi", "short_period_unstable",
                                   "phugoid_real", "zero_delta_e_V"}
    for key in ("short_period_unstable", "alpha_deg", "zero_delta_e_V"):
        assert out["outputs"][key]["x_cg"] == pytest.approx(sens.derivatives[key][0], rel=1e-8)
        assert out["outputs"][key]["m"] == pytest.approx(sens.derivatives[key][1], rel=1e-8)
    assert out["trim"]["converged"] is True


@pytest.mark.parametrize("argv, needle", [
    (["--wrt", "nope"], "not a differentiable vehicle parameter"),
    (["--wrt", "x_cg", "--wrt", "x_cg"], "twice"),
    (["--model", "parker-com", "--wrt", "x_cg"], "--model fpm"),
])
def test_cli_bad_input_is_one_line(argv, needle):
    cmd = [sys.executable, "-m", "jaxhsv", "sensitivity", *argv]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


# --- A researcher's own program: jit / jacfwd / grad through trim -> linearize -> eig ---------

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from jaxhsv.analysis._trim import trimmed_with  # noqa: E402


def _parker_max_re(cm_a, model=None):
    m0 = ParkerCOM()
    m = eqx.tree_at(lambda p: p.CM_a, m0, cm_a)
    tr = trim(m, velocity=7702.0808, altitude=85000.0)
    ss = linearize(m if model is None else model, tr)
    return jnp.max(jnp.linalg.eigvals(ss.A).real)


def test_linearize_of_the_same_model_reuses_the_trims_linearisation():
    seen = {}

    def f(cm_a):
        m = eqx.tree_at(lambda p: p.CM_a, ParkerCOM(), cm_a)
        tr = trim(m, velocity=7702.0808, altitude=85000.0)
        other = eqx.tree_at(lambda p: p.CM_a, ParkerCOM(), cm_a + 0.0)
        seen["same"] = trimmed_with(tr, m)
        seen["other"] = trimmed_with(tr, other)
        seen["reused"] = linearize(m, tr).A is tr.A
        seen["recomputed"] = linearize(other, tr).A is not tr.A
        return linearize(m, tr).A

    A = jax.jit(f)(jnp.asarray(float(ParkerCOM().CM_a)))
    assert seen == {"same": True, "other": False, "reused": True, "recomputed": True}
    m = ParkerCOM()
    ref = linearize(m, trim(m, velocity=7702.0808, altitude=85000.0)).A
    np.testing.assert_allclose(A, ref, rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(ref))))


@pytest.mark.parametrize("mode", ["jacfwd", "grad"])
def test_derivative_of_a_composed_program_equals_central_differences(mode):
    c0 = float(ParkerCOM().CM_a)
    d = jax.jit(getattr(jax, mode)(_parker_max_re))(jnp.asarray(c0))
    h = 1e-6 * abs(c0)
    fd = (float(_parker_max_re(c0 + h)) - float(_parker_max_re(c0 - h))) / (2 * h)
    assert float(d) == pytest.approx(fd, rel=1e-6)
    assert abs(fd) > 1e-3


@pytest.mark.slow
def test_fpm_composed_jacfwd_equals_sensitivity(sens):
    veh0 = calibrated_vehicle()

    def f(x_cg):
        m = PhysicsModel(eqx.tree_at(lambda v: v.x_cg, veh0, x_cg))
        tr = trim(m, **COND)
        return jnp.max(jnp.linalg.eigvals(linearize(m, tr).A).real)

    d = jax.jit(jax.jacfwd(f))(jnp.asarray(float(veh0.x_cg)))
    assert float(d) == pytest.approx(sens.derivatives["short_period_unstable"][0], rel=1e-8)
