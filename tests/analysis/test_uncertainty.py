"""Uncertainty sweeps (``jaxhsv.analysis.vehicle_sweep``, ``jaxhsv uncertainty``).

Every test uses the same chunk size (`CHUNK`) and flight condition, and the library's program
store is on (as in the CLI), so the physics-model sweep program compiles once per session and
the in-process CLI runs reuse it. References: the single-vehicle path (``trim``, ``linearize``,
``poles``, ``classify_modes`` in NumPy/SciPy), one vehicle at a time.
"""

import json
import os

import numpy as np
import pytest

import jaxhsv
from jaxhsv.analysis import (
    StateSpace,
    classify_modes,
    classify_modes_jax,
    linearize,
    poles,
    sample_vehicles,
    stack_vehicles,
    trim,
    vehicle_sweep,
)
from jaxhsv.analysis._sweep import lapack_calls_ordered, vehicle_at
from jaxhsv.cli import main
from jaxhsv.dynamics import state_names
from jaxhsv.models.fpm import PhysicsModel
from jaxhsv.vehicle import apply_overrides, calibrated_vehicle


CHUNK = 4
MACH, ALT = 8.0, 85000.0
VARY = {"x_cg": 1.0, "m": 5.0, "beam.ei": 10.0}
N, SEED = 6, 3
CLI = ["uncertainty", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000", "--samples",
       str(N), "--vary", "x_cg=1", "--vary", "m=5", "--vary", "beam.ei=10", "--seed",
       str(SEED), "--chunk-size", str(CHUNK)]


@pytest.fixture(scope="module")
def sweep():
    """The CLI's batch (nominal in row 0, then the samples) swept through the API."""
    jaxhsv.enable_compilation_cache()  # as the CLI: one stored program for both
    base = calibrated_vehicle()
    smp = sample_vehicles(base, VARY, N, SEED)
    batch = stack_vehicles([base] + [vehicle_at(smp.vehicles, i) for i in range(N)])
    res = vehicle_sweep(batch, mach=MACH, altitude=ALT, chunk_size=CHUNK)
    return smp, batch, res


def _strict_json(text):
    def bad(c):
        raise AssertionError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def _ss(A):
    return StateSpace(A=np.asarray(A), B=np.zeros((11, 2)), C=np.zeros((4, 11)),
                      D=np.zeros((4, 2)), x0=np.zeros(11), u0=np.zeros(2),
                      fd_max_rel_diff=np.asarray(np.nan), states=state_names(3))


def _modes_np(A):
    return classify_modes(_ss(A))


def _same_modes(modes, eig, freq, damp, rtol=1e-9):
    for k, m in enumerate(modes):
        ev = np.asarray(m.eigenvalues)
        np.testing.assert_allclose(eig[k, : ev.size], ev, rtol=rtol, atol=1e-12, err_msg=m.name)
        np.testing.assert_allclose(freq[k], m.frequency, rtol=rtol, err_msg=m.name)
        np.testing.assert_allclose(damp[k], m.damping, rtol=rtol, atol=1e-14, err_msg=m.name)


def test_samples_equal_single_runs(sweep):
    """Each row equals trim + linearize + poles + classify_modes of that vehicle alone."""
    _, batch, res = sweep
    assert res.converged.all()
    for i in range(res.n_samples):
        model = PhysicsModel(vehicle_at(batch, i))
        r = trim(model, mach=MACH, altitude=ALT)
        ss = linearize(model, r)
        for name in ("alpha", "delta_e", "phi"):
            np.testing.assert_allclose(getattr(res, name)[i], float(getattr(r, name)),
                                       rtol=1e-8, err_msg=f"{name}, sample {i}")
        np.testing.assert_allclose(res.eta[i], np.asarray(r.eta), rtol=1e-8)
        np.testing.assert_allclose(res.A[i], np.asarray(ss.A), rtol=1e-8, atol=1e-12)
        np.testing.assert_allclose(res.poles[i], poles(ss), rtol=1e-8, atol=1e-12)
        _same_modes(classify_modes(ss), res.mode_eigenvalues[i], res.mode_frequency[i],
                    res.mode_damping[i], rtol=1e-8)
    # the samples differ (the sweep did vary them) and the quantities follow the modes
    assert np.ptp(res.flex_frequency[:, 0]) > 0.1
    np.testing.assert_array_equal(res.flex_frequency, res.mode_frequency[:, 3:])
    np.testing.assert_array_equal(res.short_period_unstable,
                                  np.max(res.mode_eigenvalues[:, 0].real, axis=-1))


