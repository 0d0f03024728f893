"""Every Python block of the README runs on its own, in an empty folder, against the package as imported.

Markers and the way a block runs: ``tests/_markdown_blocks.py`` (the manual's pages run the same way,
``tests/test_docs.py``).
"""

from pathlib import Path

import pytest

from _markdown_blocks import python_blocks, run_block

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_has_python_blocks():
    assert python_blocks(README)  # the tour at least; the manual's pages hold the rest (tests/test_docs.py)


@pytest.mark.parametrize("marker, code, where", python_blocks(README, label=""))
def test_readme_block_runs_anywhere(marker, code, where, tmp_path, monkeypatch):
    run_block(marker, code, where, tmp_path, monkeypatch)
