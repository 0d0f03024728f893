"""The ``python`` blocks of a Markdown page (the README, the manual's pages), and running one on its own.

A block preceded by ``<!-- readme-test: skip (reason) -->`` is skipped (e.g. it needs an interactive display);
``<!-- readme-test: needs MODULE[, MODULE] -->`` skips it where those modules are missing.  Each block runs in
an empty folder (nothing of the repository's folders at hand), against the package as imported.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

_BLOCK = re.compile(r"(?:<!-- readme-test: (?P<marker>[^>]*?) -->\n)?```python\n(?P<code>.*?)```", re.S)


def python_blocks(path: Path, label: str | None = None) -> list:
    """One ``pytest.param(marker, code, name)`` per python block of ``path``, with id ``LABELlineN``."""
    text = Path(path).read_text(encoding="utf-8")
    label = label if label is not None else f"{Path(path).name}:"
    out = []
    for m in _BLOCK.finditer(text):
        line = text.count("\n", 0, m.start("code")) + 1
        out.append(pytest.param(m.group("marker") or "", m.group("code"), f"{Path(path).name}:{line}",
                                id=f"{label}line{line}"))
    return out


def run_block(marker: str, code: str, where: str, folder: Path, monkeypatch) -> None:
    """Run one block in ``folder`` (its own namespace); skip it as its marker says."""
    import matplotlib
    import matplotlib.pyplot as plt

    if marker.startswith("skip"):
        pytest.skip(marker)
    if marker.startswith("needs "):
        for mod in marker[len("needs "):].split(","):
            pytest.importorskip(mod.strip())
    elif marker:
        raise AssertionError(f"{where}: unknown readme-test marker {marker!r}: use 'skip (reason)' or 'needs MODULE'")
    monkeypatch.chdir(folder)  # nothing from the repository's folders is at hand
    matplotlib.use("Agg")
    try:
        exec(compile(code, where, "exec"), {"__name__": "__readme__"})
    finally:
        plt.close("all")
