"""Every Python block of the README runs on its own, in an empty folder, against the package as imported.

A block preceded by ``<!-- readme-test: skip (reason) -->`` is skipped (e.g. it needs an interactive
display); ``<!-- readme-test: needs MODULE[, MODULE] -->`` skips it where those modules are missing.
"""

import re
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
_BLOCK = re.compile(r"(?:<!-- readme-test: (?P<marker>[^>]*?) -->\n)?```python\n(?P<code>.*?)```", re.S)


def blocks():
    text = README.read_text(encoding="utf-8")
    out = []
    for m in _BLOCK.finditer(text):
        line = text.count("\n", 0, m.start("code")) + 1
        out.append(pytest.param(m.group("marker") or "", m.group("code"), id=f"line{line}"))
    return out


def test_readme_has_python_blocks():
    assert len(blocks()) >= 10


@pytest.mark.parametrize("marker, code", blocks())
def test_readme_block_runs_anywhere(marker, code, tmp_path, monkeypatch):
    if marker.startswith("skip"):
        pytest.skip(marker)
    if marker.startswith("needs "):
        for mod in marker[len("needs "):].split(","):
            pytest.importorskip(mod.strip())
    elif marker:
        raise AssertionError(f"unknown readme-test marker {marker!r}: use 'skip (reason)' or 'needs MODULE'")
    monkeypatch.chdir(tmp_path)  # nothing from the repository's folders is at hand
    matplotlib.use("Agg")
    exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    plt.close("all")
