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

**The vehicle they describe.** They were frozen with the calibration of that time (``FROZEN``
below), whose structure carried 300 slug/ft while the rigid body carried m = 319.59 slug/ft.
The structure's total mass is now the vehicle's m (docs/vehicle.md, "Mass"), so that vehicle
cannot be built any more; an exactly equivalent one can. Its beam has the same shapes with
mass *and* stiffness both scaled by K = m / 300 (the mass by the tie, the stiffness here), which
leaves every frequency and mode shape as it was and scales the mass-normalised modes by
1/sqrt(K). The same physical state then has eta and eta_dot times sqrt(K), and the generalised
forces N are 1/sqrt(K) times the frozen ones; every other number (forces, moments, deflection
angles, surface and engine states) is the frozen one. The tests below compare through exactly
that change of coordinates (``S = sqrt(K)``), so they still check the model to rounding, and
they check that tying the masses changed nothing in the forces but the modal normalisation.

The change of coordinates holds for every point evaluation, not for a trim: the equivalent
structure is K times stiffer, so under the same loads it deflects 1/K as much (eta = N /
omega^2), and the frozen trim (a 300 slug/ft structure under a 319.59 slug/ft rigid body)
belongs to a vehicle that no longer exists. The Table 7 trim and A, B there are therefore
frozen again, from the tied code at the current calibration, in
``tests/data/golden_fpm_trim.npz`` (``scripts/freeze_golden.py --trim-only``): a regression
golden of today's numbers, whose physics is checked in tests/models/test_fpm_trim.py and
tests/analysis.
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
TRIM = np.load(DATA / "golden_fpm_trim.npz")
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

#: The trim calibration the goldens were frozen with: jaxhsv/vehicle/calibrated_vehicle.json at
#: commit 9070b43 (the beam: calibrated_beam(), unchanged since), whose structure carried
#: ``FROZEN_BEAM_MASS`` slug/ft.
FROZEN = {
    "m": 319.5916865201444,
    "x_cg": 59.199855511274656,
    "z_cg": 1.0004563327900375,
    "c_e": 16.24122648334213,
    "x_hinge": 84.36779190122598,
    "eta_c": 0.6593302572202786,
    "T_wall": 1743.0200451719854,
}
FROZEN_BEAM_MASS = 300.0
K = FROZEN["m"] / FROZEN_BEAM_MASS
S = float(np.sqrt(K))  # our eta per frozen eta (module docstring)


def golden_vehicle():
    """The vehicle equivalent to the frozen one (module docstring): FROZEN, with the beam's
    stiffness scaled by K as the tie scales its mass."""
    from jaxhsv.structure import calibrated_beam
    from jaxhsv.vehicle import apply_overrides, make_vehicle

    base = make_vehicle(calibrated_beam())
    return apply_overrides(base, {**FROZEN, "beam.ei": float(base.beam.ei) * K})


@pytest.fixture(scope="module")
def golden_model():
    from jaxhsv.models.fpm import PhysicsModel

    return PhysicsModel(golden_vehicle())


def golden_inputs(g=OLD):
    """The frozen input points in our coordinates (eta, eta_dot times S)."""
    return tuple(jnp.asarray(g[f"in_{k}"]) * (S if k in ("eta", "eta_dot") else 1.0)
                 for k in INPUTS)


@pytest.fixture(scope="module")
def forces(golden_model):
    fn = jax.jit(jax.vmap(
        lambda V, h, a, Q, e, ed, d, p: golden_model.forces(V, h, a, Q, e, ed, d, p)))
    return fn(*golden_inputs())


def _outputs(f):
    """The frozen file's quantities, in the frozen coordinates (N times S)."""
    out = {f"f_{k}": getattr(f, k) for k in ("L", "D", "T", "M")}
    out["f_N"] = f.N * S
    out.update({f"x_{k}": v for k, v in f.extras.items()})
    return out


