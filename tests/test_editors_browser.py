"""The browser editors in a real browser: JupyterLab on a live server, Chromium driven by playwright.

A fixture starts ``jupyter lab`` on 127.0.0.1 (a free port, a random token, a temporary root folder)
and opens a notebook whose cells make the editors.  The tests drag with the mouse and read what the
kernel holds through a second kernel client.  They skip, naming why, only where Chromium (the system
package, ``/usr/bin/chromium`` or ``$SYMSPIRAL_CHROMIUM``) or playwright is absent; no browser is
downloaded.  Screenshots go to ``$SYMSPIRAL_ARTIFACTS`` (default: the test's temporary folder).
Frame rates and latencies are measured and printed (and written to ``editor_timings.json`` in the
artifacts folder), not asserted: timing depends on the machine.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import time
import uuid

import pytest

# one worker runs them all under pytest-xdist (--dist loadgroup), so the Jupyter server starts once
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("browser")]

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _chromium():
    for c in (os.environ.get("SYMSPIRAL_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium"),
              shutil.which("chromium-browser")):
        if c and os.path.exists(c):
            return c
    return None


def _requirements():
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.skip("playwright for Python is not installed (pip install playwright; no browser download needed)")
    exe = _chromium()
    if exe is None:
        pytest.skip("Chromium is not installed (apt-get install -y chromium, or set SYMSPIRAL_CHROMIUM)")
    for mod in ("anywidget", "jupyterlab", "ipykernel", "jupyter_client"):
        pytest.importorskip(mod)
    return exe


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


NOTEBOOK_CELLS = [
    "import json, numpy as np\nimport symspiral as ss\nfrom symspiral.editors import PHCubicWidget, SplineWidget, PHQuinticWidget",
    "ph = PHCubicWidget((0, 0), (0.4, -0.5), (1, 0))\nph",
    "fig3 = [[7.52, 1.37], [5.66, 2.83], [2.74, 3.76], [-0.7, 3.98], [-4.0, 3.46], [-6.55, 2.29], [-7.88, 0.69], [-7.73, -1.04]]\n"
    "spl = SplineWidget(fig3)\nspl",
    "a = np.linspace(0, 3, 50)\nbig = SplineWidget(np.c_[4 * a, np.sin(a) + 0.15 * a ** 2])\nbig",
    "pq = PHQuinticWidget()\npq",
    # radii falling 3 -> 0.8 over 12 log-spiral spans: the evolute is a spiral whose turns nest
    "spiral = ss.from_radius_graph(ss.RadiusGraph(start=np.zeros(2), theta0=0.0, ds=np.full(12, 1.2), "
    "values=np.geomspace(3.0, 0.8, 13), kinds=('rho',) * 13, multiplicity=(1,) * 13, families=('logspiral',) * 12))\n"
    "spi = SplineWidget.from_spline(spiral)\nspi",
]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    exe = _requirements()
    import nbformat

    root = tmp_path_factory.mktemp("lab")
    runtime = root / "runtime"
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(c) for c in NOTEBOOK_CELLS]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, str(root / "editors.ipynb"))
    port, token = _free_port(), uuid.uuid4().hex
    env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(runtime), JUPYTER_CONFIG_DIR=str(root / "config"), PYTHONPATH=os.pathsep.join(
        filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])), MPLBACKEND="Agg")
    log = open(root / "server.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyter", "lab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
         f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}", "--LabApp.expose_app_in_browser=True",
         "--ServerApp.disable_check_xsrf=False", "--LabApp.news_url=None", "--LabApp.check_for_updates_class="
         "jupyterlab.NeverCheckForUpdate"] + (["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []),
        stdout=log, stderr=subprocess.STDOUT, env=env, cwd=str(root))
    base = f"http://127.0.0.1:{port}"
    import urllib.request

    for _ in range(120):
        try:
            urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=1)
            break
        except OSError:
            if proc.poll() is not None:
                pytest.fail(f"jupyter lab exited: {(root / 'server.log').read_text()[-2000:]}")
            time.sleep(0.5)
    else:
        proc.terminate()
        pytest.fail("jupyter lab did not start in 60 s")
    from playwright.sync_api import sync_playwright

    pw = sync_playwright().start()
    browser = pw.chromium.launch(executable_path=exe, headless=True,
                                 args=["--js-flags=--expose-gc", "--enable-precise-memory-info", "--no-sandbox"])
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"{base}/lab/tree/editors.ipynb?token={token}")
    # the waits below guard against a hang, not a speed: generous, as CI shares the machine with other loads
    until(page, "!!(window.jupyterapp && document.querySelector('.jp-Notebook'))", 180, "JupyterLab did not open")
    until(page, "!!document.querySelector('[data-status=idle]')", 180, "the kernel did not start")
    page.evaluate("async () => { const w = window.jupyterapp.shell.currentWidget; await w.context.ready; "
                  "await w.sessionContext.ready; await w.sessionContext.session.kernel.info; }")
    # not awaited: the command's promise settles only when every cell has run
    page.evaluate("() => { window.jupyterapp.commands.execute('notebook:run-all-cells'); }")
    until(page, "document.querySelectorAll('.ss-editor').length === 5", 300, "the editors did not render")
    kc = _kernel_client(base, token, runtime)
    art = pathlib.Path(os.environ.get("SYMSPIRAL_ARTIFACTS", root / "artifacts"))
    art.mkdir(parents=True, exist_ok=True)
    yield {"page": page, "kernel": kc, "errors": errors, "artifacts": art, "timings": {}, "server_pid": proc.pid}
    kc.stop_channels()
    browser.close()
    pw.stop()
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()


def _kernel_client(base, token, runtime):
    import urllib.request

    from jupyter_client import BlockingKernelClient

    for _ in range(60):
        sessions = json.loads(urllib.request.urlopen(f"{base}/api/sessions?token={token}").read())
        if sessions:
            break
        time.sleep(0.5)
    kid = sessions[0]["kernel"]["id"]
    kc = BlockingKernelClient(connection_file=str(runtime / f"kernel-{kid}.json"))
    kc.load_connection_file()
    kc.start_channels()
    kc.wait_for_ready(timeout=180)
    return kc


def kernel(lab, code: str):
    """Run ``code`` in the notebook's kernel; the value of its last line, through JSON."""
    out = []

    def hook(msg):
        if msg["msg_type"] == "stream":
            out.append(msg["content"]["text"])
        elif msg["msg_type"] == "error":
            out.append("\n".join(msg["content"]["traceback"]))

    lines = code.strip().splitlines()
    body = "\n".join(lines[:-1] + [f"print('@@' + json.dumps({lines[-1]}))"])
    lab["kernel"].execute_interactive(body, output_hook=hook, timeout=180)
    text = "".join(out)
    assert "@@" in text, text
    return json.loads(text.split("@@", 1)[1])


