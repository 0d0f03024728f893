"""The extras in pyproject.toml install what the README and the notebooks use."""

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _extras():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]


def _names(reqs, extras, seen=()):
    """Distribution names an extra pulls in, following ``symspiral[...]`` self-references."""
    out = set()
    for r in reqs:
        m = re.match(r"\s*([A-Za-z0-9_.-]+)(\[([^\]]*)\])?", r)
        name, inner = m.group(1).lower(), m.group(3)
        if name == "symspiral":
            for e in inner.split(","):
                if e.strip() not in seen:
                    out |= _names(extras[e.strip()], extras, seen + (e.strip(),))
        else:
            out.add(name)
    return out


def test_notebooks_extra_opens_and_runs_the_notebooks():
    ex = _extras()
    assert {"jupyter", "jupytext", "ipympl", "nbclient", "ipykernel"} <= _names(ex["notebooks"], ex)


def test_all_extra_has_what_the_readme_uses():
    ex = _extras()
    names = _names(ex["all"], ex)
    assert {"tqdm", "dask", "ezdxf", "symengine", "ipympl", "jupytext", "pytest"} <= names
    assert any(r.startswith("dask[distributed]") for r in ex["dask"])  # executor="dask" needs LocalCluster
    readme = (ROOT / "README.md").read_text()
    for extra in re.findall(r'symspiral\[(\w+)\]', readme):
        assert extra in ex, f"the README names the extra [{extra}], which pyproject.toml lacks"
