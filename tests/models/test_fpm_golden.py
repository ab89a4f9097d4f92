"""Golden outputs of the physics-based model (restructured code must not change the results).

``tests/data/golden_fpm.npz`` was written by ``scripts/freeze_golden.py`` with the code *before*
the restructuring (commit 9070b43): forces, moment, N, the regime codes and every extra at 116
points (64 random over the Table 1 ranges with eta, eta_dot non-zero, the rest next to the
shock/expansion switches of the upper surface, nacelle and elevator faces, thermal choking,
elevator shock detachment and the low-Mach detached/unstart cases), the Table 7 trim, A and B
there, and a 64-sample database.

``tests/data/golden_fpm_cheb96.npz`` is the same script on the same old code with one change:
its mode-shape table refined from 48 to 96 Chebyshev terms. The restructured model evaluates the
modes at the fixed panel nodes exactly (once per vehicle) and on the aftbody from a 32-term table
of that segment alone; the old 48-term table over the whole body had an error of ~1e-9 of the
mode slopes, which is visible (up to ~4e-7 relative) in the unsteady piston forces and in N. The
refined old rule converges to the new values (agreement ~1e-12): the difference is the old
table's own truncation error, not a change of the model.

These are regression goldens (labelled as such); the physics is checked independently in
test_fpm.py, test_propulsion.py and the gas tests.
"""

import json
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import DATA, TESTS

from jaxhsv.analysis import linearize


OLD = np.load(DATA / "golden_fpm.npz")
REFINED = np.load(DATA / "golden_fpm_cheb96.npz")
INPUTS = ("V", "h", "alpha", "Q", "eta", "eta_dot", "delta_e", "phi")
RTOL = 1e-10  # restructuring and kernel changes may move results by rounding only

# Quantities that carry the old 48-term mode table's truncation error (module docstring).
TABLE_SENSITIVE = {"f_N", "x_Fx_unsteady", "x_Fz_unsteady", "x_M_unsteady"}


def rel_err(new, old):
    """Max |new - old| / max(|old|, 1e-3 max|old|) over finite entries; the NaN patterns must
    be equal (the floor keeps entries that are zero by construction from dominating)."""
    new, old = np.asarray(new, float), np.asarray(old, float)
    assert new.shape == old.shape
    assert np.array_equal(np.isnan(new), np.isnan(old)), "NaN pattern differs"
    ok = ~np.isnan(old)
    if not ok.any():
        return 0.0
    scale = np.max(np.abs(old[ok]))
    d = np.abs(new[ok] - old[ok]) / np.maximum(np.abs(old[ok]), 1e-3 * scale + 1e-300)
    return float(np.max(d))


pytestmark = pytest.mark.xdist_group("fpm_golden")  # module fixtures built once (--dist loadgroup)


@pytest.fixture(scope="module")
def forces(fpm_model):
    fn = jax.jit(jax.vmap(
        lambda V, h, a, Q, e, ed, d, p: fpm_model.forces(V, h, a, Q, e, ed, d, p)))
    return fn(*(jnp.asarray(OLD[f"in_{k}"]) for k in INPUTS))


def _outputs(f):
    out = {f"f_{k}": getattr(f, k) for k in ("L", "D", "T", "M", "N")}
    out.update({f"x_{k}": v for k, v in f.extras.items()})
    return out


def test_golden_inputs_are_the_same_points():
    for k in INPUTS:
        np.testing.assert_array_equal(OLD[f"in_{k}"], REFINED[f"in_{k}"])


def test_regime_codes_unchanged(forces):
    np.testing.assert_array_equal(np.asarray(forces.regime), OLD["f_regime"])
    # the golden set really covers the regime switches it claims to
    flags = set(np.unique(OLD["f_regime"]).tolist())
    assert {258, 264, 274} <= flags  # detached, choking, unstart (+ out-of-Table-1 bit)


def test_forces_match_refined_golden(forces):
    errs = {k: rel_err(v, REFINED[k]) for k, v in _outputs(forces).items()}
    bad = {k: e for k, e in errs.items() if not e <= RTOL}
    assert not bad, bad


def test_forces_match_original_golden(forces):
    """Everything but the table-sensitive quantities matches the unmodified old code to 1e-10;
    those differ from it by the old table's error, as the refined old code does."""
    for k, v in _outputs(forces).items():
        e = rel_err(v, OLD[k])
        if k in TABLE_SENSITIVE:
            e_old_rule = rel_err(REFINED[k], OLD[k])
            assert e <= 1e-6 and e == pytest.approx(e_old_rule, rel=0.05, abs=1e-11), (k, e)
        else:
            assert e <= RTOL, (k, e)