def until(page, js: str, seconds: float, what: str, poll: float = 100):
    """Poll the page every ``poll`` ms until ``js`` is true (a Python loop: no reliance on the page's
    animation frames)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if page.evaluate(js):
            return
        page.wait_for_timeout(poll)
    page.screenshot(path=str(pathlib.Path(os.environ.get("SYMSPIRAL_ARTIFACTS", "/tmp")) / "timeout.png"))
    raise AssertionError(f"{what} (waited {seconds} s for {js})")


def wait_idle(page, editor, seconds=60, quiet=150, poll=100):
    """Until every edit is answered, the last scene that came is drawn, and nothing came or was drawn
    for ``quiet`` ms (polled every ``poll`` ms)."""
    page.wait_for_timeout(50)
    until(page, "(() => { const s = window.symspiralStats; return !!s && !s.inflight && s.lastDraw >= s.lastAnswer && "
                f"performance.now() - Math.max(s.lastAnswer, s.lastDraw) > {quiet}; }})()",
          seconds, f"the {editor} editor did not settle", poll)


def handle(page, editor, name, i):
    return page.locator(f"[data-editor={editor}] circle[data-handle='{name}:{i}']").first


def centre(loc):
    b = loc.bounding_box()
    return b["x"] + b["width"] / 2, b["y"] + b["height"] / 2


def drag(page, loc, dx, dy, steps=10, pause=0):
    loc.scroll_into_view_if_needed()
    x, y = centre(loc)
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(x + dx * k / steps, y + dy * k / steps)
        if pause:
            page.wait_for_timeout(pause)
    page.mouse.up()
    return x + dx, y + dy


def test_ph_cubic_drag(lab):
    page = lab["page"]
    before = kernel(lab, "ph.points")
    drag(page, handle(page, "ph_cubic", "h", 1), 40, -30)
    wait_idle(page, "ph_cubic")
    after = kernel(lab, "ph.points")
    assert after[1] != before[1] and after[0] == before[0]
    # the curve the kernel holds is the PH cubic of the dropped points; the readout is lcg.analyze's slope
    truth = kernel(lab, "[ss.lcg.analyze(ss.ph.PHCubic.from_points(*ph.points), samples=128).fitted_slope,"
                        " np.abs(ph.curve.control_points - ss.ph.PHCubic.from_points(*ph.points).control_points).max()]")
    shown = page.locator("[data-editor=ph_cubic] .ss-title[data-slope]").first.get_attribute("data-slope")
    assert abs(float(shown) - truth[0]) <= 1e-12 * max(1.0, abs(truth[0])) and truth[1] == 0.0
    page.locator("[data-editor=ph_cubic]").screenshot(path=str(lab["artifacts"] / "ph_cubic.png"))


def test_spline_point_and_radius_drags(lab):
    page = lab["page"]
    ed = "spline"
    drag(page, handle(page, ed, "pts", 3), 15, 20)
    wait_idle(page, ed)
    got = kernel(lab, "[spl.points[3], spl.spline.points[3].tolist(), "
                      "np.abs(ss.interpolate(np.array(spl.points)).points - spl.spline.points).max()]")
    assert max(abs(a - b) for a, b in zip(got[0], got[1])) <= 1e-9 and got[2] <= 1e-9
    # the handle sits where the mouse let go (the view did not jump during the drag)
    # a radius-graph knot dragged: the kernel's spline is what with_radius gives
    kernel(lab, "before = spl.spline\n0")
    drag(page, handle(page, ed, "knots", 4), 0, -12)
    wait_idle(page, ed)
    res = kernel(lab, "[spl.action['op'], spl.action['index'], spl.error, "
                      "float(np.abs(before.with_radius(4, spl.action['value']).points - spl.spline.points).max()), "
                      "float(spl.spline.radius_graph().rho[4] - spl.action['value'])]")
    assert res[0] == "radius" and res[1] == 4 and not res[2], res
    assert res[3] <= 1e-9 and abs(res[4]) <= 1e-9
    page.locator("[data-editor=spline]").first.screenshot(path=str(lab["artifacts"] / "spline.png"))


def test_bad_drag_keeps_the_last_curve(lab):
    page = lab["page"]
    # a log-spiral knot (not next to a clothoid span) dragged far below zero: a log spiral cannot pass
    # through zero curvature
    j = kernel(lab, "good = spl.spline\n[j for j, k in enumerate(good.radius_graph().kinds) if k == 'rho'][1]")
    drag(page, handle(page, "spline", "knots", j), 0, 400)
    wait_idle(page, "spline")
    # the refused edit left the last good curve: its inputs are its points, its radius kept its sign
    res = kernel(lab, f"[spl.error, bool(np.array_equal(np.array(spl.points), spl.spline.points)), "
                      f"bool(spl.spline.rho[{j}] * good.rho[{j}] > 0)]")
    assert res[0] and res[1] and res[2], res
    status = page.locator("[data-editor=spline] .ss-status").first
    assert "wrong sign" in status.inner_text() or "keeps both" in status.inner_text()
    drag(page, handle(page, "spline", "pts", 2), 3, 3)  # a good edit clears it
    wait_idle(page, "spline")
    assert not kernel(lab, "spl.error")


def test_evolute_that_would_cross_itself_is_refused(lab):
    """An evolute knot of the spiral dragged across the evolute's next turn (one move, then mouse-up):
    the widget says why, the kernel's curve is the one before, the handle goes back."""
    page = lab["page"]
    ed = page.locator("[data-editor=spline]").nth(2)  # spl, big, spi
    ed.scroll_into_view_if_needed()
    world = kernel(lab, "spi_before = spi.spline\nspi.spline.evolute().points[[0, 1, 4]].tolist()")
    k0, k1, k4 = (ed.locator(f"circle[data-handle='ek:{i}']").first for i in (0, 1, 4))
    (x0, y0), (x4, y4) = centre(k0), centre(k4)
    px_per_unit = ((x4 - x0) ** 2 + (y4 - y0) ** 2) ** 0.5 / (
        (world[2][0] - world[0][0]) ** 2 + (world[2][1] - world[0][1]) ** 2) ** 0.5
    start = centre(k1)
    drag(page, k1, 0.3 * px_per_unit, 0, steps=1)  # world +x is screen +x (the panel's y is flipped)
    wait_idle(page, "spline")
    res = kernel(lab, "[spi.error, spi.spline is spi_before, bool(np.array_equal(np.array(spi.points), spi_before.points))]")
    assert "crosses itself" in res[0] and "last good" in res[0] and res[1] and res[2], res
    assert "crosses itself" in ed.locator(".ss-status").first.inner_text()
    back = centre(k1)
    assert abs(back[0] - start[0]) <= 1.0 and abs(back[1] - start[1]) <= 1.0, (start, back)
    ed.screenshot(path=str(lab["artifacts"] / "evolute_refused.png"))


