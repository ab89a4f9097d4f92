"""Database files: NumPy ``.npz`` with a JSON header, SHA-256 per array, atomic writes.

Format ``jaxhsv-database`` version 1 (docs/data.md): an uncompressed zip (a standard ``.npz``)
holding one ``.npy`` entry per field (1-D arrays of length ``n_samples``) and an entry
``__header__.npy``, a uint8 array holding UTF-8 JSON::

    {"format": "jaxhsv-database", "format_version": 1, "n_samples": N,
     "fields": {name: {"dtype": "<f8", "shape": [N], "sha256": "...", "unit": "..."}},
     "provenance": {...}, "created": "2026-...Z"}

The SHA-256 of each field is over its raw little-endian C-order bytes, so a truncated,
corrupted or edited file is detected on load with an error naming the field. Files are written
to a temporary file in the target folder and renamed into place (``os.replace``), so a crash
never leaves a half-written file under the final name. Arrays are written in streaming fashion
(``NpzStreamWriter``), so writing a database never needs it whole in memory.

Why not netCDF/HDF5: no new dependency (NumPy reads it everywhere, ``np.load`` works without
jaxhsv), portable, and the header keeps the provenance human-readable.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io as _io
import json
import os
import tempfile
import time
import zipfile

import numpy as np

from ..runtime._io import atomic_write_text as atomic_write_text, make_readable


FORMAT = "jaxhsv-database"
FORMAT_VERSION = 1
HEADER_KEY = "__header__"

UNITS = {
    "V": "ft/s",
    "Ma": "-",
    "h": "ft",
    "alpha": "rad",
    "Q": "rad/s",
    "delta_e": "rad",
    "phi": "-",
    "eta1": "ft*slug^0.5",
    "eta2": "ft*slug^0.5",
    "eta3": "ft*slug^0.5",
    "eta_dot1": "ft*slug^0.5/s",
    "eta_dot2": "ft*slug^0.5/s",
    "eta_dot3": "ft*slug^0.5/s",
    "L": "lbf/ft",
    "D": "lbf/ft",
    "T": "lbf/ft",
    "M": "lbf*ft/ft",
    "N1": "lbf*ft/ft per ft*slug^0.5",
    "N2": "lbf*ft/ft per ft*slug^0.5",
    "N3": "lbf*ft/ft per ft*slug^0.5",
    "qbar": "lbf/ft^2",
    "regime": "jaxhsv.Regime bit flags",
    "C_L": "-",
    "C_D": "-",
    "C_T": "-",
    "C_M": "-",
    "C_N1": "-",
    "C_N2": "-",
    "C_N3": "-",
}


class DatabaseError(ValueError):
    """A database file is truncated, corrupted, not a jaxhsv database, or does not match."""


def sha256_array(a: np.ndarray) -> str:
    """SHA-256 hex digest of the raw little-endian C-order bytes of ``a``."""
    a = np.ascontiguousarray(a)
    if a.dtype.byteorder == ">":
        a = a.astype(a.dtype.newbyteorder("<"))
    return hashlib.sha256(a.tobytes()).hexdigest()


def utc_now() -> str:
    """Creation time stamp, ISO 8601 UTC."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _le(dtype) -> np.dtype:
    dt = np.dtype(dtype)
    return dt.newbyteorder("<") if dt.byteorder == ">" else dt


