"""The flexible-coupling report step (jaxhsv/report/_flex.py) and the
shipped study files it reads.

Fast tests: the step runs from the shipped JSON alone (no model compiled) and its claims are
recomputed here from the raw numbers in those files. Slow tests: the files are reproducible --
the static aeroelastic solve of scripts/calibrate_deflections.py equals the full trim's Delta tau
for the shipped beam, a stored optimum re-evaluated from its stored beam gives its stored Delta tau
and eq. 27's frequencies, and the Figure 6 sweep equals the physics-based model's thrust.
"""

import importlib.util
import json
import os

import numpy as np
import pytest
from _helpers import ROOT

from jaxhsv import paper as _paper
from jaxhsv.report import _flex


class _Ctx:
    vehicle_name = "calibrated"
    cache = {}


def _load(path):
    with open(path) as f:
        return json.load(f)


def _script(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "scripts", name + ".py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_step_reads_shipped_files_only():
    sec = _flex.render_flex(_flex.step_flex(_Ctx()), _Ctx())
    assert sec.title.startswith("The flexible coupling")
    kinds = {b[0] for b in sec.blocks}
    assert {"h3", "text", "table"} <= kinds
    text = " ".join(b[1] for b in sec.blocks if b[0] == "text")
    assert "is missing" not in text, text  # every study file is shipped
    assert sec.rows and all(
        {"quantity", "paper", "jaxhsv", "note"} <= set(r) for r in sec.rows
    )


def test_reachable_set_claims_follow_from_the_study_file():
    study = _load(_flex.DEFLECTION_STUDY)
    res = _flex.deflection_study(study)
    _, rows = _flex.deflection_blocks(res)
    data = res.data()
    cases = list(study["cases"].values())
    assert len(cases) >= 10
    # every optimum holds eq. 27 and stays inside its bounds (the max/min bound is a penalty,
    # so it may overshoot slightly: 2 % allowed, measured <= 0.5 %). Exception: EI at R = 2,
    # which eq. 27 itself rules out (the frequency-only beam needs EI max/min 2.55; the final
    # polish holds the frequencies and leaves EI max/min at 2.0-2.5 there)
    for c in cases:
        np.testing.assert_allclose(c["omega"], _paper.OMEGA, rtol=1e-9)
        assert c["mass_max_over_min"] <= c["R"] * 1.02, c
        assert c["ei_max_over_min"] <= (c["R"] * 1.02 if c["R"] > 2 else 2.55), c
        assert c["point_mass_fraction"] <= c["P"] + 1e-9
    plaus = [c for c in cases if c["R"] <= 10 and c["P"] <= 0.7]
    best = min(c["static_dtau_deg"][0] for c in plaus)
    assert data["best_plausible"]["static_dtau_deg"][0] == best
    # the finding: the paper's Delta tau_1 is out of reach by a large factor
    assert abs(_paper.DELTA_TAU_DEG[0] / best) > 3
    row = rows[0]
    assert row["jaxhsv"] == best and row["paper"] == _paper.DELTA_TAU_DEG[0]
    # what it would need: fixed-load EI scale = (ours / paper) for the shipped shapes
    rq = study["required"]
    dt0 = rq["shipped_beam_static_dtau_deg"][0]
    assert rq["ei_scale_for_paper_dtau1_fixed_loads"] == pytest.approx(
        dt0 / _paper.DELTA_TAU_DEG[0], rel=1e-9
    )
    assert rq["omega_for_paper_dtau1_rad_s"][0] == pytest.approx(
        _paper.OMEGA[0] * np.sqrt(rq["ei_scale_for_paper_dtau1_fixed_loads"]), rel=1e-6
    )
    # the EI scan (eq. 27 dropped): |dtau1| grows as EI falls, about like 1/EI at first (the
    # loads move with the deflection, hence 10 %), and no EI scale reaches the paper's dtau1
    scan = rq["ei_scan"]
    d1 = [r["static_dtau_deg"][0] for r in scan]
    assert all(a > b for a, b in zip(d1[:4], d1[1:4]))
    assert scan[1]["static_dtau_deg"][0] / scan[0]["static_dtau_deg"][0] == pytest.approx(
        1 / scan[1]["ei_scale"], rel=0.1
    )
    assert min(d1) > _paper.DELTA_TAU_DEG[0] / 2


def test_trim_kept_stage():
    """The 'trim kept' solve (Table 7's alpha, delta_e, phi exact; c_e, x_cg, eta_c re-fitted):
    for the shipped beam it must return the calibrated vehicle's own parameters (an independent
    record: jaxhsv/vehicle/calibrated_vehicle.json, which met Table 7 to 3e-5), and every case
    must have converged; the reachable |dtau1| with the trim kept stays far from the paper's."""
    study = _load(_flex.DEFLECTION_STUDY)
    kept = study["trim_kept"]
    cal = _load(os.path.join(ROOT, "jaxhsv", "vehicle", "calibrated_vehicle.json"))["parameters"]
    for name, val in kept["shipped"]["parameters"].items():
        assert val == pytest.approx(cal[name], rel=1e-3), name
    for key, j in kept.items():
        assert j["max_scaled_residual"] < 1e-10, key
    inside = [j["delta_tau_deg"][0] for j in kept.values() if j["inside_calibrate_trim_bounds"]]
    assert min(inside) > _paper.DELTA_TAU_DEG[0] / 5
    blocks, _ = _flex.deflection_blocks(_flex.deflection_study(study))
    assert any(b[0] == "table" and b[1][0] == "beam" for b in blocks)


def test_figure6_text_matches_the_sweep():
    f6 = _load(_flex.FIGURE6_PHYSICS)
    d = np.asarray(f6["dtau1_deg"])
    g = f6["fpm_call"]
    T = np.asarray(g["T"])
    # eq. 25's two terms add up to the thrust (an identity of the engine: checks the file)
    np.testing.assert_allclose(
        np.asarray(g["momentum_term"]) + np.asarray(g["pressure_term"]), T, rtol=1e-9, atol=1e-6
    )
    k = int(np.argmax(T))
    s = f6["fpm_call_summary"]
    assert s["peak_dtau1_deg"] == d[k] and s["peak_T"] == T[k]
    # the paper's trim deflection lies on the rising (capture-dominated) side of the peak
    assert _paper.DELTA_TAU_DEG[0] < d[k]
    assert "below the peak" in s["paper_dtau1_side"]
    # capture grows monotonically with dtau1, specific thrust falls on the falling side
    assert np.all(np.diff(g["mdot"]) > 0)
    assert np.all(np.diff(np.asarray(g["specific_thrust"])[k:]) < 0)
    text = _flex.figure6_text(f6)
    assert f"{s['peak_dtau1_deg']:+.2f}°" in text and f"{s['peak_T']:.0f} lbf/ft" in text


def test_long_period_section_from_sensitivity_file():
    sens = _load(_flex.EIGEN_SENSITIVITY)
    res = _flex.long_period_result(_Ctx(), sens)
    blocks, rows = _flex.long_period_blocks(res)
    data = res.data()
    assert any(b[0] == "table" for b in blocks)
    top = sorted(sens["rows"], key=lambda r: -abs(r["phugoid_dRe_dlnp"]))
    assert data["top"][0] == top[0]["parameter"]
    for r in sens["rows"]:  # the 'to the axis' column is -Re / (d Re / d ln p)
        if r["phugoid_dRe_dlnp"] != 0:
            assert r["phugoid_rel_change_to_axis"] == pytest.approx(
                -sens["phugoid"][0] / r["phugoid_dRe_dlnp"], rel=1e-9
            )


@pytest.mark.slow
def test_static_solve_equals_full_trim_and_stored_case_reproduces():
    import jax.numpy as jnp

    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.structure import beam_from_record, modes

    cd = _script("calibrate_deflections")
    setup = cd.Setup()
    # 1) the static aeroelastic solve at the trim's (alpha, delta_e, phi) is the trim's own
    #    structural equation: for the shipped beam it gives the trim's eta and Delta tau
    eta, dt, _ = setup.static(setup.veh.beam)
    np.testing.assert_allclose(np.asarray(eta), np.asarray(setup.tr.eta), rtol=1e-7, atol=1e-10)
    md = PhysicsModel(setup.veh).modes
    np.testing.assert_allclose(
        np.asarray(dt), [float(md.Phi1 @ setup.tr.eta), float(md.Phi2 @ setup.tr.eta)], rtol=1e-7
    )
    # 2) a stored optimum, rebuilt from its stored beam, gives its stored numbers
    study = _load(_flex.DEFLECTION_STUDY)
    c = study["cases"]["R=10,P=0.7,max_dtau1"]
    beam = beam_from_record(c["beam"])
    np.testing.assert_allclose(np.asarray(modes(beam).omega), _paper.OMEGA, rtol=1e-9)
    _, dt, _ = setup.static(beam)
    np.testing.assert_allclose(np.degrees(np.asarray(dt)), c["static_dtau_deg"], rtol=1e-6)
    del jnp


@pytest.mark.slow
def test_figure6_sweep_equals_model_thrust(fpm_model):
    import jax.numpy as jnp

    from jaxhsv.atmosphere import us76

    f6 = _load(_flex.FIGURE6_PHYSICS)
    model = fpm_model
    Phi1 = np.asarray(model.modes.Phi1)
    V = 8.0 * float(us76(85000.0).a)
    for x in (-2.5, 0.0, 2.0):
        i = int(np.argmin(np.abs(np.asarray(f6["dtau1_deg"]) - x)))
        eta = np.radians(x) * Phi1 / (Phi1 @ Phi1)
        f = model.forces(
            V,
            85000.0,
            np.radians(_paper.TABLE7["alpha_deg"]),
            0.0,
            jnp.asarray(eta),
            jnp.zeros(3),
            np.radians(7.9968),
            _paper.TABLE7["phi"],
        )
        assert float(f.T) == pytest.approx(f6["fpm_call"]["T"][i], rel=1e-9)
