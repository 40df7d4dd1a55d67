"""The explorer page (explorer/index.html + its WebAssembly core) in headless
Chromium, driven over the DevTools protocol: it loads without console errors,
the tau slider moves the critical root across the imaginary axis and changes
the regime, its exported TOML gives `ccfm analyze --json` the same numbers, a
collision shows the banner; the update's time is measured and a screenshot
written (build/python/explorer-screenshot.png)."""
import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request

import pytest

import ccfm

PKG = os.path.dirname(os.path.abspath(ccfm.__file__))
PAGE = os.path.join(PKG, "explorer", "index.html")
CLI = os.path.normpath(os.path.join(PKG, "..", "..", "ccfm"))


class Browser:
    def __init__(self):
        import websocket  # python3-websocket (Debian)
        chromium = shutil.which("chromium")
        if chromium is None:
            pytest.fail("chromium is not installed (scripts/setup.sh installs it)")
        self.profile = tempfile.mkdtemp(prefix="ccfm-explorer-")
        self.proc = subprocess.Popen(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-sync",
             "--disable-background-networking", "--disable-component-update", "--remote-debugging-port=0",
             "--remote-allow-origins=*", f"--user-data-dir={self.profile}", "--allow-file-access-from-files",
             "--window-size=1500,1150", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file = os.path.join(self.profile, "DevToolsActivePort")
        deadline = time.time() + 60
        while not (os.path.exists(port_file) and open(port_file).read().strip()):
            if time.time() > deadline:
                raise RuntimeError("chromium did not open its DevTools port")
            time.sleep(0.1)
        port = int(open(port_file).read().split()[0])
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        page = next(t for t in targets if t["type"] == "page")
        self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=120, suppress_origin=True)
        self.next_id = 0
        self.errors = []
        for m in ("Runtime.enable", "Log.enable", "Page.enable"):
            self.call(m)

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("method") == "Runtime.exceptionThrown":
                self.errors.append(msg["params"]["exceptionDetails"].get("text", "exception"))
            elif msg.get("method") == "Runtime.consoleAPICalled" and msg["params"]["type"] == "error":
                self.errors.append(" ".join(str(a.get("value", a.get("description"))) for a in msg["params"]["args"]))
            elif msg.get("method") == "Log.entryAdded" and msg["params"]["entry"]["level"] == "error":
                self.errors.append(msg["params"]["entry"]["text"])
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]

    def js(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def close(self):
        self.ws.close()
        self.proc.terminate()
        self.proc.wait(timeout=30)
        shutil.rmtree(self.profile, ignore_errors=True)


@pytest.fixture(scope="module")
def page():
    if not os.path.exists(PAGE):
        pytest.fail(f"{PAGE} is missing: the explorer was not built (scripts/setup.sh installs emscripten)")
    b = Browser()
    b.call("Page.navigate", url="file://" + PAGE)
    deadline = time.time() + 60
    while not b.js("window.explorerReady === true"):
        if time.time() > deadline:
            raise RuntimeError(f"the explorer did not start; console errors: {b.errors}")
        time.sleep(0.1)
    yield b
    b.close()


SET = """((id, v) => { const e = document.getElementById(id); e.value = v;
          e.dispatchEvent(new Event(e.tagName === 'SELECT' ? 'change' : 'input')); })"""


def set_control(page, name, value):
    page.js(f"{SET}({json.dumps(name)}, {json.dumps(str(value))})")


def test_page_loads_without_console_errors(page):
    assert page.errors == []
    assert page.js("document.getElementById('version').textContent") == "ccfm " + ccfm.__version__


def test_tau_across_the_boundary_moves_the_root_and_the_regime(page):
    # alpha 0.5, U 10 m/s, b 20 m, m 2, l 1: kappa beta* = 2.5 /s, the boundary at tau = pi/5 = 0.628 s.
    set_control(page, "tau", 0.55)
    before = page.js("[document.getElementById('regime').textContent, explorerState.rightmost[0]]")
    set_control(page, "tau", 0.70)
    after = page.js("[document.getElementById('regime').textContent, explorerState.rightmost[0]]")
    assert before[1] < 0 < after[1], (before, after)
    assert before[0].startswith("stable") and after[0].startswith("unstable"), (before, after)
    assert page.errors == []


def test_exported_toml_gives_the_cli_the_same_numbers(page, tmp_path):
    set_control(page, "tau", 0.45)
    set_control(page, "spread_alpha", 0.2)
    set_control(page, "lag", 0.1)
    page.js("document.getElementById('export').click()")
    toml = page.js("document.getElementById('toml').value")
    shown = page.js("[explorerState.analysis.platoon.critical_vehicle,"
                    " document.getElementById('n_beta_tau').textContent, document.getElementById('regime').textContent,"
                    " explorerState.analysis.vehicles.map(v => v.beta_tau)]")
    path = tmp_path / "exported.toml"
    path.write_text(toml)
    assert os.path.exists(CLI), CLI
    r = subprocess.run([CLI, "analyze", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    crit = doc["platoon"]["critical_vehicle"]
    assert crit == shown[0]
    v = doc["vehicles"][crit - 1]
    assert v["regime"] == shown[2]
    assert float(shown[1]) == pytest.approx(v["beta_tau"], rel=1e-3)  # as displayed, 4 digits
    assert shown[3] == pytest.approx([w["beta_tau"] for w in doc["vehicles"]], rel=1e-12)
    set_control(page, "spread_alpha", 0)
    set_control(page, "lag", 0)


def test_pasted_toml_is_imported(page):
    toml = open(os.path.join(PKG, "..", "..", "..", "examples", "paper_platoon.toml")).read()
    page.js(f"document.getElementById('toml').value = {json.dumps(toml)}; document.getElementById('import').click()")
    got = page.js("[document.getElementById('n').value, explorerState.analysis.vehicles.length,"
                  " document.getElementById('import-error').textContent]")
    assert got == ["4", 4, ""], got
    bad = json.dumps(toml.replace("m = 2.0", "m = 9.0"))
    page.js(f"document.getElementById('toml').value = {bad}; document.getElementById('import').click()")
    message = page.js("document.getElementById('import-error').textContent")
    assert "<pasted>:4:" in message and "m = 9" in message, message  # the core's located error
    for name, v in (("n", 20), ("alpha", 0.5), ("speed", 10), ("headway", 20), ("spread_tau", 0), ("tau", 0.18),
                    ("spread_alpha", 0), ("lag", 0), ("m", 2), ("l", 1), ("kappa", 1), ("depth", 2)):
        set_control(page, name, v)
    assert page.errors == []


def test_a_collision_shows_the_banner(page):
    set_control(page, "tau", 0.18)  # kappa beta* tau = 0.45: string stable, the dip dies out
    assert page.js("getComputedStyle(document.getElementById('banner')).display") == "none"
    set_control(page, "depth", 8)
    set_control(page, "tau", 1.0)  # far past the boundary: the oscillation grows until two cars meet
    banner = page.js("[getComputedStyle(document.getElementById('banner')).display,"
                     " document.getElementById('banner').textContent, explorerState.run.cause]")
    assert banner[0] == "block" and banner[2] == "collision" and "stopped" in banner[1], banner
    set_control(page, "depth", 2)
    set_control(page, "tau", 0.18)


def test_the_banner_lists_the_runs_plausibility_flags_as_the_cli_does(page, tmp_path):
    # Far past the boundary behind an 8 m/s dip the cars brake harder than a car can
    # before two of them meet: the page says so with the CLI's own words.
    set_control(page, "depth", 8)
    set_control(page, "tau", 1.0)
    page.js("document.getElementById('export').click()")
    path = tmp_path / "flagged.toml"
    path.write_text(page.js("document.getElementById('toml').value"))
    banner = page.js("document.getElementById('banner').textContent")
    r = subprocess.run([CLI, "simulate", str(path), "--out", str(tmp_path / "run"), "-q", "--no-trajectory"],
                       capture_output=True, text=True)
    doc = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert doc["flags"], r.stderr
    messages = [w for w in doc["warnings"] if w.endswith("the run goes on")]
    assert len(messages) == len(doc["flags"])
    for message in messages:
        assert message in banner, (message, banner)
    set_control(page, "depth", 2)
    set_control(page, "tau", 0.18)


def test_update_time_is_measured_and_a_screenshot_written(page):
    set_control(page, "n", 50)
    totals = []
    for k in range(6):
        set_control(page, "tau", 0.15 + 0.01 * k)
        totals.append(page.js("explorerState.timings"))
    ms = sorted(t["total_ms"] for t in totals)
    report = {"followers": 50, "duration_s": 100, "median_total_ms": ms[len(ms) // 2], "min_total_ms": ms[0],
              "last": totals[-1]}
    out = os.path.join(PKG, "..")
    with open(os.path.join(out, "explorer-timing.json"), "w") as f:
        json.dump(report, f, indent=2)
    print("explorer update (50 followers, 100 s simulated, redrawn):", report)
    shot = page.call("Page.captureScreenshot", format="png")
    import base64
    with open(os.path.join(out, "explorer-screenshot.png"), "wb") as f:
        f.write(base64.b64decode(shot["data"]))
    assert page.errors == []


def _import(page, toml):
    page.js(f"document.getElementById('toml').value = {json.dumps(toml)}; document.getElementById('import').click()")
    return page.js("[document.getElementById('import-error').textContent,"
                   " document.getElementById('import-note').textContent, document.getElementById('alpha').value]")


def test_an_import_beyond_the_page_is_refused_not_clamped(page):
    base = ("m = 2.0\nl = 1.0\n[leader]\nspeed = 10.0\n[[vehicle]]\nalpha = 0.5\ntau = 0.3\nheadway = 20.0\n")
    before = page.js("document.getElementById('alpha').value")
    for change, message in (
            (("alpha = 0.5", "alpha = 5.0"), "alpha (mean) = 5 is outside the page's range [0.05, 2]"),
            (("tau = 0.3", "tau = 3.0"), "tau (mean) = 3 is outside the page's range"),
            (("speed = 10.0", "speed = 100.0"), "leader.speed = 100 is outside the page's range [2, 40]"),
            (("headway = 20.0", "headway = 1000.0"), "headway (mean) = 1000 is outside"),
            (("l = 1.0", "l = 5.0"), "l = 5 is outside the page's range [0, 3]"),
            (("speed = 10.0", 'profile = "sine"\nspeed = 10.0\namplitude = 1.0\nperiod = 10.0'),
             'leader.profile = "sine": the page draws'),
            (("speed = 10.0", 'profile = "dip"\nspeed = 10.0\ndepth = 1.0\ntime = 20.0\nduration = 4.0'),
             "the page's dip is at t = 5 s"),
            (("[[vehicle]]", "[[vehicle]]\ncount = 1000000"), "the page draws at most 100"),
            # A law the page has no sliders for, or followers it cannot give one value; a ring's kick.
            ((base, '[model]\nlaw = "custom"\nacceleration = "k*dv"\n[model.parameters]\nk = 1\n[leader]\n'
                    'speed = 10.0\n[[vehicle]]\ntau = 0.3\n'), '[model] law = "custom": the page has no field'),
            ((base, '[model]\nlaw = "acc"\n[leader]\nspeed = 10.0\n[[vehicle]]\nk1 = 0.2\nk2 = 0.5\n'
                    'time_headway = 1.0\ntau = 0.3\n[[vehicle]]\nk1 = 0.3\nk2 = 0.5\ntime_headway = 1.0\ntau = 0.3\n'),
             "the followers' k1 differ: the page gives them one value"),
            ((base, 'm = 2.0\nl = 1.0\n[road]\nkind = "ring"\nlength = 100.0\nspeed = 10.0\n[[vehicle]]\n'
                    'count = 5\nalpha = 0.5\ntau = 0.3\n[simulation.perturbation]\nvehicle = 2\nheadway = 1.0\n'),
             "the ring's perturbation: the page slows car 1")):
        error, _, alpha = _import(page, base.replace(*change))
        assert error.startswith("Not imported: ") or "at most 100" in error, error
        assert message in error, (message, error)
        assert alpha == before  # nothing changed
    error, note, _ = _import(page, base)
    assert error == "" and note == ""
    # The paper's platoon: imported, with what the page holds differently said.
    toml = open(os.path.join(PKG, "..", "..", "..", "examples", "paper_platoon.toml")).read()
    error, note, _ = _import(page, toml)
    assert error == "" and "family" in note and "exponential" in note, (error, note)
    assert page.errors == []


def test_a_ring_road_gives_the_cli_the_ring_verdict(page, tmp_path):
    # 10 identical cars spaced 20 m at 10 m/s (m 2, l 1: kappa beta* = 2.5 /s): the ring
    # loses stability at beta* tau = (pi/10) / (2 sin(pi/10)) = 0.5083, tau = 0.2033 s,
    # well before each car's own loop (tau = pi/5).
    for name, v in (("n", 10), ("alpha", 0.5), ("speed", 10), ("headway", 20), ("m", 2), ("l", 1), ("lag", 0),
                    ("spread_alpha", 0), ("spread_tau", 0), ("depth", 1)):
        set_control(page, name, v)
    set_control(page, "road", "ring")
    verdicts = []
    for tau in (0.19, 0.21):  # 0.21: beta* tau = 0.525, past mode 1 (0.508), short of mode 2 (0.535)
        set_control(page, "tau", tau)
        verdicts.append(page.js("[document.getElementById('r_verdict').textContent, explorerState.analysis.ring,"
                                " explorerState.rightmost[0], document.getElementById('regime').textContent]"))
    assert verdicts[0][0] == "locally stable" and verdicts[1][0] == "unstable", verdicts
    assert verdicts[0][2] < 0 < verdicts[1][2]  # the roots panel shows the ring's modes
    assert verdicts[1][1]["critical_mode"] == 1
    assert verdicts[1][3].startswith("stable")  # each car's own loop is still stable
    page.js("document.getElementById('export').click()")
    toml = page.js("document.getElementById('toml').value")
    assert 'kind = "ring"' in toml and "length = 200" in toml and "[leader]" not in toml
    path = tmp_path / "ring.toml"
    path.write_text(toml)
    r = subprocess.run([CLI, "analyze", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ring = json.loads(r.stdout)["ring"]
    shown = verdicts[1][1]
    for key in ("locally_stable", "critical_mode", "method"):
        assert ring[key] == shown[key], key
    assert ring["rightmost_root"]["re"] == pytest.approx(shown["rightmost_root"]["re"], rel=1e-9)
    assert ring["wave_speed_mps"] == pytest.approx(shown["wave_speed_mps"], rel=1e-9)
    # The simulation ran on the ring (positions round it) without a breakdown.
    assert page.js("explorerState.run.cause") == "completed"
    # And the exported ring comes back in.
    set_control(page, "road", "open")
    error, _, _ = _import(page, toml)
    assert error == "" and page.js("document.getElementById('road').value") == "ring"
    set_control(page, "road", "open")
    for name, v in (("n", 20), ("tau", 0.18), ("depth", 2)):
        set_control(page, name, v)
    assert page.errors == []


def test_a_law_selector_gives_the_cli_the_same_numbers(page, tmp_path):
    # The page's law sliders are the core's table, key for key.
    assert page.js("explorerState.lawTableMismatch") == []
    for name, v in (("n", 6), ("speed", 20), ("depth", 1), ("lag", 0), ("spread_tau", 0.2), ("tau", 0.3)):
        set_control(page, name, v)
    set_control(page, "law", "acc")
    set_control(page, "p_time_headway", 1.1)
    set_control(page, "p_k2", 0.3)
    page.js("document.getElementById('export').click()")
    toml = page.js("document.getElementById('toml').value")
    assert 'law = "acc"' in toml and "alpha" not in toml and "headway =" not in toml.replace("time_headway", "")
    shown = page.js("[explorerState.analysis, document.getElementById('regime').textContent, explorerState.rightmost]")
    path = tmp_path / "acc.toml"
    path.write_text(toml)
    r = subprocess.run([CLI, "analyze", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    a = shown[0]
    assert a["platoon"]["critical_vehicle"] == doc["platoon"]["critical_vehicle"]
    for mine, cli in zip(a["vehicles"], doc["vehicles"]):
        assert mine["rightmost_root"]["re"] == pytest.approx(cli["rightmost_root"]["re"], rel=1e-12)
        for key in ("locally_stable", "non_oscillatory", "string_stable", "equilibrium_spacing"):
            assert mine[key] == cli[key], key
    assert a["platoon"]["operating_range"]["string_stable"] == doc["platoon"]["operating_range"]["string_stable"]
    crit = a["platoon"]["critical_vehicle"] or a["platoon"]["slowest_vehicle"]
    c = doc["vehicles"][crit - 1]
    words = "unstable" if not c["locally_stable"] else "stable, " + (
        "non-oscillatory" if c["non_oscillatory"] else "oscillatory") + ", string " + (
        "stable" if c["string_stable"] else "unstable")
    assert shown[1] == words
    # The roots panel is that vehicle's loop: its rightmost root is the CLI's.
    assert shown[2][0] == pytest.approx(c["rightmost_root"]["re"], rel=1e-9)
    # The map's verdict at a cell centred on that vehicle's (tau, time_headway) is its verdict.
    h = c["parameters"]["time_headway"]
    cell = page.js(f"JSON.parse(ccfm.law_map(explorerState.toml, {crit}, 'time_headway', {h}, {h}, {2 * c['tau']}, 1))")
    rank = 4 if not c["locally_stable"] else (0 if c["non_oscillatory"] else 1) + (0 if c["string_stable"] else 2)
    assert cell["rank"] == [[rank]]
    # The exported scenario comes back in, law and keys.
    set_control(page, "law", "ghr")
    error, _, _ = _import(page, toml)
    assert error == "", error
    assert page.js("[document.getElementById('law').value, +document.getElementById('p_time_headway').value]") == [
        "acc", 1.1]
    assert page.js("explorerState.run.cause") == "completed"
    set_control(page, "law", "ghr")
    for name, v in (("n", 20), ("speed", 10), ("depth", 2), ("spread_tau", 0), ("tau", 0.18)):
        set_control(page, name, v)
    assert page.errors == []
