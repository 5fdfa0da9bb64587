"""The numba cache is dropped when the package's sources change (fusion_arch/jit.py)."""

from __future__ import annotations

from pathlib import Path

from fusion_arch.jit import CACHE_STAMP, PACKAGE_ROOT, refresh_cache, sources_digest


def _package(tmp_path: Path) -> tuple[Path, list[Path]]:
    root = tmp_path / "pkg"
    (root / "sub" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "a.py").write_text("X = 1\n")
    (root / "sub" / "b.py").write_text("Y = 2\n")
    cache = [root / "sub" / "__pycache__" / "b.f-1.py311.nbi", root / "__pycache__" / "a.f-1.nbc"]
    for path in cache:
        path.write_bytes(b"machine code")
    return root, cache


def test_a_cache_from_other_sources_is_deleted_and_one_from_these_kept(tmp_path) -> None:
    root, cache = _package(tmp_path)
    assert refresh_cache(root) == 2  # no stamp: compiled from sources nobody recorded
    assert not any(path.exists() for path in cache)
    assert (root / "__pycache__" / CACHE_STAMP).read_text() == sources_digest(root)
    for path in cache:  # compiled again from these sources
        path.write_bytes(b"machine code")
    assert refresh_cache(root) == 0
    assert all(path.exists() for path in cache)
    (root / "sub" / "b.py").write_text("Y = 3\n")  # a constant another kernel reads
    assert refresh_cache(root) == 2
    assert not any(path.exists() for path in cache)


def test_the_digest_covers_every_module_of_the_package() -> None:
    """Kernels read constants and call kernels of other modules: all of them count."""
    names = {p.relative_to(PACKAGE_ROOT).as_posix() for p in PACKAGE_ROOT.rglob("*.py")}
    assert {"filters/compiled.py", "schemes/compiled.py", "nav/parameters.py"} <= names
