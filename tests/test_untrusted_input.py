"""Untrusted input: constraint strings and spline files are data, never code; every input is checked.

Injection strings must be refused with an InputError and never run (each tries to create a
sentinel file); bad inputs of many kinds must end the command line in exit 2 with one ``error:``
line, no traceback, no warning, no partial output, and an existing output file untouched.
"""

import json
import os
import stat
import subprocess
import sys
import warnings

import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral.cli import main
from symspiral.errors import InputError
from symspiral.core.expr import MAX_DEPTH, MAX_LENGTH, parse_expression, to_text
from symspiral.io import write_atomic

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _ellipse():
    a = np.array([0.0, 0.45, 1.1, 1.6, 2.3, 2.75, 3.3])
    return np.c_[3.0 * np.cos(a), 1.8 * np.sin(a)]


def injections(sentinel: str) -> list:
    """Strings that would run code (creating ``sentinel``) if they were evaluated as Python."""
    s = repr(str(sentinel))
    touch = f"__import__('pathlib').Path({s}).touch()"
    return [
        f"theta_0 - 0.1 + 0*{touch}",
        touch,
        f"__import__('os').system('touch ' + {s})",
        f"rho_0.__class__.__mro__[1].__subclasses__()",
        "rho_0.__class__",
        f"rho_0 + (lambda: {touch})()",
        f"[{touch} for _ in (1,)]",
        f"{{{touch} for _ in (1,)}}",
        f"sum({touch} for _ in (1,))",
        f"f'{{{touch}}}'",
        f"rho_0 + (x := {touch})",
        f"sin(*[{touch}])",
        f"sin(**{{'x': {touch}}})",
        f"rho_0[{touch}]",
        f"open({s}, 'w')",
        f"exec('import pathlib; pathlib.Path({s}).touch()')",
        f"eval({touch!r})",
        f"getattr(rho_0, '__class__')",
        f"__builtins__",
        f"rho_0 if {touch} else 1",
        f"rho_0 and {touch}",
        f"rho_0; {touch}",
        f"sin(theta_0).func({touch})",
        f"Symbol('x')",
        f"Function('f')(rho_0)",
        "sympify('1')",
        f"rho_0 - 1\n{touch}",
        "(" * (MAX_DEPTH + 5) + "rho_0" + ")" * (MAX_DEPTH + 5),
        "(" * 10000 + "rho_0" + ")" * 10000,
        "-" * 100000 + "rho_0",
        " + ".join(["rho_0"] * 2000),
        "9**9**9**9",
        "rho_0 - 10**10**10",
        "rho_0 - 1e999",
        "rho_0 - 2j",
        "rho_0 - True",
        "rho_0 - 'abc'",
        "rho_0 - None",
        "rho_0 @ rho_0",
        "rho_0 ^ 2",
    ]


@pytest.fixture
def sentinel(tmp_path):
    path = tmp_path / "SENTINEL"
    yield path
    assert not path.exists(), "an expression was executed"


def test_the_sentinel_detects_evaluation(tmp_path):
    """The attack works on sympify (so the tests below can fail): evaluating the string runs it."""
    path = tmp_path / "SENTINEL"
    sp.sympify(injections(path)[1])
    assert path.exists()


def test_injections_are_refused_by_the_parser(sentinel):
    names = {n: sp.Symbol(n, real=True) for n in ("rho_0", "rho_1", "ds_0", "theta_0")}
    cases = injections(sentinel)
    assert len(cases) >= 20
    for text in cases:
        with pytest.raises(InputError, match="expression"):
            parse_expression(text, names)


def test_injections_are_refused_by_interpolate(sentinel):
    p = _ellipse()
    for text in injections(sentinel):
        with pytest.raises(InputError):
            ss.interpolate(p, end_tangents="free", constraints=[text])


@pytest.mark.parametrize("text, token", [
    ("rho_0.__class__", "attribute access"),
    ("__import__('os')", "__import__"),
    ("rho_0[0]", "subscripts"),
    ("lambda: 1", "lambda"),
    ("rho_0 ^ 2", "^"),
    ("foo + 1", "'foo'"),
    ("(x := 1)", "assignments"),
    ("rho_0 - 10**1000", "10**1000"),
    ("rho_0" + " + rho_0" * 400, f"longer than {MAX_LENGTH}"),
])
def test_error_names_the_offending_token(text, token):
    with pytest.raises(InputError) as exc:
        parse_expression(text, {"rho_0": sp.Symbol("rho_0")})
    assert token in str(exc.value)


