"""The vehicle as data (docs/vehicle.md): parameter table, vehicle files, checks at every entry
(API and CLI), `jaxhsv vehicle`."""

import json
import os
import re

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import ROOT

from jaxhsv.cli import main
from jaxhsv.vehicle import (
    ALIASES,
    DERIVED,
    PARAMETERS,
    apply_overrides,
    calibrated_vehicle,
    literature_vehicle,
    load_vehicle,
    make_vehicle,
    save_vehicle,
    vehicle_to_dict,
)


M_CAL = 319.8229818881784  # the committed calibration's m [slug/ft]


@pytest.fixture(scope="module")
def cal():
    return calibrated_vehicle()


def _bits(v):
    """Everything that defines a vehicle: its tree structure (static fields included) and
    every leaf's dtype, shape and bytes."""
    leaves, treedef = jax.tree_util.tree_flatten(v)
    return str(treedef), [(np.asarray(x).dtype.str, np.shape(x), np.asarray(x).tobytes())
                          for x in leaves]


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_calibrated_vehicle_is_the_committed_calibration(cal):
    # Independent construction: the beam-calibrated literature vehicle and the committed file's
    # parameters set field by field with tree_at.
    from jaxhsv.structure import calibrated_beam
    from jaxhsv.vehicle._vehicle import tie_structure

    with open(os.path.join(ROOT, "jaxhsv", "vehicle", "calibrated_vehicle.json")) as f:
        params = json.load(f)["parameters"]
    ref = make_vehicle(calibrated_beam())
    for k, val in params.items():
        get = (lambda v, k=k: getattr(v.beam, k[5:])) if k.startswith("beam.") else (
            lambda v, k=k: getattr(v, k))
        ref = eqx.tree_at(get, ref, jnp.asarray(val, jnp.float64))
    # the stored level of the beam's mass follows m (tree_at above does not tie it)
    assert _bits(cal) == _bits(tie_structure(ref))
    assert float(cal.m) == M_CAL
    # the calibration scales the stiffness with m, so the frequencies stay eq. 27's
    assert set(params) == {"m", "x_cg", "z_cg", "c_e", "x_hinge", "eta_c", "T_wall", "beam.ei"}
    assert params["beam.ei"] == pytest.approx(float(calibrated_beam().ei) * M_CAL / 300.0,
                                              rel=1e-12)


def test_roundtrip_api_bit_for_bit(tmp_path, cal):
    v = apply_overrides(cal, {
        "x_cg": 58.123456789012345, "zeta": [0.011, 0.0301, 0.02], "beam.ei": 2.01e8 / 3,
        "beam.point_positions": [12.5, 60.0], "beam.point_masses": [3.0, 1.0 / 7],
        "tau_2": 0.1 + 1e-17,  # alias of tau_1L
    })
    for full in (False, True):
        p = tmp_path / f"v{full}.json"
        save_vehicle(v, p, full=full)
        assert _bits(load_vehicle(str(p))) == _bits(v)
        assert _bits(calibrated_vehicle(path=str(p))) == _bits(v)
    d = vehicle_to_dict(v)
    assert d["base"] == "calibrated"
    assert set(d["parameters"]) == {"x_cg", "zeta", "beam.ei", "beam.point_positions",
                                    "beam.point_masses", "tau_1L"}
    # the literature vehicle written as a change to the calibrated one, and back
    lit = literature_vehicle()
    p = tmp_path / "lit.json"
    save_vehicle(lit, p, base="calibrated")
    assert _bits(load_vehicle(str(p))) == _bits(lit)
    assert "beam.n_basis" in json.loads(p.read_text())["parameters"]


def test_partial_file_keeps_calibration_and_base_literature(tmp_path, cal):
    p = tmp_path / "partial.json"
    p.write_text(json.dumps({"parameters": {"x_cg": 59.5}}))
    for v in (load_vehicle(str(p)), calibrated_vehicle(path=str(p))):
        assert float(v.m) == M_CAL and float(v.x_cg) == 59.5
        assert float(v.eta_c) == float(cal.eta_c)
        assert _bits(v.beam) == _bits(cal.beam)
    q = tmp_path / "lit.json"
    q.write_text(json.dumps({"base": "literature", "parameters": {"x_cg": 58.0}}))
    v = load_vehicle(str(q))
    assert float(v.m) == 300.0 and float(v.x_cg) == 58.0 and v.beam.n_basis == 12
    # sets go on top of the file
    w = load_vehicle(str(q), sets={"m": 310.0, "I_yy": 4.0e5})
    assert float(w.m) == 310.0 and float(w.Iyy) == 4.0e5 and float(w.x_cg) == 58.0


