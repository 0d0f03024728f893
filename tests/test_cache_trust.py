"""The kernel cache is trusted only for what it built: private folder, recorded hashes, rebuilds."""

import ctypes
import os
import stat
import warnings

import pytest

from symspiral.numeric import cbuild

needs_cc = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler")

CODE = "double cache_trust_probe(double x) { return 3.0 * x + 1.0; }\n"


def _call(path, x=2.0):
    f = ctypes.CDLL(str(path)).cache_trust_probe
    f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    return f(x)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "sub" / "cache"
    monkeypatch.setenv("SYMSPIRAL_CACHE", str(folder))
    monkeypatch.setattr(cbuild, "_FOLDERS", {})
    return folder


@needs_cc
def test_new_cache_is_private_and_records_the_hash(cache):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lib = cbuild.compile_library(CODE, stem="cache_trust_probe")
    assert lib.parent == cache
    assert stat.S_IMODE(os.stat(cache).st_mode) == 0o700
    record = lib.with_name(lib.name + ".sha256").read_text().strip()
    import hashlib

    assert record == hashlib.sha256(lib.read_bytes()).hexdigest()
    assert cbuild.trusted_library(lib)
    assert _call(lib) == 7.0


@needs_cc
def test_tampered_library_is_rebuilt_not_loaded(cache):
    lib = cbuild.compile_library(CODE, stem="cache_trust_probe")
    good = lib.read_bytes()
    # another shared object, put in its place (what an attacker with write access would do)
    evil = cbuild.compile_library(CODE.replace("3.0 * x + 1.0", "-1.0"), stem="cache_trust_other")
    os.replace(evil, lib)
    assert not cbuild.trusted_library(lib)
    with pytest.warns(cbuild.CacheWarning, match="not the one recorded"):
        again = cbuild.compile_library(CODE, stem="cache_trust_probe")
    assert again == lib and cbuild.trusted_library(lib)
    assert lib.read_bytes() == good  # deterministic build: the same bytes as before
    assert _call(lib) == 7.0


