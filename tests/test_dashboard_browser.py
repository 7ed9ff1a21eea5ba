"""The dashboard in a real headless browser (Debian's chromium; .ci/run installs it):
it loads from disk without console errors, its filters change what is shown, and a
screenshot is not blank."""
import re
import shutil
import subprocess

import pytest

from conftest import make_run
from discor_platform.analysis.report import report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None,
                                reason="chromium not installed (apt-get install chromium; .ci/run does)")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-logging=stderr", "--v=0"]


def _chromium(tmp_path, *args):
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", *args],
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def page(tmp_path):
    for env in ("alpha", "beta"):
        for algo in ("sac", "discor_sac"):
            for s in range(2):
                make_run(tmp_path / "runs", env=env, algo=algo, seed=s, values=(0.0, 1.0 + s))
    return report([tmp_path / "runs"], tmp_path / "out", quiet=True)


def _console_errors(stderr: str):
    return [ln for ln in stderr.splitlines() if "CONSOLE" in ln and ("Uncaught" in ln or "Error" in ln)]


def test_loads_without_console_errors_and_filters(page, tmp_path):
    everything = _chromium(tmp_path, "--dump-dom", page.as_uri())
    assert everything.returncode == 0 and not _console_errors(everything.stderr), everything.stderr[-2000:]
    assert 'id="shown">8<' in everything.stdout
    filtered = _chromium(tmp_path, "--dump-dom", page.as_uri() + "#env=beta&algo=discor_sac")
    assert not _console_errors(filtered.stderr)
    assert 'id="shown">2<' in filtered.stdout
    rows = re.findall(r'<tr class="run"[^>]*>', filtered.stdout)
    visible = [r for r in rows if "display: none" not in r]
    assert len(rows) == 8 and len(visible) == 2
    assert all('data-env="beta"' in r and 'data-algo="discor_sac"' in r for r in visible)
    figures = re.findall(r'<figure[^>]*>', filtered.stdout)
    hidden = [f for f in figures if "display: none" in f]
    assert hidden and all('data-env="alpha"' in f for f in hidden)  # alpha's figures are hidden


def test_screenshot_is_not_blank(page, tmp_path):
    import matplotlib.image

    shot = tmp_path / "shot.png"
    proc = _chromium(tmp_path, "--window-size=1200,900", f"--screenshot={shot}", page.as_uri())
    assert proc.returncode == 0 and shot.is_file(), proc.stderr[-2000:]
    pixels = matplotlib.image.imread(shot)
    assert pixels.shape[0] >= 800 and pixels.std() > 0.05  # text and figures, not a white page


def test_the_summary_table_comes_first_with_how_each_score_was_made(page, tmp_path):
    dom = _chromium(tmp_path, "--dump-dom", page.as_uri())
    assert dom.returncode == 0 and not _console_errors(dom.stderr), dom.stderr[-2000:]
    html = dom.stdout
    assert html.index('id="summary"') < html.index('id="figures"') < html.index('id="runs"')
    table = html[html.index('id="summary"'):html.index("</table>", html.index('id="summary"'))]
    rows = re.findall(r"<tr><td>(\w+)</td><td>(\w+)</td>", table)
    assert sorted(rows) == [(e, a) for e in ("alpha", "beta") for a in ("discor_sac", "sac")]
    assert table.count("100 environment steps") == 4 and table.count("2: 0, 1") == 4  # budget; seeds
    assert "(no .hydra/overrides.yaml)" in table  # these synthetic runs have no command to show
    assert "<pre>" not in html.split('id="runs"')[0]  # no raw Markdown above the runs
    assert "the undiscounted evaluation return" in html and 'id="glossary"' in html
