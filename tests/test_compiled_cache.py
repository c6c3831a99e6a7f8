"""The guard that keeps numba's per-file cache consistent across the hot path's files."""

from __future__ import annotations

import re
from pathlib import Path

from pantomime.numerics import compiled_cache


def make_tree(root):
    (root / "kernels" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "manifold_chart.py").write_text("x = 1\n")
    (root / "dopri5.py").write_text("x = 2\n")
    (root / "kernels" / "cords.py").write_text("x = 3\n")
    cached = [
        root / "__pycache__" / "dopri5.advance-197.py311.1.nbc",
        root / "__pycache__" / "dopri5.advance-197.py311.nbi",
        root / "kernels" / "__pycache__" / "cords.muscle_paths-40.py311.1.nbc",
    ]
    other = root / "__pycache__" / "simulate.cpython-311.pyc"
    for f in [*cached, other]:
        f.write_bytes(b"compiled")
    return cached, other


def test_an_edit_in_one_file_drops_the_compiled_code_of_all(tmp_path):
    cached, other = make_tree(tmp_path)
    assert compiled_cache.refresh(tmp_path)  # first run: no stamp, so no trust in the cache
    assert not any(f.exists() for f in cached) and other.exists()
    for f in cached:
        f.write_bytes(b"compiled again")
    assert not compiled_cache.refresh(tmp_path)  # nothing changed: the cache stays
    assert all(f.exists() for f in cached)
    (tmp_path / "kernels" / "cords.py").write_text("x = 4\n")  # a callee edited, callers not
    assert compiled_cache.refresh(tmp_path)
    assert not any(f.exists() for f in cached) and other.exists()


def test_every_module_with_cached_compiled_code_is_guarded():
    # A compiled function in a file the guard does not hash would keep running its old code
    # after an edit of that file changed a callee (numba checks each function's own file only).
    package = Path(compiled_cache.__file__).resolve().parents[1]
    compiled = {
        path.resolve()
        for path in package.rglob("*.py")
        if re.search(
            r"@(numba\.)?njit|@(numba\.)?jit\(|@internal\b|structref\.register", path.read_text(encoding="utf-8")
        )
    }
    assert len(compiled) >= 6  # dopri5, manifold_chart and the kernels: the search finds them
    guarded = {path.resolve() for path in compiled_cache.compiled_files()}
    assert compiled <= guarded, sorted(str(p.relative_to(package)) for p in compiled - guarded)
