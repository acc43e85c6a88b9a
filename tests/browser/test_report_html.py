"""The HTML report in a real browser: headless Chromium loads index.html, every
image loads, every table is there and the page is no wider than the window (a
wide table scrolls in its own box). Skipped, with the reason, where Chromium is
not installed (Debian: apt-get install chromium)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH")
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip
# Appended to a copy of the page: what loaded, written into the title once the page has.
PROBE = """<script>window.addEventListener('load', () => {
  const imgs = [...document.images];
  const ok = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  const page = document.scrollingElement;
  document.title = `images ${ok}/${imgs.length}; tables ${document.querySelectorAll('table').length}; `
    + `overflow ${page.scrollWidth - page.clientWidth}`;
});</script>"""


def _probe(dom: str) -> tuple[int, int, int, int]:
    m = re.search(r"<title>images (\d+)/(\d+); tables (\d+); overflow (-?\d+)</title>", dom)
    assert m, dom[:500]
    return tuple(map(int, m.groups()))


def chromium(args: list[str], tmp: Path) -> str:
    out = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp / 'profile'}", *args],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    return out.stdout


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    import importlib.util

    from analysis import report

    # The synthetic runs of the report's own tests (tests/analysis/conftest.py).
    path = Path(__file__).resolve().parents[1] / "analysis" / "conftest.py"
    spec = importlib.util.spec_from_file_location("analysis_fixtures", path)
    fx = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fx)
    eval_episodes, write_run = fx.eval_episodes, fx.write_run

    root = tmp_path_factory.mktemp("browser")
    ev = write_run(root / "eval", eval_episodes())
    return report.build([ev]), root


def test_index_html_renders_with_its_images_and_tables(built):
    rep, root = built
    probe = rep.out / "probe.html"
    probe.write_text((rep.out / "index.html").read_text().replace("</body>", PROBE + "</body>"))
    dom = chromium(["--window-size=1200,900", "--virtual-time-budget=5000", "--dump-dom",
                    probe.as_uri()], root)  # fmt: skip
    ok, n_img, n_tables, overflow = _probe(dom)
    figures = [i for i in rep.items if i.figure]
    assert n_img == len(figures) > 0 and ok == n_img  # every figure loaded
    assert n_tables >= sum(len(i.tables) for i in rep.items)
    assert overflow <= 0  # no table makes the page wider than the window
    shot = root / "index.png"
    chromium(["--window-size=1200,2400", f"--screenshot={shot}", (rep.out / "index.html").as_uri()], root)
    assert shot.is_file() and shot.stat().st_size > 20000  # a page, not a blank
    # The overflow probe can fail: the same page with one element wider than the
    # window reads as wider than the window.
    wide = rep.out / "probe_wide.html"
    wide.write_text(probe.read_text().replace("</body>", '<div style="width:3000px">wide</div></body>'))
    dom = chromium(["--window-size=1200,900", "--virtual-time-budget=5000", "--dump-dom",
                    wide.as_uri()], root)  # fmt: skip
    assert _probe(dom)[3] > 1000