def test_jax_classification_equals_numpy(sweep):
    """classify_modes_jax = classify_modes at every trim of the sweep and at perturbed state
    matrices around them (2 % relative noise on every entry)."""
    import jax

    _, _, res = sweep
    rng = np.random.default_rng(0)
    As = [res.A[i] for i in range(res.n_samples)]
    As += [A * (1 + 0.02 * rng.standard_normal(A.shape)) for A in As for _ in range(3)]
    As = np.stack(As)
    out = jax.jit(jax.vmap(classify_modes_jax))(As)
    for j, A in enumerate(As):
        modes = _modes_np(A)
        _same_modes(modes, np.asarray(out.eigenvalues[j]), np.asarray(out.frequency[j]),
                    np.asarray(out.damping[j]))
        np.testing.assert_allclose(np.asarray(out.poles[j]), poles(_ss(A)), rtol=1e-9,
                                   atol=1e-12)
        # each pole's mode is the mode it was assigned to
        for k, m in enumerate(modes):
            got = np.asarray(out.poles[j])[np.asarray(out.pole_mode[j]) == k]
            np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(m.eigenvalues),
                                       rtol=1e-9, atol=1e-12)


def test_classification_keeps_pairs_and_capacities():
    """A matrix whose unconstrained best assignment would split a conjugate pair: the JAX
    assignment keeps pairs together and fills every group to its capacity."""
    import jax

    rng = np.random.default_rng(1)
    for _ in range(20):
        A = rng.standard_normal((11, 11))
        out = jax.jit(classify_modes_jax)(A)
        pm = np.asarray(out.pole_mode)
        assert np.bincount(pm, minlength=6).tolist() == [2, 2, 1, 2, 2, 2]
        p = np.asarray(out.poles)
        for a in range(11):
            if abs(p[a].imag) > 1e-8 * max(1, np.abs(p).max()):
                partner = np.argmin(np.abs(p - np.conj(p[a])) + (np.arange(11) == a))
                assert pm[a] == pm[partner]


def test_lapack_call_check_detects_concurrent_calls():
    """The check counts batched LAPACK calls and finds two independent ones unordered."""
    import jax
    import jax.numpy as jnp

    x = np.eye(6) * 3 + 0.1
    S = jnp.asarray(np.broadcast_to(x, (8, 6, 6)).copy())

    def two(s):
        return jnp.linalg.cholesky(s).sum() + jnp.linalg.cholesky(2.0 * s).sum()

    def chain(s):
        c = jnp.linalg.cholesky(s)
        return jnp.linalg.cholesky(c @ jnp.swapaxes(c, -1, -2) + s).sum()

    def looped(s):
        return jax.lax.map(jnp.linalg.cholesky, s).sum() + jnp.linalg.cholesky(s).sum()

    text = lambda f: jax.jit(f).lower(S).compile().as_text()
    assert lapack_calls_ordered(text(two)) == (2, False)
    assert lapack_calls_ordered(text(chain)) == (2, True)
    assert lapack_calls_ordered(text(looped)) == (1, True)  # unbatched calls in the loop


