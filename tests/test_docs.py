"""The manual in ``docs/`` builds with warnings as errors, and every ``python`` block of its pages runs.

The build is Sphinx with MyST Markdown pages and the API reference from the docstrings (``docs/conf.py``); a
broken cross-reference, a missing figure or included table, or a docstring that does not parse fails it, and the
failure names the page.  The blocks run like the README's (``tests/_markdown_blocks.py``), each from an empty
folder outside the repository; a failing block's test id names the page and line.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from _markdown_blocks import python_blocks, run_block

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.glob("*.md") if p.name != "README.md")  # docs/README.md: notes on building

pytest.importorskip("sphinx", reason="the docs build needs sphinx (pip install -e '.[docs]')")
pytest.importorskip("myst_parser", reason="the docs build needs myst-parser (pip install -e '.[docs]')")


def sphinx_build(src: Path, out: Path) -> subprocess.CompletedProcess:
    """``sphinx-build -W --keep-going`` of ``src`` into ``out`` (HTML), the package importable as in the tests."""
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           "-d", str(out / ".doctrees"), str(src), str(out / "html")],
                          capture_output=True, text=True, env=env, timeout=600)


def test_the_pages_are_there():
    names = {p.stem for p in PAGES}
    assert {"index", "install", "tour", "solving", "families", "verification", "export", "fitting", "ph_lcg",
            "cli", "figures", "benchmarks", "internals", "security", "api"} <= names


def test_the_manual_builds_without_warnings(tmp_path):
    res = sphinx_build(DOCS, tmp_path)
    assert res.returncode == 0, f"sphinx-build -W failed:\n{res.stderr[-6000:]}"
    html = tmp_path / "html"
    for page in PAGES:
        assert (html / f"{page.stem}.html").is_file(), page.name
    # the figures and the tables the scripts write are in the pages, not retyped
    assert (html / "_images" / "kuroda_fig4.png").is_file()
    figures = (html / "figures.html").read_text(encoding="utf-8")
    timing = (DOCS / "figures" / "timing.md").read_text(encoding="utf-8")
    assert "Ratio reduced / full" in figures and "Ratio reduced / full" in timing
    api = (html / "api.html").read_text(encoding="utf-8")
    assert "interpolate" in api and "Parameters" in api  # the numpy-style sections were read


def test_a_broken_page_fails_the_build_and_is_named(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(DOCS / "conf.py", src / "conf.py")
    (src / "index.md").write_text("# Top\n\n```{toctree}\nbroken\n```\n", encoding="utf-8")
    (src / "broken.md").write_text("# Broken\n\n![a figure](figures/not_there.png)\n\nSee {ref}`no-such-label`.\n",
                                   encoding="utf-8")
    res = sphinx_build(src, tmp_path / "out")
    assert res.returncode != 0
    assert "broken.md" in res.stderr and "not_there.png" in res.stderr and "no-such-label" in res.stderr


BLOCKS = [b for page in PAGES for b in python_blocks(page)]


def test_the_pages_have_examples():
    assert len(BLOCKS) >= 10


@pytest.mark.parametrize("marker, code, where", BLOCKS)
def test_page_block_runs_anywhere(marker, code, where, tmp_path, monkeypatch):
    run_block(marker, code, where, tmp_path, monkeypatch)


def test_the_extras_install_the_docs_build():
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]

    def names(reqs):
        return {r.split(">")[0].split("=")[0].split(";")[0].split("[")[0].strip().lower() for r in reqs}

    assert {"sphinx", "myst-parser"} <= names(extras["docs"])
    assert {"sphinx", "myst-parser", "pytest-xdist"} <= names(extras["test"])  # the test run builds the manual
    assert any("docs" in r and r.startswith("symspiral[") for r in extras["all"])


_PATH = __import__("re").compile(r"`((?:symspiral|benchmarks|paper_figures|notebooks|tests|docs|examples|\.ci)/[\w/.\-]+)`")


@pytest.mark.parametrize("page", PAGES + [ROOT / "README.md"], ids=lambda p: p.name)
def test_the_files_a_page_names_exist(page):
    text = page.read_text(encoding="utf-8")
    elsewhere = {"tests/call-test.c"}  # libspiro's test program, named as the source of its six test paths
    missing = sorted({m for m in _PATH.findall(text) if m not in elsewhere and not (ROOT / m.rstrip("/.")).exists()})
    assert not missing, f"{page.name} names files that do not exist: {missing}"