def test_valid_expressions_build_the_same_sympy_expression():
    r0, r1, d0, t0 = (sp.Symbol(n, real=True) for n in ("rho_0", "rho_1", "ds_0", "theta_0"))
    names = {"rho_0": r0, "rho_1": r1, "ds_0": d0, "theta_0": t0}
    cases = {
        "rho_0 - 2*rho_1": r0 - 2 * r1,
        "sin(theta_0)**2 + abs(rho_0) - pi/3": sp.sin(t0) ** 2 + sp.Abs(r0) - sp.pi / 3,
        "atan2(rho_1, ds_0) - 1e-3": sp.atan2(r1, d0) - sp.Float(1e-3),
        "-(rho_0)**(1/3) + exp(ds_0) * log(rho_1) / sqrt(2)": -r0 ** sp.Rational(1, 3) + sp.exp(d0) * sp.log(r1) / sp.sqrt(2),
        "+tan(cos(theta_0)) - E": sp.tan(sp.cos(t0)) - sp.E,
    }
    for text, want in cases.items():
        assert sp.simplify(parse_expression(text, names) - want) == 0, text


def test_printed_expressions_parse_back():
    """What the spline JSON stores (sympy's printed form) is in the language: random expressions
    built from its vocabulary round-trip exactly."""
    rng = np.random.default_rng(7)
    syms = [sp.Symbol(n, real=True) for n in ("rho_0", "rho_1", "ds_0", "theta_0")]
    names = {s.name: s for s in syms}
    unary = [sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.sqrt, sp.Abs]

    def rand(depth):
        if depth == 0 or rng.random() < 0.25:
            return syms[rng.integers(4)] if rng.random() < 0.7 else sp.Float(rng.normal()) if rng.random() < 0.5 \
                else sp.Rational(int(rng.integers(1, 9)), int(rng.integers(1, 9)))
        k = rng.integers(6)
        a, b = rand(depth - 1), rand(depth - 1)
        return [a + b, a - b, a * b, a / (b + 3), a ** int(rng.integers(-3, 4)), unary[rng.integers(7)](a)][k] \
            if k < 5 else sp.atan2(a, b)

    for _ in range(60):
        e = rand(4)
        if e.has(sp.zoo, sp.nan, sp.oo, sp.I):
            continue
        back = parse_expression(to_text(e), names)
        at = {x: sp.Float(v, 30) for x, v in zip(syms, (0.7, 1.3, 0.4, 0.2))}
        a, b = complex(e.evalf(30, subs=at)), complex(back.evalf(30, subs=at))
        assert abs(a - b) <= 1e-25 * max(1.0, abs(a)), to_text(e)  # the same function
        assert sorted(map(float, back.atoms(sp.Float))) == sorted(map(float, e.atoms(sp.Float)))  # same doubles
        assert back.free_symbols == e.free_symbols
        assert {type(f) for f in back.atoms(sp.Function)} == {type(f) for f in e.atoms(sp.Function)}


def test_sympy_expressions_outside_the_language_are_refused():
    lay_p = _ellipse()
    with pytest.raises(InputError, match="cosh"):
        ss.interpolate(lay_p, end_tangents="free", constraints=[sp.cosh(sp.Symbol("rho_0")) - 2])
    with pytest.raises(InputError, match="string or a sympy expression"):
        ss.interpolate(lay_p, end_tangents="free", constraints=[ss.Equation(3.0)])


