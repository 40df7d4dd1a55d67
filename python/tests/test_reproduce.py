"""`python3 -m ccfm reproduce` end to end: every file, and the page in headless Chromium."""
import os
import shutil
import subprocess
import sys
import tempfile

import pytest

from ccfm.reproduce import reproduce

FIGS = ["stability_chart", "rate_of_convergence", "bifurcation_diagram", "bifurcation_orbits", "simulations",
        "timespace", "regime_map", "robust_spread", "laws", "ring", "lag_charts"]


@pytest.fixture(scope="module")
def results():
    out = tempfile.mkdtemp(prefix="ccfm-results-")
    info = reproduce(out, progress=False)
    yield out, info
    shutil.rmtree(out, ignore_errors=True)


def test_every_figure_png_svg_csv(results):
    out, info = results
    assert info["figures"] == FIGS
    for f in FIGS:
        for ext in ("png", "svg", "csv"):
            p = os.path.join(out, f"{f}.{ext}")
            assert os.path.getsize(p) > 100, p
    assert not [n for n in os.listdir(out) if n.startswith(".")]  # no temporary files left
    page = open(os.path.join(out, "index.html")).read()
    assert "the paper says" in page and len(info["claims"]) >= 6


def test_page_loads_in_headless_chromium(results):
    out, _ = results
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.fail("chromium is not installed (scripts/setup.sh installs it)")
    profile = tempfile.mkdtemp(prefix="ccfm-chromium-")
    try:
        cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               f"--user-data-dir={profile}", "--allow-file-access-from-files", "--virtual-time-budget=10000",
               "--dump-dom", "file://" + os.path.join(out, "index.html")]
        dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert "<h1>The paper, reproduced and corrected</h1>" in dom
    assert 'data-images-ok="true"' in dom, dom[-2000:]


def test_module_entry_point_runs(tmp_path):
    r = subprocess.run([sys.executable, "-m", "ccfm", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "reproduce" in r.stdout


def test_reproduce_links_the_explorer(results):
    out, _ = results
    assert os.path.exists(os.path.join(out, "explorer.html")), "the explorer was not built or not copied"
    assert os.path.getsize(os.path.join(out, "ccfm_core.js")) > 100000  # the core, WebAssembly inlined
    assert 'href="explorer.html"' in open(os.path.join(out, "index.html")).read()


def test_reproduce_links_the_docs_site_when_built(tmp_path, monkeypatch):
    """The page links build/docs/html when the site was built beside the package
    (found from the package's own path), and says how to build it otherwise."""
    from ccfm import reproduce as R
    pkg = tmp_path / "build" / "python" / "ccfm"
    pkg.mkdir(parents=True)
    monkeypatch.setattr(R, "__file__", str(pkg / "reproduce.py"))
    assert R._docs_site() is None
    R._write_index(str(tmp_path), [], [], False, R._docs_site())
    assert "target docs" in (tmp_path / "index.html").read_text()
    site = tmp_path / "build" / "docs" / "html"
    site.mkdir(parents=True)
    (site / "index.html").write_text("<html></html>")
    uri = R._docs_site()
    assert uri == (site / "index.html").as_uri()
    R._write_index(str(tmp_path), [], [], False, uri)
    assert f'href="{uri}"' in (tmp_path / "index.html").read_text()


def test_a_full_disk_is_one_line_and_exit_2(monkeypatch, capsys, tmp_path):
    # What savefig raises when the disk fills: the staging folder's error, not a traceback.
    import errno
    import ccfm.__main__ as M

    def full(out, progress=True):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / ".out.partial-x" / "fig.png"))
    monkeypatch.setattr(M, "reproduce", full)
    assert M.main(["reproduce", "--out", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0] and err[0].startswith("ccfm: error: "), err
    assert not (tmp_path / "out").exists()