@needs_cc
def test_one_flipped_byte_fails_the_check(cache):
    lib = cbuild.compile_library(CODE, stem="cache_trust_probe")
    data = bytearray(lib.read_bytes())
    data[len(data) // 2] ^= 0xFF
    lib.write_bytes(bytes(data))
    assert not cbuild.trusted_library(lib)


@needs_cc
def test_library_writable_by_others_is_not_trusted(cache):
    lib = cbuild.compile_library(CODE, stem="cache_trust_probe")
    os.chmod(lib, 0o777)
    assert not cbuild.trusted_library(lib)
    with pytest.warns(cbuild.CacheWarning, match="permissions"):
        cbuild.compile_library(CODE, stem="cache_trust_probe")
    assert cbuild.trusted_library(lib)


@needs_cc
@pytest.mark.parametrize("mode", [0o777, 0o770, 0o1777])
def test_cache_writable_by_others_is_replaced_by_a_private_folder(cache, mode):
    cache.mkdir(parents=True)
    os.chmod(cache, mode)
    with pytest.warns(cbuild.CacheWarning, match="writable by group or others"):
        lib = cbuild.compile_library(CODE, stem="cache_trust_probe")
    assert lib.parent != cache and not any(cache.iterdir())
    st = os.stat(lib.parent)
    assert stat.S_IMODE(st.st_mode) == 0o700 and st.st_uid == os.getuid()
    assert _call(lib) == 7.0
    with warnings.catch_warnings():  # one warning per process, then the same private folder
        warnings.simplefilter("error")
        assert cbuild.compile_library(CODE, stem="cache_trust_probe") == lib


@pytest.mark.skipif(not hasattr(os, "getuid") or os.getuid() != 0, reason="needs root to chown")
def test_cache_owned_by_someone_else_is_not_used(cache):
    cache.mkdir(parents=True, mode=0o700)
    os.chown(cache, 12345, 12345)
    with pytest.warns(cbuild.CacheWarning, match="owned by another user"):
        folder = cbuild.cache_folder()
    assert folder != cache


def test_cache_path_that_is_a_file_is_not_used(tmp_path, monkeypatch):
    f = tmp_path / "file"
    f.write_text("x")
    monkeypatch.setenv("SYMSPIRAL_CACHE", str(f))
    monkeypatch.setattr(cbuild, "_FOLDERS", {})
    with pytest.warns(cbuild.CacheWarning, match="not a folder"):
        assert cbuild.cache_folder() != f


def test_whole_solve_module_and_manifests_are_trusted_only_as_built(tmp_path, monkeypatch):
    """The compiled whole-solve module is loaded only when its file is the one recorded at its build
    (a flipped byte means a rebuild, never a load); a kernel manifest that others may write is ignored."""
    import os
    import subprocess
    import sys

    from symspiral.numeric.cbuild import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler")
    cache = tmp_path / "cache"
    env = dict(os.environ, SYMSPIRAL_CACHE=str(cache))
    code = ("import numpy as np, symspiral as ss\n"
            "import symspiral.codegen.whole_solve as ws\n"
            # private: no option sets the module built at install time aside (only then is the cached one loaded)
            "ws._prebuilt = lambda family: None\n"
            "from symspiral.codegen.whole_solve import compiled_available\n"
            "a = np.linspace(0, 2, 7)\n"
            "sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.3 * a)[:, None])\n"
            "sp.position(np.linspace(0, sp.length, 3))\n"  # the curve kernel: recorded in a manifest
            "print(compiled_available()[0], sp.converged)")
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert first.returncode == 0, first.stderr
    assert first.stdout.split() == ["True", "True"]
    (mod,) = [p for p in cache.glob("_symspiral_whole_*") if p.suffix not in (".c", ".sha256")]
    data = bytearray(mod.read_bytes())
    data[len(data) // 2] ^= 0xFF
    mod.write_bytes(bytes(data))
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert second.returncode == 0, second.stderr
    assert second.stdout.split() == ["True", "True"]
    assert mod.read_bytes() != bytes(data)  # rebuilt, not loaded
    manifests = list(cache.glob("manifest-*.json"))
    assert manifests
    from symspiral.codegen import store

    monkeypatch.setenv("SYMSPIRAL_CACHE", str(cache))  # restored after the test (a cache set by the caller too)
    try:
        store.fingerprint.cache_clear()
        assert store.lookup("family logspiral") is not None  # trusted as written
        for m in manifests:
            os.chmod(m, 0o666)
        assert store.lookup("family logspiral") is None  # others may write it: ignored
    finally:
        monkeypatch.undo()  # the caller's SYMSPIRAL_CACHE (or none) back
        store.fingerprint.cache_clear()


def test_source_digest_memo_is_trusted_only_when_private(cache, tmp_path, monkeypatch):
    """The store's digest of the generating sources is kept under their stat signature; a changed file
    (size or time) is hashed again, and a memo others may write is ignored.  Seen through the store's
    fingerprint (recomputed after each cache_clear, as in a new process)."""
    from symspiral.codegen import store

    src = tmp_path / "gen.c"
    src.write_text("int a;\n")
    # private: no option points the store at other sources than the package's own
    monkeypatch.setattr(store, "_source_files", lambda: [str(src)])

    def fingerprint():
        store.fingerprint.cache_clear()
        return store.fingerprint()

    try:
        d1 = fingerprint()
        assert fingerprint() == d1  # from the memo
        st = os.stat(src)
        src.write_text("int b;\n")  # same size
        os.utime(src, ns=(st.st_atime_ns, st.st_mtime_ns + 1000))
        d2 = fingerprint()
        assert d2 != d1
        # a memo writable by others is not read: tamper with the digest recorded for the current signature
        memos = sorted(cache.glob("sources-*.txt"), key=lambda m: os.stat(m).st_mtime_ns)
        assert len(memos) == 2  # one per signature
        memo = memos[-1]  # the current signature's
        text = memo.read_text()
        digest = text.split()[-1]
        memo.write_text(text.replace(digest, "0" * 64))
        os.chmod(memo, 0o600)
        assert fingerprint() not in (d1, d2)  # a private memo is the user's own: taken
        os.chmod(memo, 0o666)
        assert fingerprint() == d2  # others may write it: hashed again
    finally:
        store.fingerprint.cache_clear()


def test_compiler_identity_memo_is_trusted_only_when_private(cache, tmp_path, monkeypatch):
    """The compiler's identity is kept under its executable's signature; a memo others may write is ignored."""
    exe = tmp_path / "fakecc"
    exe.write_text("#!/bin/sh\necho 'fakecc 1.0'\n")
    os.chmod(exe, 0o755)
    monkeypatch.setenv("PATH", str(tmp_path) + os.pathsep + os.environ.get("PATH", ""))
    # private: the identity is an input of every cache key (library_key) but is only readable here;
    # cache_clear stands for a new process
    cbuild._compiler_id.cache_clear()
    try:
        assert cbuild._compiler_id("fakecc") == "fakecc 1.0"
        (memo,) = cache.glob("compiler-*.txt")
        memo.write_text(memo.read_text().replace("fakecc 1.0", "tampered"))
        os.chmod(memo, 0o600)
        cbuild._compiler_id.cache_clear()
        assert cbuild._compiler_id("fakecc") == "tampered"  # the user's own private file
        os.chmod(memo, 0o666)
        cbuild._compiler_id.cache_clear()
        assert cbuild._compiler_id("fakecc") == "fakecc 1.0"  # writable by others: run again
    finally:
        cbuild._compiler_id.cache_clear()