def test_golden_vehicle_is_the_frozen_one_rescaled(golden_model):
    """Same frequencies as the frozen structure (300 slug/ft, unscaled stiffness), modes
    1/sqrt(K) of its modes, total mass m."""
    from jaxhsv.structure import calibrated_beam, modes, total_mass

    frozen = modes(calibrated_beam(), 3)
    ours = golden_model.modes
    np.testing.assert_allclose(np.asarray(ours.omega), np.asarray(frozen.omega), rtol=1e-11)
    np.testing.assert_allclose(np.asarray(ours.Phi1) * S, np.asarray(frozen.Phi1), rtol=1e-10)
    np.testing.assert_allclose(np.asarray(ours.Phi2) * S, np.asarray(frozen.Phi2), rtol=1e-10)
    assert float(total_mass(golden_model.vehicle.structure)) == pytest.approx(FROZEN["m"],
                                                                              rel=1e-13)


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
    """Against ``golden_fpm_trim.npz`` (module docstring: the trim is not a point evaluation, so
    it cannot be carried over from the frozen vehicle; frozen again with the masses tied)."""
    tr = table7_trim
    assert rel_err(tr.unknowns, TRIM["trim_unknowns"]) <= RTOL
    ss = linearize(fpm_model, tr)
    for k in ("A", "B"):
        new, ref = np.asarray(getattr(ss, k)), TRIM[k]
        # entrywise, relative to the entry or to 1e-6 of its row/column scale
        row = np.max(np.abs(ref), axis=1, keepdims=True)
        col = np.max(np.abs(ref), axis=0, keepdims=True)
        floor = 1e-6 * np.sqrt(row * col) + 1e-300
        assert np.max(np.abs(new - ref) / np.maximum(np.abs(ref), floor)) <= RTOL, k
        # the trim's own last-iteration Jacobians are the same numbers
        np.testing.assert_allclose(np.asarray(getattr(tr, k)), new, rtol=1e-12, atol=0)


def test_database_matches_golden(golden_model):
    import dataclasses

    from jaxhsv import Regime
    from jaxhsv.data import design as dsg
    from jaxhsv.data.generate import generate
    from jaxhsv.models.fpm import TABLE1

    # the golden file was frozen with the Table 1 eta numbers as printed (eta="paper"), which
    # are the frozen coordinates: ours are S times them
    design = dsg.table1(method="halton", seed=7, eta="paper")
    design = dataclasses.replace(design, variables=tuple(
        dsg.Variable(v.name, v.lo * S, v.hi * S) if v.name.startswith("eta") else v
        for v in design.variables))
    db = generate(golden_model, design, 64, chunk_size=64)
    for k, v in db.arrays.items():
        if k == "regime":
            # The Table 1 flag compares eta, eta_dot with the printed numbers, so in our
            # coordinates it moves with them: every other bit is the frozen one, and that bit is
            # set exactly where a sampled value lies outside the printed box.
            table1 = int(Regime.OUT_OF_TABLE1_RANGE)
            np.testing.assert_array_equal(np.asarray(v) & ~table1, REFINED["db_regime"] & ~table1)
            outside = np.zeros(len(v), bool)
            for name, (lo, hi) in TABLE1.items():
                if name in ("eta", "eta_dot"):
                    for i in range(3):
                        x = np.asarray(db.arrays[f"{name}{i + 1}"])
                        outside |= (x < lo[i]) | (x > hi[i])
                elif name in db.arrays:
                    x = np.asarray(db.arrays[name])
                    outside |= (x < lo) | (x > hi)
            np.testing.assert_array_equal((np.asarray(v) & table1) != 0, outside)
            assert outside.any()  # the flag does move: the check above is not vacuous
            continue
        scale = S if k.startswith("eta") else 1 / S if k.startswith(("N", "C_N")) else 1.0
        assert rel_err(np.asarray(v) / scale, REFINED[f"db_{k}"]) <= RTOL, k


_DEFAULT_LEVEL_SCRIPT = r"""
import json, os, sys
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp, numpy as np
sys.path[:0] = [{here!r}, {tests!r}]
from test_fpm_golden import REFINED, _outputs, golden_inputs, golden_vehicle, rel_err
from jaxhsv.models.fpm import PhysicsModel
model = PhysicsModel(golden_vehicle())
f = jax.jit(jax.vmap(model.forces))(*golden_inputs(REFINED))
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