def test_table7_trim_and_jacobians_match_golden(fpm_model, table7_trim):
    tr = table7_trim
    assert rel_err(tr.unknowns, REFINED["trim_unknowns"]) <= RTOL
    ss = linearize(fpm_model, tr)
    for k in ("A", "B"):
        new, ref = np.asarray(getattr(ss, k)), REFINED[k]
        # entrywise, relative to the entry or to 1e-6 of its row/column scale
        row = np.max(np.abs(ref), axis=1, keepdims=True)
        col = np.max(np.abs(ref), axis=0, keepdims=True)
        floor = 1e-6 * np.sqrt(row * col) + 1e-300
        assert np.max(np.abs(new - ref) / np.maximum(np.abs(ref), floor)) <= RTOL, k
        # the trim's own last-iteration Jacobians are the same numbers
        np.testing.assert_allclose(np.asarray(getattr(tr, k)), new, rtol=1e-12, atol=0)


def test_database_matches_golden(fpm_model):
    from jaxhsv.data import design as dsg
    from jaxhsv.data.generate import generate

    # the golden file was frozen with the Table 1 eta numbers as printed (eta="paper")
    design = dsg.table1(method="halton", seed=7, eta="paper")
    db = generate(fpm_model, design, 64, chunk_size=64)
    for k, v in db.arrays.items():
        if k == "regime":
            np.testing.assert_array_equal(v, REFINED["db_regime"])
        else:
            assert rel_err(v, REFINED[f"db_{k}"]) <= RTOL, k


_DEFAULT_LEVEL_SCRIPT = r"""
import json, os, sys
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp, numpy as np
sys.path[:0] = [{here!r}, {tests!r}]
from test_fpm_golden import INPUTS, REFINED, _outputs, rel_err
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.vehicle import calibrated_vehicle
model = PhysicsModel(calibrated_vehicle())
f = jax.jit(jax.vmap(model.forces))(*(jnp.asarray(REFINED[f"in_{{k}}"]) for k in INPUTS))
errs = {{k: rel_err(v, REFINED[k]) for k, v in _outputs(f).items()}}
same_regime = bool(np.array_equal(np.asarray(f.regime), REFINED["f_regime"]))
print(json.dumps({{"flags": os.environ.get("XLA_FLAGS", ""), "worst": max(errs.values()),
                  "same_regime": same_regime}}))
"""


def test_golden_at_default_optimisation_level():
    """The suite compiles at LLVM O0 with the classic kernel emitter (tests/conftest.py); here
    the vmapped forces at the golden points are compiled with XLA's defaults (the library's
    choice for vmapped work) in a subprocess and match the goldens too."""
    env = dict(os.environ, JAX_ENABLE_X64="1", JAXHSV_CACHE_DIR="off")
    env["XLA_FLAGS"] = " ".join(
        f for f in env.get("XLA_FLAGS", "").split()
        if "xla_backend_optimization_level" not in f and "xla_cpu_use_fusion_emitters" not in f
    )
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    script = _DEFAULT_LEVEL_SCRIPT.format(here=os.path.dirname(os.path.abspath(__file__)),
                                         tests=str(TESTS))
    p = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600
    )
    assert p.returncode == 0, p.stderr[-2000:]
    res = json.loads(p.stdout.strip().splitlines()[-1])
    assert "xla_backend_optimization_level" not in res["flags"]
    assert "xla_cpu_use_fusion_emitters" not in res["flags"]
    assert res["same_regime"]
    assert res["worst"] <= RTOL, res


def test_breakdown_attributes_are_the_golden_extras(forces):
    """The typed breakdown holds every quantity of the golden file, under the file's names in
    its string view, and the named accessors read the same arrays."""
    assert set(forces.extras) == {k[2:] for k in OLD.files if k.startswith("x_")}
    with pytest.raises(TypeError):
        forces.extras["Fx"] = 0.0  # the view is read-only
    bd = forces.breakdown
    names = ("upper", "forebody", "nacelle", "aftbody", "elevator")
    for i, s in enumerate(names):
        for c in ("rigid", "unsteady", "viscous"):
            one = getattr(bd.loads(c), s)
            for k in ("Fx", "Fz", "M"):
                assert rel_err(getattr(one, k), REFINED[f"x_{k}_{c}"][:, i]) <= 1e-8, (c, s, k)
    total = sum(np.asarray(bd.loads(c).total.Fx) for c in ("rigid", "unsteady", "viscous"))
    assert rel_err(total, REFINED["x_Fx"]) <= 1e-8
    assert rel_err(bd.engine.stations.p, REFINED["x_engine_station_p"]) <= RTOL
    assert rel_err(bd.freestream.mach, REFINED["x_mach"]) <= RTOL
    with pytest.raises(ValueError, match="surface"):
        bd.rigid.surface("wing")
