"""Database generation: coefficients, padding, resume identity, corruption, multi-device identity."""

import io
import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from _helpers import TESTS
from _toy import CBAR, PHI_CHOKE, PLANTED, ZT, S, ToyModel, _poly

from jaxhsv.data import DatabaseError, generate, generate_to_file, load_database, table1
from jaxhsv.data.generate import _Progress, partial_dir


DESIGN = table1(seed=3)
N = 300
CHUNK = 64  # 5 chunks, the last one padded (300 = 4 * 64 + 44)


@pytest.fixture(scope="module")
def db():
    return generate(ToyModel(), DESIGN, N, chunk_size=CHUNK)


def _strip(h):
    h = dict(h)
    h.pop("created")
    return h


def test_fields_and_coefficients(db):
    # coefficients inverted from the forces (eq. 29) equal the planted polynomials
    v = {
        k: db[k]
        for k in (
            "Ma",
            "alpha",
            "delta_e",
            "phi",
            "eta1",
            "eta2",
            "eta3",
            "eta_dot1",
            "eta_dot2",
            "eta_dot3",
        )
    }
    ok = db.valid
    assert ok.sum() == np.sum(db["phi"] <= PHI_CHOKE) and 0 < (~ok).sum() < N
    for f, cf in PLANTED.items():
        np.testing.assert_allclose(db[f][ok], _poly(cf, v)[ok], rtol=1e-11, atol=1e-14, err_msg=f)
    np.testing.assert_allclose(
        db["qbar"],
        0.5 * 6.7429e-5 * np.exp(-(db["h"] - 85000) / 21358.8) * db["V"] ** 2,
        rtol=1e-13,
    )
    np.testing.assert_allclose(db["Ma"], db["V"] / (980.95 + 1e-3 * (db["h"] - 85000)), rtol=1e-14)
    # C_M is (M - z_T T)/(qbar S c), with the model's (here [parker]) S, c, z_T
    qS = db["qbar"] * S
    np.testing.assert_allclose(
        db["C_M"][ok], ((db["M"] - ZT * db["T"]) / (qS * CBAR))[ok], rtol=1e-12
    )
    assert db["regime"].dtype == np.int32 and db.header["n_samples"] == N
    # the design points are the ones recorded
    p = DESIGN.points(N)
    for k in ("V", "alpha", "h", "eta_dot3"):
        np.testing.assert_array_equal(db[k], p[k])


def test_chunk_size_does_not_change_results(db):
    other = generate(ToyModel(), DESIGN, N, chunk_size=N)  # one chunk, no padding
    for k in db.keys():
        np.testing.assert_array_equal(db[k], other[k], err_msg=k)


def test_float32():
    d32 = generate(ToyModel(), DESIGN, 40, chunk_size=16, dtype=np.float32)
    assert d32["C_L"].dtype == np.float32 and d32["V"].dtype == np.float32
    d64 = generate(ToyModel(), DESIGN, 40, chunk_size=16)
    ok = d64.valid
    np.testing.assert_allclose(d32["L"][ok], d64["L"][ok], rtol=1e-5)


class Stop(Exception):
    pass


