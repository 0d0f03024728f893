"""Sphinx configuration of the symspiral manual (MyST Markdown pages, API reference from the docstrings).

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (``pip install -e ".[docs]"``); the tests build it
with ``-W`` as well (tests/test_docs.py), so a broken reference, a missing figure or a failing example fails.
"""

project = "symspiral"
author = "symspiral authors"
copyright = "symspiral authors"
release = version = "0.1.0"

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
# the tables the figure scripts write are included into pages, not pages of their own
exclude_patterns = ["_build", "figures/*.md", "README.md"]

myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 4

napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": False}

html_theme = "alabaster"
html_static_path: list = []


# The docstrings write |x| for an absolute value (plain text, read in a terminal); reStructuredText would read it
# as a substitution.  Escape the bars outside literals, leaving table rows alone.
def _escape_bars(app, what, name, obj, options, lines):
    import re

    for k, line in enumerate(lines):
        row = line.strip()
        if "|" not in row or row.startswith("+") or (row.startswith("|") and row.endswith("|") and len(row) > 1):
            continue
        parts = re.split(r"(``.*?``|`[^`]*`)", line)
        lines[k] = "".join(p if p.startswith("`") else p.replace("|", r"\|") for p in parts)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