@pytest.mark.slow
def test_sweep_program_has_one_batched_lapack_call(sweep):
    """The compiled sweep chunk: one batched LAPACK call (the trim's SVD), so the pool
    deadlock of concurrent batched calls cannot happen (module docstring of _sweep)."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    from jaxhsv._compile.xla import jit_kwargs
    from jaxhsv.analysis import TrimBounds
    from jaxhsv.analysis._sweep import _sweep_core_impl

    _, batch, _ = sweep
    lo, hi = TrimBounds().arrays()
    dyn, st = eqx.partition(jax.tree_util.tree_map(lambda a: a[:CHUNK], batch), eqx.is_array)
    f = jax.jit(lambda d: _sweep_core_impl(eqx.combine(d, st), jnp.float64(7846.0),
                                           jnp.float64(ALT), lo, hi, "lm", 100, 1.5e-8),
                **jit_kwargs("bulk"))
    assert lapack_calls_ordered(f.lower(dyn).compile().as_text()) == (1, True)


def test_cli_json_npz_plot_and_rerun_with_set(sweep, tmp_path, capsys):
    smp, _, res = sweep
    out, png = tmp_path / "u.npz", tmp_path / "u.png"
    assert main(CLI + ["--out", str(out), "--plot", str(png), "--json"]) == 0
    js = _strict_json(capsys.readouterr().out)
    assert js["n_samples"] == N and js["n_converged"] == N and js["failures"] == []
    assert js["file"] == str(out) and js["names"] == list(VARY)
    for k in ("short_period_unstable", "phugoid_real", "altitude_root", "flex1_frequency",
              "flex1_damping", "flex3_damping"):
        assert set(js["summary"][k]) >= {"mean", "std", "min", "max"}, k
    np.testing.assert_allclose(js["summary"]["flex1_frequency"]["mean"],
                               res.flex_frequency[1:, 0].mean(), rtol=1e-12)
    assert js["fraction_phugoid_unstable"] == float(np.mean(res.phugoid_real[1:] > 0))
    assert png.stat().st_size > 10000
    z = np.load(out, allow_pickle=False)
    assert z["names"].tolist() == list(VARY)
    shapes = {"samples": (N, 3), "converged": (N,), "alpha": (N,), "delta_e": (N,),
              "phi": (N,), "poles": (N, 11), "flex_frequency": (N, 3),
              "short_period_unstable": (N,), "phugoid_real": (N,), "nominal_poles": (11,)}
    for k, s in shapes.items():
        assert z[k].shape == s, k
    assert np.iscomplexobj(z["poles"])
    np.testing.assert_array_equal(z["samples"], smp.values)
    for k in ("alpha", "delta_e", "phi", "poles", "flex_damping"):
        np.testing.assert_array_equal(z[k], getattr(res, k)[1:], err_msg=k)  # same program
    np.testing.assert_array_equal(z["nominal_poles"], res.poles[0])
    # sample 2 alone: its values through --set (vehicle-file units) give its row
    i = 2
    v = apply_overrides(calibrated_vehicle(), dict(zip(z["names"].tolist(), z["samples"][i])))
    np.testing.assert_array_equal(np.asarray(v.x_cg), np.asarray(vehicle_at(smp.vehicles, i).x_cg))
    sets = [a for n, x in zip(z["names"].tolist(), z["samples"][i]) for a in ("--set",
                                                                              f"{n}={float(x)!r}")]
    assert main(["linearize", "--model", "fpm", "--mach", "8", "--altitude-ft", "85000",
                 "--json", *sets]) == 0
    lin = json.loads(capsys.readouterr().out)  # (linearize prints NaN for absent numbers)
    np.testing.assert_allclose(np.radians(lin["trim"]["alpha_deg"]), z["alpha"][i], rtol=1e-8)
    np.testing.assert_allclose(np.radians(lin["trim"]["delta_e_deg"]), z["delta_e"][i],
                               rtol=1e-8)
    np.testing.assert_allclose(lin["trim"]["phi"], z["phi"][i], rtol=1e-8)
    p = np.array([complex(*c) for c in lin["poles"]])
    np.testing.assert_allclose(p, z["poles"][i], rtol=1e-8, atol=1e-12)


def test_resume_skips_finished_chunks(sweep, tmp_path, capsys):
    """An interrupted run's finished chunk is kept; --resume computes only the rest; other
    arguments are refused."""
    from jaxhsv.cli import build_parser
    from jaxhsv.cli._uncertainty import plan

    out = tmp_path / "r.npz"
    args = build_parser().parse_args(CLI + ["--out", str(out)])
    _, batch, record = plan(args)

    class Stop(Exception):
        pass

    def stop(i, n):
        raise Stop

    with pytest.raises(Stop):
        vehicle_sweep(batch, mach=MACH, altitude=ALT, chunk_size=CHUNK,
                      partial_dir=str(out) + ".partial", arguments=record, callback=stop)
    chunk0 = tmp_path / "r.npz.partial" / "chunk_000000.npz"
    assert chunk0.exists() and not out.exists()
    assert main(CLI[:-4] + ["--seed", "4", "--chunk-size", str(CHUNK), "--out", str(out),
                            "--resume", "--json"]) == 2
    err = capsys.readouterr().err
    assert "refusing to resume" in err and "seed" in err and len(err.strip().splitlines()) == 1
    assert main(CLI + ["--out", str(out), "--resume", "--json", "--quiet"]) == 0
    js = _strict_json(capsys.readouterr().out)
    assert js["chunks"] == {"computed": 1, "skipped": 1}
    assert not (tmp_path / "r.npz.partial").exists()
    _, _, res = sweep
    np.testing.assert_array_equal(np.load(out)["alpha"], res.alpha[1:])


def test_api_resume_recomputes_a_damaged_chunk(sweep, tmp_path):
    _, batch, res = sweep
    pdir = tmp_path / "p"
    first = vehicle_sweep(batch, mach=MACH, altitude=ALT, chunk_size=CHUNK, partial_dir=pdir)
    assert (first.chunks_computed, first.chunks_skipped) == (2, 0)
    (pdir / "chunk_000001.npz").write_bytes(b"truncated")
    again = vehicle_sweep(batch, mach=MACH, altitude=ALT, chunk_size=CHUNK, partial_dir=pdir,
                          resume=True)
    assert (again.chunks_computed, again.chunks_skipped) == (1, 1)
    np.testing.assert_array_equal(again.poles, res.poles)
    with pytest.raises(ValueError, match="refusing to resume"):
        vehicle_sweep(batch, mach=7.5, altitude=ALT, chunk_size=CHUNK, partial_dir=pdir,
                      resume=True)


def test_failed_samples_are_listed_not_hidden(sweep):
    """Vehicles too heavy to trim in the bounds (same program, other values): NaN quantities,
    a listed reason, and the other samples of their chunk unaffected."""
    _, batch, res0 = sweep
    heavy = apply_overrides(calibrated_vehicle(), {"m": 3000.0})
    mixed = stack_vehicles([vehicle_at(batch, 1), heavy, vehicle_at(batch, 2), heavy])
    res = vehicle_sweep(mixed, mach=MACH, altitude=ALT, chunk_size=CHUNK)
    assert res.converged.tolist() == [True, False, True, False]
    assert np.isnan(res.poles[1]).all() and np.isnan(res.flex_frequency[3]).all()
    assert np.isnan(res.short_period_unstable[[1, 3]]).all()
    np.testing.assert_allclose(res.poles[[0, 2]], res0.poles[[1, 2]], rtol=1e-12, atol=1e-14)
    f = res.failures()
    assert [x["index"] for x in f] == [1, 3]
    assert f[0]["code"] in ("AT_BOUND", "RESIDUAL", "MAX_STEPS"), f[0]
    assert f[0]["reason"].startswith("Trim did not converge"), f[0]
    assert res.summary()["quantities"]["flex1_frequency"]["n"] == 2


@pytest.mark.parametrize("vary, match", [
    (["x_cgg=1"], "unknown vehicle parameter 'x_cgg'; did you mean 'x_cg'"),
    (["x_cg=0"], "PCT must be finite and > 0"),
    (["x_cg=-2"], "PCT must be finite and > 0"),
    (["x_cg=abc"], "is not a number"),
    (["x_cg=nan"], "PCT must be finite"),
    (["x_cg=1", "x_cg=2"], "already varied"),
    (["I_yy=1", "Iyy=2"], "already varied"),
    (["zeta=5"], "only scalar parameters"),
    (["x_cg"], "must be NAME=PCT"),
])
def test_bad_vary_is_one_line_exit_2(vary, match, capsys, tmp_path):
    argv = ["uncertainty", "--mach", "8", "--samples", "4", "--out", str(tmp_path / "o.npz")]
    for v in vary:
        argv += ["--vary", v]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("jaxhsv uncertainty: error: ") and match in err, err
    assert len(err.splitlines()) == 1 and not os.listdir(tmp_path)


def test_sample_vehicles_and_stack_checks():
    base = calibrated_vehicle()
    s = sample_vehicles(base, {"x_cg": 2.0}, 5, seed=0)
    nominal = float(base.x_cg)
    assert s.values.shape == (5, 1) and np.all(np.abs(s.values / nominal - 1) <= 0.02)
    assert np.ptp(s.values) > 0
    np.testing.assert_array_equal(sample_vehicles(base, {"x_cg": 2.0}, 2, seed=0).values,
                                  s.values[:2])  # the first rows do not depend on n
    np.testing.assert_array_equal(np.asarray(s.vehicles.x_cg), s.values[:, 0])
    with pytest.raises(ValueError, match="sample .* is not a valid vehicle"):
        sample_vehicles(base, {"x_cg": 400.0}, 20, seed=0)
    with pytest.raises(ValueError, match="n=0"):
        sample_vehicles(base, {"x_cg": 1.0}, 0)
    with pytest.raises(ValueError, match="no leading batch axis"):
        vehicle_sweep(base, mach=MACH, altitude=ALT)
    with pytest.raises(ValueError, match="differs in structure"):
        from jaxhsv.vehicle import with_options

        stack_vehicles([base, with_options(base, viscous=False)])
    with pytest.raises(ValueError, match="mach"):
        vehicle_sweep(s.vehicles, mach=0.5, altitude=ALT)


@pytest.mark.slow
def test_optimised_program_gives_the_same_numbers(sweep):
    """``optimize=True`` (the batched-program options, another compile) agrees with the LLVM O0
    program to rounding."""
    _, batch, res = sweep
    opt = vehicle_sweep(batch, mach=MACH, altitude=ALT, chunk_size=CHUNK, optimize=True)
    np.testing.assert_allclose(opt.alpha, res.alpha, rtol=1e-10)
    np.testing.assert_allclose(opt.poles, res.poles, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(opt.mode_damping, res.mode_damping, rtol=1e-8)
