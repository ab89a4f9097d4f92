"""The on-disk caches a library user can turn on: JAX's persistent compilation cache and the
library's store of exported programs (``jaxhsv._compile.aot``), in one private folder.

With them on, a script's second run loads the compiled programs of its first run instead of
compiling them again (a user's own ``jax.jit`` of trim, linearize and eigenvalues included). Both
hold executable content: a folder that someone else owns, or that others can write to, could
be used to run code as the user, so such a folder is refused with one warning and nothing is
read from it.
"""

import os
import stat
import warnings


def default_dir() -> str:
    """``$JAXHSV_CACHE_DIR`` if set (``off`` means no cache), else ``~/.cache/jaxhsv/xla``."""
    return os.environ.get(
        "JAXHSV_CACHE_DIR", os.path.join(os.path.expanduser("~"), ".cache", "jaxhsv", "xla"))


def trusted_dir(path: str) -> str | None:
    """Why ``path`` must not be used as a cache (owned by another user, or writable by group or
    others), or None when it is safe. A missing folder is safe (it is created private)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    if not stat.S_ISDIR(st.st_mode):
        return f"{path} is not a directory"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"{path} is owned by uid {st.st_uid}, not by this user (uid {os.getuid()})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"{path} is writable by group or others (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def enable_compilation_cache(path: str | os.PathLike | None = None) -> str | None:
    """Turn on JAX's persistent compilation cache and the library's program store.

    Args:
        path: the cache folder (default `default_dir`: ``$JAXHSV_CACHE_DIR`` or
            ``~/.cache/jaxhsv/xla``; the string ``off`` turns both caches off). Created with
            mode 0700 if missing. Every program is cached, however short its compile.

    Returns:
        The folder in use, or None when the caches stay off (``off``, or an untrusted folder:
        owned by someone else or writable by group/others, which gives one ``UserWarning``).

    Call it before the first compile. The CLI calls it on every run.
    """
    import jax

    path = default_dir() if path is None else os.fspath(path)
    if not path or path.lower() == "off":
        return None
    path = os.path.abspath(os.path.expanduser(path))
    for p in (path, os.path.join(path, "exported")):
        why = trusted_dir(p)
        if why is not None:
            warnings.warn(f"jaxhsv: not using the compilation cache: {why}; compiling without "
                          "a cache (set JAXHSV_CACHE_DIR to a private folder)", UserWarning,
                          stacklevel=2)
            return None
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
    except OSError as exc:
        warnings.warn(f"jaxhsv: not using the compilation cache: cannot create {path}: {exc}",
                      UserWarning, stacklevel=2)
        return None
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    from . import aot as _aot

    _aot.enable(os.path.join(path, "exported"))
    return path