class NpzStreamWriter:
    """Write an ``.npz`` atomically, one array at a time, each array fed in pieces.

    Usage::

        with NpzStreamWriter(path) as w:
            w.write_array("x", np.float64, n, iter_of_pieces)   # returns its sha256
            w.write_header({...})

    On normal exit the temporary file is renamed to ``path``; on an exception it is deleted.
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        d = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(d, exist_ok=True)
        fd, self._tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".npz")
        os.close(fd)
        self._zf = zipfile.ZipFile(self._tmp, "w", compression=zipfile.ZIP_STORED, allowZip64=True)

    def write_array(self, name, dtype, n, pieces) -> str:
        """Write a 1-D array of ``n`` items of ``dtype`` from an iterable of pieces; returns
        its SHA-256. Raises DatabaseError if the pieces do not add up to ``n`` items."""
        dt = _le(dtype)
        h = hashlib.sha256()
        count = 0
        with self._zf.open(name + ".npy", "w", force_zip64=True) as f:
            np.lib.format.write_array_header_1_0(
                f,
                {"descr": np.lib.format.dtype_to_descr(dt), "fortran_order": False, "shape": (n,)},
            )
            for p in pieces:
                b = np.ascontiguousarray(np.asarray(p, dtype=dt)).tobytes()
                count += len(b) // dt.itemsize
                f.write(b)
                h.update(b)
        if count != n:
            raise DatabaseError(f"field {name!r}: wrote {count} items, expected {n}")
        return h.hexdigest()

    def write_header(self, header: dict):
        """Write the JSON header entry."""
        raw = json.dumps(header, indent=1, sort_keys=True, default=_json_default).encode()
        arr = np.frombuffer(raw, dtype=np.uint8)
        buf = _io.BytesIO()
        np.lib.format.write_array(buf, arr, allow_pickle=False)
        self._zf.writestr(HEADER_KEY + ".npy", buf.getvalue())

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        try:
            self._zf.close()
            if exc_type is None:
                with open(self._tmp, "rb+") as f:
                    os.fsync(f.fileno())
                make_readable(self._tmp)
                os.replace(self._tmp, self.path)
        finally:
            if os.path.exists(self._tmp):
                os.unlink(self._tmp)
        return False


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if hasattr(o, "shape"):
        return np.asarray(o).tolist()
    if dataclasses.is_dataclass(o):
        return dataclasses.asdict(o)
    return repr(o)


@dataclasses.dataclass(frozen=True)
class Database:
    """An aerodynamic database in memory: ``arrays`` (field -> 1-D NumPy array) and ``header``.

    ``db["C_L"]`` gives a field; ``db.valid`` the mask of valid samples (no invalidating regime
    flag and all numbers finite).
    """

    arrays: dict
    header: dict

    def __getitem__(self, key):
        return self.arrays[key]

    def __contains__(self, key):
        return key in self.arrays

    def keys(self):
        return self.arrays.keys()

    @property
    def n_samples(self) -> int:
        return int(self.header.get("n_samples", len(next(iter(self.arrays.values())))))

    @property
    def provenance(self) -> dict:
        return self.header.get("provenance", {})

    @property
    def valid(self) -> np.ndarray:
        """True where the sample is usable: regime has no INVALID flag and outputs are finite."""
        from .._contracts.results import INVALID

        ok = (np.asarray(self.arrays["regime"]) & int(INVALID)) == 0
        for k, a in self.arrays.items():
            if k != "regime" and np.issubdtype(np.asarray(a).dtype, np.floating):
                ok &= np.isfinite(a)
        return ok


def make_header(arrays_meta: dict, n: int, provenance: dict, created=None) -> dict:
    """Assemble a header from ``{field: {"dtype", "sha256"}}``."""
    fields = {}
    for k, m in arrays_meta.items():
        fields[k] = {
            "dtype": np.lib.format.dtype_to_descr(_le(m["dtype"])),
            "shape": [int(n)],
            "sha256": m["sha256"],
            "unit": UNITS.get(k, ""),
        }
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "n_samples": int(n),
        "fields": fields,
        "provenance": provenance,
        "created": created or utc_now(),
    }


def save_database(path, arrays: dict, provenance: dict | None = None, created=None) -> str:
    """Write a database (all arrays in memory) atomically; returns the path.

    Args:
        path: output ``.npz`` path.
        arrays: field name -> 1-D array, all of the same length.
        provenance: JSON-able dict stored in the header.
    """
    n = None
    for k, a in arrays.items():
        a = np.asarray(a)
        if a.ndim != 1 or (n is not None and a.shape[0] != n):
            raise ValueError(f"field {k!r} must be 1-D with the common length; got {a.shape}")
        n = a.shape[0]
    meta = {}
    with NpzStreamWriter(path) as w:
        for k, a in arrays.items():
            a = np.asarray(a)
            meta[k] = {"dtype": a.dtype, "sha256": w.write_array(k, a.dtype, n, [a])}
        w.write_header(make_header(meta, n or 0, provenance or {}, created))
    return os.fspath(path)


def read_header(path) -> dict:
    """Read and check only the JSON header of a database file (fast)."""
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            if HEADER_KEY not in z.files:
                raise DatabaseError(f"{path}: not a jaxhsv database (no {HEADER_KEY} entry)")
            header = json.loads(bytes(z[HEADER_KEY]).decode())
    except DatabaseError:
        raise
    except FileNotFoundError:
        raise
    except Exception as exc:  # zipfile.BadZipFile, ValueError, EOFError, OSError, ...
        raise DatabaseError(
            f"{path}: cannot read the database header ({type(exc).__name__}: {exc}); the file is "
            "truncated, corrupted or not a jaxhsv database"
        ) from exc
    if header.get("format") != FORMAT:
        raise DatabaseError(f"{path}: not a jaxhsv database (format={header.get('format')!r})")
    if int(header.get("format_version", 0)) != FORMAT_VERSION:
        raise DatabaseError(f"{path}: unsupported format_version={header.get('format_version')}")
    return header


def load_database(path, *, verify: bool = True, fields=None) -> Database:
    """Load a database file, checking its integrity.

    Args:
        path: ``.npz`` written by ``save_database`` or the generator.
        verify: check every array's SHA-256, shape and dtype against the header (default).
        fields: optional subset of field names to load.

    Raises:
        DatabaseError (a ValueError): truncated/corrupted file, checksum mismatch, missing field,
            or not a jaxhsv database -- the message names the field.
        FileNotFoundError: no such file.
    """
    header = read_header(path)
    names = list(header["fields"]) if fields is None else list(fields)
    arrays = {}
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            for k in names:
                meta = header["fields"].get(k)
                if meta is None:
                    raise DatabaseError(f"{path}: field {k!r} is not in the header")
                if k not in z.files:
                    raise DatabaseError(f"{path}: field {k!r} is missing (file truncated?)")
                a = z[k]
                if list(a.shape) != list(meta["shape"]):
                    raise DatabaseError(
                        f"{path}: field {k!r} has shape {list(a.shape)}, header says {meta['shape']}"
                    )
                if verify:
                    if np.lib.format.dtype_to_descr(_le(a.dtype)) != meta["dtype"]:
                        raise DatabaseError(
                            f"{path}: field {k!r} dtype {a.dtype} != {meta['dtype']}"
                        )
                    if sha256_array(a) != meta["sha256"]:
                        raise DatabaseError(
                            f"{path}: field {k!r} fails its SHA-256 check: the file is corrupted"
                        )
                arrays[k] = a
    except DatabaseError:
        raise
    except Exception as exc:
        raise DatabaseError(
            f"{path}: cannot read the arrays ({type(exc).__name__}: {exc}); the file is "
            "truncated or corrupted"
        ) from exc
    return Database(arrays=arrays, header=header)


def model_provenance(model) -> dict:
    """The part of every file's provenance that names the code and the model
    (docs/contract.md §12):
    package, jax and numpy versions, the model's class and parameters (`describe_model`)."""
    import jax

    import jaxhsv

    veh = getattr(model, "vehicle", None)
    return {
        "package": "jaxhsv",
        "package_version": jaxhsv.__version__,
        "jax_version": jax.__version__,
        "numpy_version": np.__version__,
        "model_class": f"{type(model).__module__}.{type(model).__qualname__}",
        "model": describe_model(model),
        "vehicle_class": None if veh is None else type(veh).__qualname__,
    }


