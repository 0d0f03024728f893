"""Every notebook executes (jupytext percent-format sources run through nbclient).

The notebooks are ``notebooks/NN_name.py`` in jupytext's percent format (see notebooks/README.md): each is
converted to a notebook in memory and executed top to bottom in a fresh kernel, cwd ``notebooks/``.
A cell that raises fails the test with the cell's traceback.
"""

from __future__ import annotations

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))

jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")


def test_the_notebooks_are_there():
    names = [p.stem for p in NOTEBOOKS]
    assert names == ["00_derivation", "01_fig2", "02_fig3", "03_fig4", "04_fig5", "05_timing", "06_ph_lcg",
                     "07_new_family", "08_ph_quintics", "09_fitting", "10_editors"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    nb = jupytext.read(path)
    from jupyter_client import KernelManager

    # the kernel's sockets are files of this test's own folder (ipc), not TCP ports: a port the client
    # picked as free could be taken by another test's kernel or cluster before the kernel bound it
    # ("Kernel died before replying to kernel_info": zmq "Address already in use" on a loaded CI run)
    km = KernelManager(kernel_name="python3", transport="ipc", ip=str(tmp_path / "kernel"))
    client = nbclient.NotebookClient(nb, km=km, timeout=600,  # per cell, a hang guard (loaded CI: generous)
                                     kernel_name="python3",
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    # plots come inline
    if path.stem not in ("00_derivation",):
        images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                  if "image/png" in o.get("data", {})]
        assert images, f"{path.stem} shows no figure"