def test_file_equals_memory_and_resume_identity(tmp_path, db):
    full = tmp_path / "full.npz"
    rep = generate_to_file(ToyModel(), DESIGN, N, out=full, chunk_size=CHUNK, progress=False)
    assert rep.chunks_total == 5 and rep.chunks_computed == 5 and rep.n_invalid == (~db.valid).sum()
    a = load_database(full)
    assert _strip(a.header) == _strip(db.header)
    for k in db.keys():
        np.testing.assert_array_equal(a[k], db[k])
    assert not os.path.exists(partial_dir(full))
    # the same job again: nothing computed, the counts those of the file (not placeholders)
    again = generate_to_file(ToyModel(), DESIGN, N, out=full, chunk_size=CHUNK, progress=False,
                             resume=True)
    assert (again.chunks_computed, again.chunks_skipped, again.chunks_total) == (0, 5, 5)
    assert again.n_invalid == rep.n_invalid and again.path == rep.path

    # interrupted after 2 chunks, then resumed
    out = tmp_path / "resumed.npz"

    def stop_after_two(i, n):
        if i == 1:
            raise Stop

    with pytest.raises(Stop):
        generate_to_file(
            ToyModel(),
            DESIGN,
            N,
            out=out,
            chunk_size=CHUNK,
            progress=False,
            callback=stop_after_two,
        )
    assert not out.exists()
    chunks = sorted(os.listdir(partial_dir(out)))
    assert chunks == ["chunk_000000.npz", "chunk_000001.npz", "manifest.json"]
    # a resume against a different design or model is refused
    with pytest.raises(ValueError, match="sampling design"):
        generate_to_file(
            ToyModel(),
            DESIGN.replace(seed=4),
            N,
            out=out,
            chunk_size=CHUNK,
            resume=True,
            progress=False,
        )
    with pytest.raises(ValueError, match="model/vehicle"):
        generate_to_file(
            ToyModel(scale=np.asarray(2.0)),
            DESIGN,
            N,
            out=out,
            chunk_size=CHUNK,
            resume=True,
            progress=False,
        )
    # corrupt the second finished chunk: resume recomputes it rather than trusting it
    c1 = os.path.join(partial_dir(out), "chunk_000001.npz")
    with open(c1, "r+b") as f:
        f.seek(os.path.getsize(c1) // 2)
        f.write(b"\x00garbage\x00")
    rep = generate_to_file(
        ToyModel(), DESIGN, N, out=out, chunk_size=CHUNK, resume=True, progress=False
    )
    assert rep.chunks_skipped == 1 and rep.chunks_computed == 4
    b = load_database(out)
    assert _strip(b.header) == _strip(a.header)
    for k in a.keys():
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    # resuming a finished file with the same provenance is a no-op
    rep = generate_to_file(
        ToyModel(), DESIGN, N, out=out, chunk_size=CHUNK, resume=True, progress=False
    )
    assert rep.chunks_computed == 0


def test_corruption_detected(tmp_path, db):
    from jaxhsv.data import save_database

    path = tmp_path / "db.npz"
    save_database(path, db.arrays, db.provenance)
    load_database(path)  # intact
    raw = path.read_bytes()
    # 1. truncated
    (tmp_path / "trunc.npz").write_bytes(raw[: len(raw) * 2 // 3])
    with pytest.raises(DatabaseError, match="truncated"):
        load_database(tmp_path / "trunc.npz")
    # 2. an array rewritten with a valid zip CRC but different data: caught by SHA-256
    bad = tmp_path / "edited.npz"
    with zipfile.ZipFile(path) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "C_L.npy":
                buf = io.BytesIO()
                arr = db["C_L"].copy()
                arr[17] += 1e-9
                np.save(buf, arr)
                data = buf.getvalue()
            zout.writestr(item, data)
    with pytest.raises(DatabaseError, match="'C_L' fails its SHA-256"):
        load_database(bad)
    # 3. a byte flipped inside the data (zip CRC) and 4. not a database at all
    flipped = bytearray(raw)
    flipped[len(raw) // 2] ^= 0xFF
    (tmp_path / "flip.npz").write_bytes(bytes(flipped))
    with pytest.raises(DatabaseError):
        load_database(tmp_path / "flip.npz")
    np.savez(tmp_path / "plain.npz", x=np.arange(3))
    with pytest.raises(DatabaseError, match="not a jaxhsv database"):
        load_database(tmp_path / "plain.npz")


def test_progress_bar_format():
    s = io.StringIO()
    bar = _Progress(1000, stream=s)
    bar.update(500, 500, force=True)
    bar.update(1000, 500, force=True)
    out = s.getvalue()
    assert "50.0%" in out and "100.0%" in out and "ETA" in out and "/s" in out
    assert out.endswith("\n")
    q = io.StringIO()
    _Progress(10, quiet=True, stream=q).update(10, 10, force=True)
    assert q.getvalue() == ""


def test_bad_arguments():
    with pytest.raises(ValueError, match="chunk_size"):
        generate(ToyModel(), DESIGN, 10, chunk_size=0)
    with pytest.raises(ValueError, match="design"):
        generate(ToyModel(), {"alpha": 1}, 10)
    with pytest.raises(ValueError, match="samples"):
        generate(ToyModel(), DESIGN, 0)


_SCRIPT = r"""
import os, sys, json
sys.path.insert(0, {here!r})
import jax, numpy as np
jax.config.update("jax_enable_x64", True)
from _toy import ToyModel
from jaxhsv.data import generate, table1
db = generate(ToyModel(), table1(seed=3), 200, chunk_size=50)  # 4 devices: padded to 52
np.savez({out!r}, **db.arrays)
print(json.dumps({{"n_devices": len(jax.devices())}}))
"""


def test_multi_device_bit_identical(tmp_path):
    res = {}
    for nd in (1, 4):
        out = str(tmp_path / f"dev{nd}.npz")
        env = dict(os.environ, JAX_ENABLE_X64="1", JAX_PLATFORMS="cpu")
        env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={nd}"
        p = subprocess.run(
            [sys.executable, "-c", _SCRIPT.format(here=str(TESTS), out=out)],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        assert p.returncode == 0, p.stderr[-2000:]
        assert json.loads(p.stdout.strip().splitlines()[-1])["n_devices"] == nd
        res[nd] = np.load(out)
    for k in res[1].files:
        np.testing.assert_array_equal(res[1][k], res[4][k], err_msg=k)


def test_short_calls_share_one_compiled_program():
    """Chunks shorter than MIN_CHUNK are padded up to it, so a later short call of the same
    model structure reuses the compiled program (the stored executable is not replaced) and
    gives the same values; a different model structure gets its own program."""
    from jaxhsv.data.generate import _PROGRAMS, MIN_CHUNK

    d = table1(seed=11)
    first = generate(ToyModel(), d, 100, chunk_size=100)
    progs = dict(_PROGRAMS)
    second = generate(ToyModel(), d, 700, chunk_size=700)
    assert 100 < 700 < MIN_CHUNK
    assert _PROGRAMS.keys() == progs.keys()
    assert all(_PROGRAMS[k] is v for k, v in progs.items())  # reused, not recompiled
    for k in first.keys():
        np.testing.assert_array_equal(first[k], second[k][:100], err_msg=k)
    generate(ToyModel(), d, 100, chunk_size=100, S=S * 1.0001)  # S is baked into the program
    assert len(_PROGRAMS) == len(progs) + 1
