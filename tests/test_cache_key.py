"""The kernel cache key (and checkpoint stamp) must hash every numba source."""

from pathlib import Path

import pytest

import minibots
from minibots import kernels

pytestmark = pytest.mark.unit

PACKAGE = Path(minibots.__file__).parent


def test_every_numba_source_is_hashed():
    numba_files = {str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
                   if "@njit" in p.read_text() or "@physics_jit" in p.read_text()}
    hashed = {f"kernels/{p.name}" for p in (PACKAGE / "kernels").glob("*.py")}
    hashed |= set(kernels._OTHER_SOURCES)
    assert numba_files, "no numba sources found"
    assert numba_files <= hashed, numba_files - hashed