def test_aliases_are_the_paper_symbols(cal):
    v = load_vehicle("calibrated", sets=["tau_1=0.06", "tau_2=0.1", "beam.EI=2e8"])
    assert float(v.tau_1U) == 0.06 and float(v.tau_1L) == 0.1 and float(v.beam.ei) == 2e8
    assert set(ALIASES.values()) <= {p.name for p in PARAMETERS} | set(DERIVED)
    with pytest.raises(ValueError, match="given twice"):
        apply_overrides(cal, {"tau_2": 0.1, "tau_1L": 0.1})
    with pytest.raises(ValueError, match="tau_3.*derived"):
        apply_overrides(cal, {"tau_3": 0.25})


# (content of the file or None, --set list, regex the one-line message must match)
BAD = [
    ("file", {"parameters": {"x_gc": 58.0}}, r"unknown vehicle parameter 'x_gc'.*'x_cg'"),
    ("set", ["beam.eii=2e8"], r"unknown vehicle parameter 'beam.eii'.*'beam.ei'"),
    ("file", {"parameters": {"m": "300"}}, r"m='300' must be a number \[slug/ft\]"),
    ("file", {"parameters": {"m": True}}, r"m=True must be a number"),
    ("file", {"parameters": {"m": [300.0]}}, r"m=\[300.0\] must be a number.*not a list"),
    ("file", {"parameters": {"zeta": [0.02, 0.02]}}, r"zeta must have shape \(3,\)"),
    ("set", ["m=abc"], r"--set m='abc': VALUE must be a number"),
    ("set", ["m=nan"], r"vehicle.m=nan slug/ft must be finite"),
    ("set", ["zeta=[0.02,inf,0.02]"], r"vehicle.zeta\[1\]=inf must be finite"),
    ("file", "NaN", r"vehicle.m=nan slug/ft must be finite"),
    ("set", ["m=-300"], r"vehicle.m=-300 slug/ft is outside the valid range \(0, 5000\] slug/ft"),
    ("set", ["tau_1L=6.2"], r"vehicle.tau_1L=6.2 rad .* outside the valid range \(0, 0.523599\)"),
    ("set", ["x_cg=95"], r"CG .* lies outside the body outline"),
    ("file", '{"parameters": {"m": 300,}}', r"bad\.json:1:26: malformed JSON"),
    ("file", '{\n  "parameters": {\n    "m": 3OO\n  }\n}', r"bad\.json:3:11: malformed JSON"),
    ("file", {"base": "calibrated"}, r'has no "parameters" object'),
    ("file", {"x_cg": 58.0}, r"unknown top-level key\(s\) \['x_cg'\]"),
    ("file", {"parameters": {}, "params": {}}, r"unknown top-level key\(s\) \['params'\]"),
    ("file", {"base": "moon", "parameters": {}}, r"base='moon' is not one of"),
    ("file", [1, 2], r"must hold a JSON object"),
    ("set", ["x_cg"], r"--set 'x_cg' must be NAME=VALUE"),
    ("set", ["beam.m0=3"], r"'beam.m0' \(beam.mass_per_length\) cannot be set: .*set m "),
    ("file", {"parameters": {"beam.mass_per_length": 3.0}},
     r"'beam.mass_per_length' cannot be set: .*derived from the vehicle's one mass"),
    ("set", ["beam.point_positions=[60]", "beam.point_masses=[400]"],
     r"point_masses sum to 400 slug/ft, which must be less than the vehicle's mass m = 319.8"),
]


def _write_bad(tmp_path, content):
    p = tmp_path / "bad.json"
    if content == "NaN":
        p.write_text('{"parameters": {"m": NaN}}')
    elif isinstance(content, str):
        p.write_text(content)
    else:
        p.write_text(json.dumps(content))
    return str(p)


@pytest.mark.parametrize("kind,content,match", BAD)
def test_bad_input_api(tmp_path, kind, content, match):
    with pytest.raises(ValueError, match=match) as exc:
        if kind == "file":
            load_vehicle(_write_bad(tmp_path, content))
        else:
            load_vehicle("calibrated", sets=content)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("kind,content,match", BAD)