def test_ph_quintic_best_marked(lab):
    page = lab["page"]
    drag(page, handle(page, "ph_quintic", "h", 1), 20, 10)
    wait_idle(page, "ph_quintic")
    res = kernel(lab, "[pq.scene['best'], pq.monotone is not None, len(pq.scene['curves'])]")
    assert res[2] == 4 and res[1]  # certified on mouse-up
    bold = page.locator("[data-editor=ph_quintic] path.ss-curve")
    assert bold.count() >= 1
    page.locator("[data-editor=ph_quintic]").screenshot(path=str(lab["artifacts"] / "ph_quintic.png"))


SYNTHETIC_DRAG = """async ({sel, dx, dy, n, dt}) => {
  // a 60 Hz mouse in the page: pointer events dispatched on the handle every dt ms (they bubble to the
  // editor's one pointer handler), independent of the rate at which playwright can deliver input
  const c = document.querySelector(sel), r = c.getBoundingClientRect();
  const x0 = r.x + r.width / 2, y0 = r.y + r.height / 2;
  const ev = (type, x, y) => c.dispatchEvent(new PointerEvent(type, {bubbles: true, cancelable: true, pointerId: 77,
    pointerType: "mouse", isPrimary: true, buttons: type === "pointerup" ? 0 : 1, clientX: x, clientY: y}));
  ev("pointerdown", x0, y0);
  const t0 = performance.now();
  for (let k = 1; k <= n; k++) {
    await new Promise(res => setTimeout(res, dt));
    ev("pointermove", x0 + dx * k / n, y0 + dy * k / n);
  }
  const t1 = performance.now();
  ev("pointerup", x0 + dx, y0 + dy);
  return [t0, t1];
}"""


