"""The benchmark runner (benchmarks/run_all.py): results per part, one error line on running out of memory."""

from __future__ import annotations

import importlib.util
import pathlib
import sys

import pytest

BENCH = pathlib.Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name):
    sys.path.insert(0, str(BENCH))
    spec = importlib.util.spec_from_file_location(f"_bench_{name}", BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_memory_error_is_one_error_line_and_finished_parts_are_kept(tmp_path, monkeypatch, capsys):
    run_all = _load("run_all")
    import suite

    solves = suite.bench_solves
    monkeypatch.setattr(suite, "bench_solves", lambda **kw: solves(sizes=(7,), budget=0.01, backends=["numpy"]))

    def scaling(**kw):
        raise MemoryError("Unable to allocate 17.0 GiB for an array with shape (6, 3072, 20000)")

    monkeypatch.setattr(suite, "bench_scaling", scaling)
    assert run_all.main(["--quick", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: out of memory during b. scaling"), err
    assert "a. solves" in err[0] and str(tmp_path) in err[0]
    part = (tmp_path / "partial-quick.md").read_text()
    assert "## a. Solves" in part and "## b." not in part


def test_other_errors_are_not_hidden(tmp_path, monkeypatch):
    run_all = _load("run_all")
    import suite

    def broken(**kw):
        raise ValueError("a bug")

    monkeypatch.setattr(suite, "bench_solves", broken)
    with pytest.raises(ValueError, match="a bug"):
        run_all.main(["--quick", "--out", str(tmp_path)])