# ---------------------------------------------------------------- files and the command line
@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A solved spline with a user equation (JSON), a clothoid spline, and a CSV of the points."""
    d = tmp_path_factory.mktemp("untrusted")
    sp_ = ss.interpolate(_ellipse(), end_tangents="free", tangents={0: 1.6443272281202665},
                         constraints=["rho_6 - 0.9*rho_0"], tol=1e-14)
    (d / "s.json").write_text(sp_.to_json())
    t = np.linspace(0, 2.5, 7)
    cl = ss.interpolate(np.c_[t, np.sin(t)], kind="clothoid", tol=1e-13)
    (d / "c.json").write_text(cl.to_json())
    np.savetxt(d / "pts.csv", _ellipse(), delimiter=",", header="x,y", comments="")
    return d


def _edit(files, tmp_path, name="s.json", **changes):
    d = json.loads((files / name).read_text())
    for k, f in changes.items():
        d[k] = f(d[k])
    out = tmp_path / "edited.json"
    out.write_text(json.dumps(d))
    return str(out)


def _raw(tmp_path, content, name="in.txt"):
    path = tmp_path / name
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return str(path)


def _fifo(tmp_path):
    path = tmp_path / "fifo"
    os.mkfifo(path)
    return str(path)


def _cases():
    """(name, function tmp_path, files -> argv with OUT for the output path) of bad inputs."""
    S = lambda *a: lambda t, f: ["solve", str(f / "pts.csv"), "-o", "OUT", *a]  # noqa: E731
    P = lambda content: lambda t, f: ["solve", _raw(t, content), "-o", "OUT"]  # noqa: E731
    V = lambda **ch: lambda t, f: ["verify", _edit(f, t, **ch)]  # noqa: E731
    deep = "[" * 100000 + "]" * 100000
    inj = "theta_0 - 0.1 + 0*__import__('pathlib').Path('SENTINEL_CLI').touch()"

    def injected(d):
        d = list(d)
        d[-1] = dict(d[-1], expr=inj)
        return d

    return [
        ("missing file", lambda t, f: ["solve", str(t / "nope.csv"), "-o", "OUT"]),
        ("folder as input", lambda t, f: ["solve", str(t), "-o", "OUT"]),
        ("binary input", P(bytes(range(256)))),
        ("NUL bytes", P("0,0\n\x001,1\n")),
        ("empty input", P("")),
        ("one column", P("1\n2\n3\n")),
        ("text", P("x,y\nfoo,bar\n")),
        ("CSV nan", P("0,0\n1,nan\n2,1\n")),
        ("CSV inf", P("0,0\n1,inf\n2,1\n")),
        ("bad JSON", P('{"points": [[0, 0], [1, 1]')),
        ("JSON strings", P('{"points": [["0", "0"], ["1", "1"], ["2", "0"]]}')),
        ("JSON booleans", P('{"points": [[0, 0], [true, 1], [2, 0]]}')),
        ("JSON null", P('{"points": [[0, 0], [null, 1], [2, 0]]}')),
        ("JSON huge int", P('{"points": [[0, 0], [1' + "0" * 400 + ', 1], [2, 0]]}')),
        ("JSON NaN", P('{"points": [[0, 0], [NaN, 1], [2, 0]]}')),
        ("JSON deep", P(deep)),
        ("JSON triples", P('{"points": [[0, 0, 0], [1, 1, 1]]}')),
        ("JSON ragged", P('{"points": [[0, 0], [1], [2, 0]]}')),
        ("JSON no points", P('{"pts": []}')),
        ("JSON object points", P('{"points": {"a": 1}}')),
        ("duplicate points", P("0,0\n1,1\n1,1\n2,0\n")),
        # collinear points are a straight line for kind="auto": an error for the log spiral
        ("collinear", lambda t, f: ["solve", _raw(t, "0,0\n1,1\n2,2\n"), "-o", "OUT", "--kind", "logspiral"]),
        ("tangent nan", S("--tangent", "2=nan", "--end-tangents", "free")),
        ("tangent nan, square system", S("--tangent", "2=nan")),
        ("tangent index text", S("--tangent", "x=1")),
        ("tangent huge index", S("--tangent", "1" + "0" * 400 + "=1")),
        ("radius wrong sign, square system", S("--radius", "2=-1")),
        ("radius zero", S("--radius", "2=0", "--end-tangents", "free")),
        ("radius inf", S("--radius", "2=inf", "--end-tangents", "free")),
        ("radius huge", S("--radius", "2=1e400", "--end-tangents", "free")),
        ("tol -1", S("--tol", "-1")),
        ("tol 0", S("--tol", "0")),
        ("tol inf", S("--tol", "inf")),
        ("tol nan", S("--tol", "nan")),
        ("tol 1e300", S("--tol", "1e300")),
        ("maxiter 0", S("--maxiter", "0")),
        ("maxiter -1", S("--maxiter", "-1")),
        ("maxiter huge", S("--maxiter", "10" * 20)),
        ("segments huge", S("--segments-per-span", "1000000")),
        ("segments 0", S("--segments-per-span", "0")),
        ("merge out of range", S("--merge", "99")),
        ("merge text", S("--merge", "a")),
        ("multiplicity 3", S("--multiplicity", "1,3,1,1,1,1,1")),
        ("constraint injection", S("--constraint", inj, "--end-tangents", "free")),
        ("constraint xor", S("--constraint", "rho_0 ^ 2", "--end-tangents", "free")),
        ("constraint deep", S("--constraint", "(" * 5000 + "rho_0" + ")" * 5000, "--end-tangents", "free")),
        ("kind unknown", S("--kind", "bogus")),
        ("kind lac nan", S("--kind", "lac:nan")),
        ("end tangents text", S("--end-tangents", "a,b")),
        ("span kind out of range", S("--span-kind", "99=clothoid")),
        ("output is a folder", lambda t, f: ["solve", str(f / "pts.csv"), "-o", str(t)]),
        ("output is a FIFO", lambda t, f: ["solve", str(f / "pts.csv"), "-o", _fifo(t)]),
        ("output is a device", lambda t, f: ["solve", str(f / "pts.csv"), "-o", os.devnull]),
        ("output folder missing", lambda t, f: ["solve", str(f / "pts.csv"), "-o", str(t / "no" / "x.json")]),
        ("verify binary", lambda t, f: ["verify", _raw(t, b"\xff\xfe\x00garbage")]),
        ("verify JSON list", lambda t, f: ["verify", _raw(t, "[1, 2, 3]")]),
        ("verify deep", lambda t, f: ["verify", _raw(t, deep)]),
        ("verify rho zero", V(rho=lambda r: [0.0] + r[1:])),
        ("verify radius sign flipped", V(rho=lambda r: r[:2] + [-r[2]] + r[3:])),
        ("verify rho string", V(rho=lambda r: [str(r[0])] + r[1:])),
        ("verify ds negative", V(ds=lambda r: [-r[0]] + r[1:])),
        ("verify s disagrees with ds", V(s=lambda s: s[:2] + [s[2] * (1 + 1e-9)] + s[3:])),
        ("verify length disagrees", V(length=lambda v: v * 1.001)),
        ("verify converged not a bool", V(converged=lambda v: "yes")),
        ("verify points bools", V(points=lambda p: [[True, False]] + p[1:])),
        ("verify multiplicity float", V(multiplicity=lambda m: [1.0] + m[1:])),
        ("verify family parameter text", V(segments=lambda s: [dict(x, alpha="2") for x in s])),
        ("verify expr injection", V(constraints=injected)),
        ("verify rho vs kappa", lambda t, f: ["verify", _edit(f, t, "c.json", rho=lambda r: [r[0] * 1.001] + r[1:])]),
        ("verify dps 5", lambda t, f: ["verify", str(f / "s.json"), "--dps", "5"]),
        ("verify min digits nan", lambda t, f: ["verify", str(f / "s.json"), "--min-digits", "nan"]),
        ("verify maxiter 0", lambda t, f: ["verify", str(f / "s.json"), "--maxiter", "0"]),
        ("export tol 0", lambda t, f: ["export", str(f / "s.json"), "--tol", "0", "-o", "OUT"]),
        ("export tol tiny", lambda t, f: ["export", str(f / "s.json"), "--tol", "1e-300", "-o", "OUT"]),
        ("export rho zero", lambda t, f: ["export", _edit(f, t, rho=lambda r: [0.0] + r[1:]), "-o", "OUT"]),
    ]


CASES = _cases()


def test_at_least_40_classes():
    assert len(CASES) >= 40


@pytest.mark.parametrize("name, make", CASES, ids=[c[0] for c in CASES])
def test_bad_input_on_the_command_line(name, make, files, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative sentinel would land here
    out = tmp_path / "existing.json"
    out.write_text("KEEP")
    os.chmod(out, 0o640)
    argv = [str(out) if a == "OUT" else a for a in make(tmp_path, files)]
    before = sorted(os.listdir(tmp_path))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = main(argv)
        except SystemExit as exc:  # usage errors (argparse)
            code = exc.code
    o, e = capsys.readouterr()
    assert code == 2, (name, code, e)
    lines = e.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), (name, e)
    assert not caught, [str(w.message) for w in caught]
    assert out.read_text() == "KEEP" and stat.S_IMODE(os.stat(out).st_mode) == 0o640
    assert sorted(os.listdir(tmp_path)) == before  # no partial or temporary file
    assert not (tmp_path / "SENTINEL_CLI").exists()
    if argv[0] == "solve":
        assert o == ""


def _run(*args, cwd=None, stdin=None):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""), PYTHONWARNINGS="default")
    return subprocess.run([sys.executable, "-m", "symspiral", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, input=stdin, timeout=300)


def test_subprocess_no_traceback_no_warning(files, tmp_path):
    """Through a real process (the console as a user sees it): deep JSON, injections, BOM."""
    deep = _raw(tmp_path, "[" * 100000 + "]" * 100000)
    for args in (["solve", deep], ["verify", deep],
                 ["solve", str(files / "pts.csv"), "--end-tangents", "free", "--constraint",
                  "rho_0 + 0*__import__('pathlib').Path('SENTINEL_CLI').touch()"]):
        r = _run(*args, cwd=tmp_path)
        assert r.returncode == 2 and r.stdout == "", r.stderr
        assert len(r.stderr.splitlines()) == 1 and r.stderr.startswith("error: "), r.stderr
    assert not (tmp_path / "SENTINEL_CLI").exists()


def test_utf8_bom_is_skipped(files, tmp_path):
    text = (files / "pts.csv").read_text()
    plain = ss.io.parse_points(text)
    bom = _raw(tmp_path, "\ufeff" + text, "bom.csv")
    np.testing.assert_array_equal(ss.io.read_points(bom), plain)
    bom_json = _raw(tmp_path, "\ufeff" + json.dumps({"points": plain.tolist()}), "bom.json")
    np.testing.assert_array_equal(ss.io.read_points(bom_json), plain)
    r = _run("solve", bom)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    np.testing.assert_allclose(json.loads(r.stdout)["rho"], ss.interpolate(plain).rho, rtol=1e-12)


def test_lac_negative_alpha_prints_no_warnings(tmp_path):
    pts = _raw(tmp_path, "\n".join(f"{x},{y}" for x, y in _ellipse()), "e.csv")
    r = _run("solve", pts, "--kind", "lac:-3", "--maxiter", "30")
    assert r.returncode in (0, 2, 3)
    assert "Warning" not in r.stderr and len(r.stderr.splitlines()) <= 1, r.stderr[:2000]


# ---------------------------------------------------------------- API: only InputError
@pytest.mark.parametrize("kw", [
    dict(tangents={1: "x"}), dict(tangents={1: np.nan}), dict(tangents={10**400: 1.0}), dict(tangents=[1, 2]),
    dict(radii={2: -5.0}), dict(radii={2: 10**400}), dict(radii={2: (1.0, "middle")}), dict(curvatures={2: "1"}),
    dict(merge=["a"]), dict(merge="1"), dict(merge=[1.5]), dict(multiplicity=[1, 1.5, 1, 1, 1, 1, 1]),
    dict(constraints="rho_0 - 1"), dict(constraints=[object()]), dict(constraints=[ss.Tangent(1, "x")]),
    dict(constraints=[ss.Radius(1, True)]), dict(end_tangents=("1", "2")), dict(end_tangents=(True, 1.0)),
    dict(kind=3), dict(alpha="2", kind="lac"), dict(span_kinds={0: 1}), dict(segments_per_span=2.5),
    dict(segments_per_span=10**6), dict(release=["a"]), dict(tol=np.inf), dict(tol=-1.0), dict(tol="1e-9"),
    dict(maxiter=-1), dict(maxiter=1.5), dict(backend="fortran"), dict(raise_on_failure="no"), dict(callback=3),
    dict(formulation=None), dict(bogus=1),
])
def test_api_bad_options_are_input_errors(kw):
    with pytest.raises(InputError):
        ss.interpolate(_ellipse(), **kw)


@pytest.mark.parametrize("points", [
    _ellipse().astype(complex), _ellipse() + 0j, np.array([[True, False], [False, True]]),
    _ellipse().astype(object).tolist()[:2] + [["1", "2"]], [[0, 0], [1, True], [2, 0]], [[0, 0], [10**400, 1], [2, 0]],
    "0,0\n1,1", None, {"points": [[0, 0], [1, 1]]}, [[0, 0], [1, 1, 2]], [[[0, 0]]],
])
def test_api_bad_points_are_input_errors(points):
    with pytest.raises(InputError):
        ss.interpolate(points)


def test_square_system_reports_the_value_problem_first():
    """A NaN tangent or a radius of the wrong sign is named, though the system is already square."""
    with pytest.raises(InputError, match="tangent at point 2 must be finite"):
        ss.interpolate(_ellipse(), tangents={2: float("nan")})
    with pytest.raises(InputError, match="radius at point 2 is -5"):
        ss.interpolate(_ellipse(), radii={2: -5.0})


# ---------------------------------------------------------------- verify certifies what the file holds
def test_a_1e_9_edit_fails_verification_by_default(files, tmp_path, capsys):
    assert main(["verify", str(files / "s.json"), "--dps", "30"]) == 0
    capsys.readouterr()
    edited = _edit(files, tmp_path, rho=lambda r: r[:3] + [r[3] * (1 + 1e-9)] + r[4:])
    assert main(["verify", edited, "--dps", "30"]) == 4
    o, e = capsys.readouterr()
    assert json.loads(o)["verified"] is False and e.startswith("error: not verified")
    assert "do not satisfy" in e  # the residual, row by row, is the verdict (no default min_digits)


# ---------------------------------------------------------------- writing
def test_symlink_is_written_through(tmp_path):
    target = tmp_path / "real" / "t.json"
    target.parent.mkdir()
    target.write_text("old")
    os.chmod(target, 0o600)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_atomic(link, "new")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "new" and stat.S_IMODE(os.stat(target).st_mode) == 0o600
    assert sorted(os.listdir(target.parent)) == ["t.json"]


def test_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "new.json")
    write_atomic(link, b"x")
    assert link.is_symlink() and (tmp_path / "new.json").read_bytes() == b"x"


def test_existing_file_keeps_its_mode_new_file_gets_umask(tmp_path):
    f = tmp_path / "f.json"
    f.write_text("a")
    os.chmod(f, 0o604)
    write_atomic(f, "b")
    assert f.read_text() == "b" and stat.S_IMODE(os.stat(f).st_mode) == 0o604
    g = tmp_path / "g.json"
    umask = os.umask(0o027)
    try:
        write_atomic(g, "c")
    finally:
        os.umask(umask)
    assert stat.S_IMODE(os.stat(g).st_mode) == 0o640


@pytest.mark.parametrize("make", [lambda t: _fifo(t), lambda t: os.devnull, lambda t: str(t)])
def test_non_regular_targets_are_refused(tmp_path, make):
    path = make(tmp_path)
    mode = os.stat(path).st_mode
    with pytest.raises(InputError, match="cannot write"):
        write_atomic(path, "x")
    assert os.stat(path).st_mode == mode
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".tmp-")]


def test_a_failed_write_or_rename_leaves_no_temporary_file(tmp_path, monkeypatch):
    """Writing the data, or renaming the finished file into place, fails: an OSError becomes an InputError
    naming the file, any other exception (KeyboardInterrupt too) passes unchanged; either way the
    temporary file is gone and an existing target keeps its content."""
    from symspiral.files import Outputs

    def tmp_files():
        return [n for n in os.listdir(tmp_path) if n.startswith(".tmp-")]

    target = tmp_path / "kept.json"
    target.write_text("old")
    with pytest.raises(UnicodeEncodeError):  # a lone surrogate cannot be written as UTF-8
        write_atomic(target, "\udc80")
    assert not tmp_files() and target.read_text() == "old"

    def refuse(*args):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(InputError, match="cannot write .*kept.json: Permission denied"):
        write_atomic(target, "new")
    assert not tmp_files() and target.read_text() == "old"

    def interrupt(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, "new")
    assert not tmp_files() and target.read_text() == "old"
    monkeypatch.undo()
    # several files of one run: the second rename fails, the first stays installed, none is left pending
    real_replace, calls = os.replace, []

    def second_fails(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", second_fails)
    with pytest.raises(InputError, match="b.txt: No space left"):
        with Outputs() as out:
            for name in ("a.txt", "b.txt", "c.txt"):
                out.add(tmp_path / name, name)
            assert len(tmp_files()) == 3
    assert not tmp_files() and sorted(n for n in os.listdir(tmp_path) if n.endswith(".txt")) == ["a.txt"]


def test_symlink_loop_is_refused(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.symlink_to(b)
    b.symlink_to(a)
    with pytest.raises(InputError, match="loop"):
        write_atomic(a, "x")


# ---------------------------------------------------------------- every option, every odd value
ODD = [None, "x", "", float("nan"), float("inf"), -float("inf"), 10**400, -10**400, True, False, [], {}, (), object(),
       1j, np.array([1.0, 2.0]), -1, 0, 1, 2, 7, -8, 1e308, -1e-308, 0.5, "free", "cubic", [1], [1.0, "a"], {1: 2},
       {1: "x"}, {0: float("nan")}, {"a": 1}, {1: (1.0, "up")}, {1: (1.0,)}, {10**30: 1}, np.float64(np.nan),
       np.int64(3), [10**400], ["rho_0-1"], [ss.Tangent(1, float("nan"))], [ss.Merge(10**20)], [ss.Radius(2, 0.0)],
       ("a", "b"), (1.0, float("nan"))]
OPTIONS = ["end_tangents", "tangents", "radii", "curvatures", "merge", "multiplicity", "constraints", "kind", "alpha",
           "span_kinds", "segments_per_span", "release", "formulation", "tol", "maxiter", "backend",
           "raise_on_failure", "callback"]


@pytest.mark.parametrize("option", OPTIONS)
def test_every_odd_option_value_is_an_input_or_convergence_error(option):
    p = _ellipse()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning either
        for value in ODD:
            try:
                ss.interpolate(p, **{option: value, **({} if option == "maxiter" else {"maxiter": 20})})
            except (InputError, ss.ConvergenceError):
                pass


ODD_JSON = [None, "x", "", True, [], {}, 1, 0, -1, 1e308, 10**25, [1], [[1, 2]], [None], ["a"], {"a": 1}, [True], 0.5,
            [[]], [{}]]


@pytest.mark.parametrize("which", ["s.json", "c.json"])
def test_every_odd_spline_field_is_refused_or_harmless(files, which):
    """Each field of a spline file (and each entry, and each constraint record field) replaced by odd
    JSON values: reading, checking and building its system raise InputError or succeed."""
    from symspiral.validate import check_spline
    from symspiral.verify.assembly import system_of

    D = json.loads((files / which).read_text())
    variants = []
    for k in D:
        for w in ODD_JSON:
            variants.append({**D, k: w})
            if isinstance(D[k], list) and D[k]:
                entry = list(D[k])
                entry[len(entry) // 2] = w
                variants.append({**D, k: entry})
    for c in range(len(D["constraints"])):
        for f in list(D["constraints"][c]) + ["extra"]:
            for w in ODD_JSON:
                recs = [dict(r) for r in D["constraints"]]
                recs[c][f] = w
                variants.append({**D, "constraints": recs})
    for f in ("family", "span", "alpha"):
        for w in ODD_JSON:
            variants.append({**D, "segments": [{**D["segments"][0], f: w}] + D["segments"][1:]})
    refused = 0
    for d in variants:
        try:
            s = ss.Spline.from_dict(json.loads(json.dumps(d)))
            check_spline(s)
            system_of(s)
        except InputError:
            refused += 1
    assert refused > 0.8 * len(variants)


def test_lcg_sympy_curve_never_parses_strings(sentinel):
    from symspiral.curves.lcg import analyze

    t = sp.Symbol("t")
    with pytest.raises(InputError, match="strings are not"):
        analyze((sp.cos(t), f"__import__('pathlib').Path({str(sentinel)!r}).touch()", t), t_range=(0.1, 1.0))


def test_codegen_output_refuses_a_fifo(tmp_path, capsys):
    from symspiral.codegen.c_backend import write_standalone

    write_standalone("logspiral", tmp_path)  # names the files it writes
    c_file = next(tmp_path.glob("*.c"))
    c_file.unlink()
    os.mkfifo(c_file)
    assert main(["codegen", "logspiral", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "FIFO" in err
    assert stat.S_ISFIFO(os.stat(c_file).st_mode)


def test_a_spline_whose_arrays_do_not_fit_its_multiplicities_is_an_input_error():
    # system_of's first check (it raised UnboundLocalError before: its InputError was imported after use)
    from symspiral.verify.assembly import system_of

    t = np.linspace(0, 2, 6)
    s = ss.interpolate(np.c_[np.cos(t), np.sin(t)] * np.exp(0.1 * t)[:, None])
    bad = object.__new__(type(s))
    bad.__dict__.update({**vars(s), "ds": np.asarray(s.ds)[:-1]})
    with pytest.raises(InputError, match="do not fit its multiplicities"):
        system_of(bad)
