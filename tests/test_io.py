import os
import stat

from jaxhsv.runtime._io import atomic_write_text


def test_atomic_write_is_complete_and_world_readable(tmp_path):
    p = tmp_path / "sub" / "f.json"
    atomic_write_text(p, "{}")
    assert p.read_text() == "{}"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask  # not mkstemp's 0600
    assert [q.name for q in p.parent.iterdir()] == ["f.json"]  # no temp file left behind
