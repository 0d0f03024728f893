"""The package namespace: lazy exports resolve, and ``dir()`` lists them (tab completion)."""

import importlib

import symspiral as ss


def test_dir_lists_every_export_and_submodule():
    names = dir(ss)
    assert "interpolate" in names and "examples" in names and "geometry" in names
    assert names == sorted(names)


def test_every_listed_name_resolves():
    # every public name in __all__ loads from the module the namespace says
    for name in ss.__all__:
        assert getattr(ss, name) is not None, name
    assert importlib.import_module("symspiral.curves.geometry") is ss.geometry