def test_bad_input_cli(tmp_path, capsys, kind, content, match):
    out = tmp_path / "out.json"
    if kind == "file":
        argv = ["vehicle", "--vehicle", _write_bad(tmp_path, content)]
    else:
        argv = ["vehicle", *[a for s in content for a in ("--set", s)]]
    rc = main([*argv, "--write", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("jaxhsv vehicle: error: "), err
    assert re.search(match, lines[0]), lines[0]
    assert "Traceback" not in err
    assert not out.exists() and sorted(os.listdir(tmp_path)) in ([], ["bad.json"])


def test_apply_overrides_checks_before_use(cal):
    for params, match in (({"m": "300"}, "must be a number"), ({"eta_c": 1.2}, "eta_c"),
                          ({"beam.point_masses": [1.0]}, "same length"),
                          ({"beam.point_positions": [120.0], "beam.point_masses": [1.0]},
                           r"point_positions"),
                          ({"beam.n_basis": 2}, r"beam.n_basis=2 is outside"),
                          ({"beam.EI": -1.0}, r"vehicle.beam.ei=-1")):
        with pytest.raises(ValueError, match=match):
            apply_overrides(cal, params)


def test_tree_at_variant_is_refused_by_physics_model(cal):
    from jaxhsv.models.fpm import PhysicsModel

    with pytest.raises(ValueError, match=r"vehicle\.m=-300 slug/ft is outside"):
        PhysicsModel(eqx.tree_at(lambda v: v.m, cal, -300.0))
    with pytest.raises(ValueError, match=r"vehicle\.tau_1U=6.2 rad"):
        PhysicsModel(eqx.tree_at(lambda v: v.tau_1U, cal, jnp.asarray(6.2)))


def test_vehicle_json_is_strict_and_complete(capsys, cal):
    assert main(["vehicle", "--json", "--set", "x_cg=58.5", "--set", "zeta=[0.02,0.03,0.02]"]) == 0
    out = _strict_json(capsys.readouterr().out)
    par = out["parameters"]
    assert [p.name for p in PARAMETERS] == list(par)
    assert par["x_cg"] == {**par["x_cg"], "value": 58.5, "unit": "ft", "source": "[set]"}
    assert par["zeta"]["value"] == [0.02, 0.03, 0.02]
    assert par["m"]["value"] == M_CAL and par["m"]["source"] == "[calibrated]"
    assert par["Iyy"]["source"] == "[parker]" and par["L"]["source"] == "[lit]"
    assert out["aliases"]["tau_2"] == "tau_1L" and "tau_3" in out["derived"]
    assert out["vehicle_set"] == ["x_cg=58.5", "zeta=[0.02,0.03,0.02]"]
    # text table: every parameter on a line with its unit and source
    assert main(["vehicle", "--vehicle", "literature"]) == 0
    text = capsys.readouterr().out
    for p in PARAMETERS:
        assert re.search(rf"^{re.escape(p.name)}\s.*\s{re.escape(p.source)}\s", text, re.M), p.name


def test_cli_write_then_load_bit_for_bit(tmp_path, capsys, cal):
    p = tmp_path / "my.json"
    sets = ["x_cg=58.5", "zeta=[0.02,0.03,0.02]", "beam.ei=1.9876543210123e8", "I_yy=4.5e5"]
    assert main(["vehicle", *[a for s in sets for a in ("--set", s)], "--write", str(p)]) == 0
    capsys.readouterr()
    want = apply_overrides(cal, {"x_cg": 58.5, "zeta": [0.02, 0.03, 0.02],
                                 "beam.ei": 1.9876543210123e8, "Iyy": 4.5e5})
    assert _bits(load_vehicle(str(p))) == _bits(want)
    # `--vehicle PATH` reads it back; writing it again gives the same file
    q = tmp_path / "again.json"
    assert main(["vehicle", "--vehicle", str(p), "--write", str(q)]) == 0
    assert json.loads(q.read_text()) == json.loads(p.read_text())


def test_set_refused_for_curve_fit_model(tmp_path, capsys):
    rc = main(["trim", "--model", "parker-com", "--set", "x_cg=58"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--model fpm" in err[0]


def test_one_mass(cal):
    """m is the rigid body's mass and the structure's total; the beam gives the distribution."""
    from jaxhsv.models.fpm import PhysicsModel
    from jaxhsv.structure import OMEGA_PAPER, modes, total_mass

    m = float(cal.m)
    assert float(total_mass(cal.structure)) == pytest.approx(m, rel=1e-13)
    assert _bits(cal.structure) == _bits(cal.beam)  # the stored level is the tied one
    om = np.asarray(modes(cal.structure, 3).omega)
    # the calibration scaled the stiffness with m, so eq. 27 holds at the calibrated mass
    np.testing.assert_allclose(om, OMEGA_PAPER, rtol=1e-9)
    # twice the mass at the same stiffness and shape: omega / sqrt(2) (EI/m scaling, exact)
    heavier = apply_overrides(cal, {"m": 2 * m})
    assert float(total_mass(heavier.beam)) == pytest.approx(2 * m, rel=1e-13)
    np.testing.assert_allclose(np.asarray(modes(heavier.structure, 3).omega), om / np.sqrt(2),
                               rtol=1e-9)
    # tree_at on m (no tie in the stored beam) gives the same model: the tie is made at use
    traced = eqx.tree_at(lambda v: v.m, cal, jnp.asarray(2 * m))
    np.testing.assert_array_equal(np.asarray(PhysicsModel(traced).modes.omega),
                                  np.asarray(modes(heavier.structure, 3).omega))
    # and differentiates: d omega_i / d m = -omega_i / (2 m)
    dom = jax.jacfwd(lambda mm: modes(eqx.tree_at(lambda v: v.m, cal, mm).structure, 3).omega)(
        jnp.asarray(m))
    np.testing.assert_allclose(np.asarray(dom), -om / (2 * m), rtol=1e-7)
    # point masses are part of m: the distribution carries the rest
    pm = apply_overrides(cal, {"beam.point_positions": [60.0], "beam.point_masses": [20.0]})
    assert float(total_mass(pm.structure)) == pytest.approx(m, rel=1e-13)
    assert float(pm.beam.mass_per_length) == pytest.approx(
        float(cal.beam.mass_per_length) * (m - 20.0) / m, rel=1e-12)
    with pytest.raises(ValueError, match=r"point_masses sum to 400.*less than.*m = 319"):
        apply_overrides(cal, {"beam.point_positions": [60.0], "beam.point_masses": [400.0]})
    for name in ("beam.mass_per_length", "beam.m0", "beam.total_mass"):
        with pytest.raises(ValueError, match=r"cannot be set.*set m"):
            apply_overrides(cal, {name: 3.0})


def test_docs_table_matches_code():
    with open(os.path.join(ROOT, "docs", "vehicle.md")) as f:
        text = f.read()
    rows = {}
    for line in text.splitlines():
        m = re.match(r"^\| `([^`]+)` \| ([^|]+) \| ([^|]+) \| ([^|]+) \|", line)
        if m:
            rows[m.group(1)] = tuple(s.strip() for s in m.groups()[1:])
    for p in PARAMETERS:
        assert p.name in rows, f"docs/vehicle.md misses {p.name}"
        unit, source, rng = rows[p.name]
        assert (unit, source, rng) == (p.unit, p.source, p.range_text()), p.name
    assert set(rows) - {p.name for p in PARAMETERS} <= set(ALIASES)
    for a, n in ALIASES.items():
        assert f"`{a}` | `{n}`" in text, a


def test_cli_trim_with_set_equals_api_tree_at(capsys, cal):
    """`jaxhsv trim --set x_cg=X` is the trim of eqx.tree_at(x_cg=X) on the calibrated vehicle."""
    from jaxhsv.analysis import trim
    from jaxhsv.models.fpm import PhysicsModel

    x = 59.4
    assert main(["trim", "--set", f"x_cg={x}", "--json"]) == 0
    out = _strict_json(capsys.readouterr().out)
    r = trim(PhysicsModel(eqx.tree_at(lambda v: v.x_cg, cal, x)), mach=8.0, altitude=85000.0)
    assert out["converged"] and bool(r.converged)
    assert out["alpha_deg"] == float(np.degrees(r.alpha))
    assert out["delta_e_deg"] == float(np.degrees(r.delta_e))
    assert out["phi"] == float(r.phi)
    assert out["eta"] == [float(e) for e in np.asarray(r.eta)]


def test_get_model_takes_a_spec_or_path(tmp_path, cal):
    from jaxhsv.models.registry import get_model

    p = tmp_path / "v.json"
    p.write_text(json.dumps({"parameters": {"x_cg": 59.4, "tau_1": 0.06}}))
    model = get_model("fpm", vehicle=str(p))
    assert _bits(model.vehicle) == _bits(apply_overrides(cal, {"x_cg": 59.4, "tau_1U": 0.06}))
    assert _bits(get_model("fpm", vehicle="literature").vehicle) == _bits(literature_vehicle())
    with pytest.raises(ValueError, match="x_gc"):
        p.write_text(json.dumps({"parameters": {"x_gc": 59.4}}))
        get_model("fpm", vehicle=str(p))