def describe_model(model, max_array: int = 4096) -> dict:
    """Flatten a model (an equinox Module tree) into ``{dotted.path: value}`` for provenance.

    Arrays up to ``max_array`` elements are stored as lists; larger ones as their SHA-256.
    Static options (str, bool, int, float, tuples) are stored as they are; other objects by
    ``repr`` or qualified name. Used to detect a resume against a different model/vehicle.
    """
    out = {"__class__": f"{type(model).__module__}.{type(model).__qualname__}"}

    def walk(obj, prefix, depth):
        if depth > 12:
            out[prefix] = repr(obj)[:200]
            return
        if obj is None or isinstance(obj, (bool, int, float, str)):
            out[prefix] = obj
            return
        if isinstance(obj, np.generic):
            out[prefix] = obj.item()
            return
        if hasattr(obj, "shape") and hasattr(obj, "dtype"):
            a = np.asarray(obj)
            out[prefix] = a.tolist() if a.size <= max_array else {"sha256": sha256_array(a)}
            return
        if isinstance(obj, (list, tuple)):
            if all(isinstance(x, (bool, int, float, str)) or x is None for x in obj):
                out[prefix] = list(obj)
            else:
                for i, x in enumerate(obj):
                    walk(x, f"{prefix}[{i}]", depth + 1)
            return
        if isinstance(obj, dict):
            for k, x in obj.items():
                walk(x, f"{prefix}.{k}" if prefix else str(k), depth + 1)
            return
        if dataclasses.is_dataclass(obj):
            if prefix:
                out[prefix + ".__class__"] = type(obj).__qualname__
            for f in dataclasses.fields(obj):
                walk(getattr(obj, f.name), f"{prefix}.{f.name}" if prefix else f.name, depth + 1)
            return
        if callable(obj):
            out[prefix] = (
                f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"
            )
            return
        out[prefix] = repr(obj)[:200]

    walk(model, "", 0)
    return out


def fingerprint(obj) -> str:
    """SHA-256 of the canonical JSON of ``obj`` (used to compare provenance on resume)."""
    raw = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(raw.encode()).hexdigest()
