"""The kernel cache key (and checkpoint stamp) must hash every numba source: all numba code
lives in minibots/kernels/, and the kernels import from outside it only the numba-free
constant modules the key also hashes."""

import ast
from pathlib import Path

import pytest

import minibots
from minibots import kernels

pytestmark = pytest.mark.unit

PACKAGE = Path(minibots.__file__).parent
KERNELS = PACKAGE / "kernels"
NUMBA_MARKS = ("@njit", "@intrinsic", "prange", "@jit(")


def _module_of(path: Path) -> str:
    return ".".join(("minibots",) + path.relative_to(PACKAGE).with_suffix("").parts)


def _imported(path: Path) -> set[str]:
    """The minibots modules a source file imports (relative imports resolved)."""
    package = _module_of(path).rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            for alias in node.names:   # "from . import layout" names a module
                found.add(f"{name}.{alias.name}")
            found.add(name)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return {n for n in found if n.startswith("minibots")}


def test_numba_code_lives_only_in_the_kernels_package():
    outside = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
               if KERNELS not in p.parents and any(m in p.read_text() for m in NUMBA_MARKS)]
    assert outside == []
    assert any("@njit" in p.read_text() for p in KERNELS.rglob("*.py"))


def test_kernels_import_from_outside_only_the_hashed_constant_modules():
    folded = {_module_of(PACKAGE / name) for name in kernels.FOLDED_CONSTANTS}
    modules = {_module_of(p) for p in PACKAGE.rglob("*.py")}
    for path in KERNELS.rglob("*.py"):
        outside = {m for m in _imported(path) & modules
                   if not m.startswith("minibots.kernels") and m != "minibots"}
        assert outside <= folded, (path.name, outside - folded)


def test_the_key_changes_with_a_folded_constant_module(monkeypatch):
    """Editing rules.py changes the key (it reads the files' bytes)."""
    real = Path.read_bytes

    def edited(self):
        data = real(self)
        return data + b"\n# edit" if self.name == "rules.py" else data
    before = kernels._source_key()
    monkeypatch.setattr(Path, "read_bytes", edited)
    assert kernels._source_key() != before


def test_the_folded_constant_modules_are_numba_free_ground_floor():
    """The folded modules import no other minibots module, no numba and no file format
    (yaml): editing a file-format module, a calibration's header, say, keeps the key."""
    for name in kernels.FOLDED_CONSTANTS:
        path = PACKAGE / name
        tree = ast.parse(path.read_text())
        imported = {alias.name.split(".")[0] for node in ast.walk(tree)
                    if isinstance(node, ast.Import) for alias in node.names}
        imported |= {(node.module or "").split(".")[0] for node in ast.walk(tree)
                     if isinstance(node, ast.ImportFrom) and not node.level}
        assert _imported(path) == set() and not imported & {"numba", "yaml", "minibots"}, name


def test_the_key_ignores_the_move_calibration_file_format(monkeypatch):
    """Editing motion/move_calibration.py (the YAML format of the cell moves' calibration)
    leaves the key, and so the compiled kernels, as they are."""
    real = Path.read_bytes

    def edited(self):
        data = real(self)
        return data + b"\n# edit" if self.name == "move_calibration.py" else data
    before = kernels._source_key()
    monkeypatch.setattr(Path, "read_bytes", edited)
    assert kernels._source_key() == before