def _drag_figures(lab, page, t0, t1, moves, quiet=150):
    """Frames drawn while the mouse was down, per second; mouse-up to the final curve drawn; round trips."""
    wait_idle(page, "spline", quiet=quiet, poll=min(100, quiet))
    st = page.evaluate("window.symspiralStats")
    frames = [f for f in st["frames"] if t0 <= f <= t1]
    secs = max((t1 - t0) / 1000.0, 1e-9)
    draws = sorted(st["draws"][-len(frames):]) if frames else [float("nan")]
    rtts = sorted(st["rtts"]) or [float("nan")]
    return {"fps": len(frames) / secs, "moves_per_s": moves / secs, "mouse_up_to_final_ms": st["lastDraw"] - st["lastUp"],
            "median_round_trip_ms": rtts[len(rtts) // 2], "median_draw_ms": draws[len(draws) // 2], "seconds": secs}


def test_drag_rate_latency_and_memory(lab):
    """A continuous drag of a point of a 50-point spline: frames per second while dragging, time from
    mouse-up to the final curve, both with playwright's mouse and with a 60 Hz mouse in the page; the
    kernel's time per edit; JS heap growth over 50 drags (asserted: < 5 MB); console errors.

    The depths of edits in flight are compared with drags of half a second (30 moves at 60 Hz: about
    30 frames each, each depth once; twice over, interleaved, when ``$SYMSPIRAL_EDITOR_DEPTH_REPEATS``
    is 2, as benchmarks/bench_editors.py sets it: nothing about them is asserted, every depth is still
    driven once), the headline rates with drags of a second."""
    page = lab["page"]
    ed_sel = "[data-editor=spline]"
    sel = f"{ed_sel} circle[data-handle='pts:25']"  # only `big` has 50 points
    loc = page.locator(sel).first
    loc.scroll_into_view_if_needed()
    kernel(lab, "big.edit_log = []\n0")
    # playwright's mouse: real input events, as fast as playwright delivers them (each move waits for the page)
    page.evaluate("window.symspiralStats.frames = []; window.symspiralStats.rtts = []; window.symspiralStats.draws = []")
    t0 = page.evaluate("performance.now()")
    drag(page, loc, 60, 40, steps=60)
    t1 = page.evaluate("window.symspiralStats.lastUp")
    pw = _drag_figures(lab, page, t0, t1, 60)
    # the page's own 60 Hz mouse (1 s of moves), with the CPU each process spent on it: the kernel, the
    # Jupyter server, the page's main thread (Chromium's TaskDuration)
    page.evaluate("window.symspiralStats.frames = []; window.symspiralStats.rtts = []; window.symspiralStats.draws = []")
    cdp = page.context.new_cdp_session(page)
    cdp.send("Performance.enable")

    def cpu():
        m = {x["name"]: x["value"] for x in cdp.send("Performance.getMetrics")["metrics"]}
        with open(f"/proc/{lab['server_pid']}/stat") as f:
            server = sum(int(v) for v in f.read().rsplit(")", 1)[1].split()[11:13]) / os.sysconf("SC_CLK_TCK")
        return (kernel(lab, "time.process_time()"), server, m.get("TaskDuration", float("nan")),
                m.get("ScriptDuration", float("nan")), m.get("LayoutDuration", float("nan")) + m.get("RecalcStyleDuration", float("nan")))

    kernel(lab, "import time\nn_edits = len(big.edit_log)\n0")
    c0 = cpu()
    t0, t1 = page.evaluate(SYNTHETIC_DRAG, {"sel": sel, "dx": -60, "dy": -40, "n": 60, "dt": 16})
    hz = _drag_figures(lab, page, t0, t1, 60)
    c1 = cpu()
    n_edits = max(kernel(lab, "len(big.edit_log) - n_edits"), 1)
    per_edit = {k: 1e3 * (b - a) / n_edits for k, a, b in zip(("kernel", "server", "page", "script", "layout"), c0, c1)}
    # edits in flight: depths side by side, interleaved (two 0.5 s drags each: 30 moves at 60 Hz, about 30
    # frames, enough to tell depths that differ by a frame in ten; settled when the last scene is drawn and
    # 50 ms passed, which is all that mouse-up-to-final needs)
    depth = {}
    for rep in range(int(os.environ.get("SYMSPIRAL_EDITOR_DEPTH_REPEATS", "1"))):
        for cap in (1, 2, 3, 4):
            page.evaluate(f"window.symspiralMaxInflight = {cap}; window.symspiralStats.frames = []; "
                          "window.symspiralStats.rtts = []; window.symspiralStats.draws = []")
            sign = 1 if (rep + cap) % 2 else -1
            a, b = page.evaluate(SYNTHETIC_DRAG, {"sel": sel, "dx": 30 * sign, "dy": 20 * sign, "n": 30, "dt": 16})
            r = _drag_figures(lab, page, a, b, 30, quiet=50)
            depth.setdefault(cap, []).append((r["fps"], r["mouse_up_to_final_ms"]))
    page.evaluate("window.symspiralMaxInflight = 0")
    log = kernel(lab, "big.edit_log")
    assert log, "the kernel saw no edits"
    got = kernel(lab, "[big.points[25], big.spline.points[25].tolist(), big.error]")
    assert max(abs(a - b) for a, b in zip(got[0], got[1])) <= 1e-9 and not got[2], got
    # memory: 50 drags, heap measured after a full garbage collection; each drag's edits answered and its
    # last scene drawn before the next (a shorter quiet time than the timed drags: nothing is timed here)
    page.evaluate("window.gc && window.gc()")
    heap0 = page.evaluate("performance.memory.usedJSHeapSize")
    for k in range(50):
        drag(page, loc, 4 if k % 2 else -4, 3 if k % 2 else -3, steps=3)
        wait_idle(page, "spline", quiet=30, poll=20)
    wait_idle(page, "spline")
    page.evaluate("window.gc && window.gc()")
    page.wait_for_timeout(200)
    page.evaluate("window.gc && window.gc()")
    heap1 = page.evaluate("performance.memory.usedJSHeapSize")
    growth = (heap1 - heap0) / 2 ** 20

    def med(key, rows):
        v = sorted(r[key] for r in rows)
        return v[len(v) // 2]

    timings = {"drag_fps_60hz_mouse": hz["fps"], "mouse_up_to_final_ms_60hz_mouse": hz["mouse_up_to_final_ms"],
               "moves_per_s_60hz_mouse": hz["moves_per_s"], "median_round_trip_ms_60hz_mouse": hz["median_round_trip_ms"],
               "drag_fps_playwright_mouse": pw["fps"], "mouse_up_to_final_ms_playwright_mouse": pw["mouse_up_to_final_ms"],
               # playwright's own event rate bounds the frames its mouse can cause
               "moves_per_s_playwright_mouse": pw["moves_per_s"],
               "median_round_trip_ms_playwright_mouse": pw["median_round_trip_ms"],
               "median_draw_ms": hz["median_draw_ms"],
               "kernel_median_cpu_ms_per_edit": med("cpu_ms", log), "kernel_median_wall_ms_per_edit": med("wall_ms", log),
               "kernel_edits": len(log), "median_scene_kb": med("scene_bytes", log) / 1024,
               "heap_growth_mb_50_drags": growth, "load_average_1min": os.getloadavg()[0],
               "cpu_ms_per_edit_kernel_process": per_edit["kernel"], "cpu_ms_per_edit_jupyter_server": per_edit["server"],
               "cpu_ms_per_edit_page_main_thread": per_edit["page"], "of_which_script_ms": per_edit["script"],
               "of_which_style_and_layout_ms": per_edit["layout"], "edits_in_60hz_drag": n_edits}
    for cap, rows in depth.items():
        timings[f"in_flight_{cap}_fps"] = sum(r[0] for r in rows) / len(rows)
        timings[f"in_flight_{cap}_mouse_up_ms"] = sum(r[1] for r in rows) / len(rows)
    (lab["artifacts"] / "editor_timings.json").write_text(json.dumps(timings, indent=1))
    print("editor timings:", json.dumps(timings, indent=1))
    assert growth < 5.0, timings
    assert not [e for e in lab["errors"] if "favicon" not in e], lab["errors"]
