"""index.html: a self-contained offline dashboard (no CDN, no network; figures beside it).
Every string from a run is escaped; the page's script only shows and hides rows."""
from __future__ import annotations

import html
import json
import os
import time
from pathlib import Path
from typing import Dict, List, Optional

_SCRIPT = """
const sel = {suite: document.getElementById('f-suite'), env: document.getElementById('f-env'),
             algo: document.getElementById('f-algo')};
function apply() {
  const want = {}; for (const k in sel) want[k] = sel[k].value;
  document.querySelectorAll('[data-filterable]').forEach(el => {
    let show = true;
    for (const k in want) {
      const v = el.dataset[k];
      if (want[k] !== '*' && v !== undefined && v !== '*' && v !== want[k]) show = false;
    }
    el.style.display = show ? '' : 'none';
  });
  const shown = document.querySelectorAll('tr.run[data-filterable]:not([style*="none"])').length;
  document.getElementById('shown').textContent = shown;
  const parts = []; for (const k in want) if (want[k] !== '*') parts.push(k + '=' + encodeURIComponent(want[k]));
  history.replaceState(null, '', parts.length ? '#' + parts.join('&') : location.pathname);
}
for (const part of location.hash.slice(1).split('&')) {
  const [k, v] = part.split('=');
  if (sel[k] && v !== undefined) sel[k].value = decodeURIComponent(v);
}
for (const k in sel) sel[k].addEventListener('change', apply);
apply();
"""

_STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em;color:#222} table{border-collapse:collapse;font-size:13px}
td,th{border:1px solid #ccc;padding:3px 6px;text-align:left;vertical-align:top} th{background:#f0f0f0}
.finished{color:#1a7f37}.running{color:#0969da}.failed{color:#cf222e}.stale{color:#9a6700}.stopped{color:#9a6700}
figure{display:inline-block;margin:6px;border:1px solid #ddd;padding:4px} figure img{max-width:560px}
.filters select{margin-right:1em} pre{margin:0;font-size:11px;max-width:520px;overflow:auto}
#summary code{font-size:11px} .note{font-size:13px;max-width:1100px} dt{font-weight:bold;margin-top:4px}
dd{margin-left:1.5em;font-size:13px;max-width:900px}
"""


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _options(name: str, values) -> str:
    opts = "".join(f'<option value="{_e(v)}">{_e(v)}</option>' for v in sorted(set(values)))
    return f'<label>{_e(name)} <select id="f-{_e(name)}"><option value="*">all</option>{opts}</select></label>'


def write(out: Path, runs: List[dict], figures: List[dict], skipped: List[dict], summary_html: str, title: str,
          partly_read: List[dict] = (), diverged: List[dict] = (), failed_figures: List[dict] = (),
          live: Optional[float] = None, glossary_html: str = "") -> Path:
    rows = []
    for r in runs:
        rel = os.path.relpath(r["path"], out)
        cfg = json.dumps(r["config"], indent=1, sort_keys=True, default=str)
        diff = "; ".join(f"{k}={v}" for k, v in r.get("differs", {}).items())
        rows.append(
            f'<tr class="run" data-filterable data-suite="{_e(r["suite"])}" data-env="{_e(r["env"])}" '
            f'data-algo="{_e(r["algo"])}"><td>{_e(r["experiment"])}</td><td>{_e(r["env"])}</td>'
            f'<td>{_e(r["config_name"])}</td><td>{_e(r["seed"])}</td>'
            f'<td class="{_e(r["status"])}">{_e(r["status"])}</td>'
            f'<td>{_e(r["last_step"])}</td><td>{_e(r["final"])}</td><td>{_e(diff)}</td>'
            f'<td><a href="{_e(rel)}">{_e(rel)}</a></td><td><details><summary>config</summary><pre>{_e(cfg)}</pre>'
            f"</details></td></tr>")
    figs = "".join(
        f'<figure data-filterable data-env="{_e(f.get("env", "*"))}" data-suite="{_e(f.get("suite", "*"))}">'
        f'<img src="figures/{_e(f["file"])}" alt="{_e(f["caption"])}">'
        f'<figcaption>{_e(f["caption"])}</figcaption></figure>'
        for f in figures)
    skipped_html = "".join(f"<li>{_e(s['path'])}: {_e(s['reason'])}</li>" for s in skipped) or "<li>none</li>"
    diverged_html = ("<h2>Diverged</h2><ul id=\"diverged\">" + "".join(
        f"<li>{_e(s['path'])}: {_e(s['reason'])}</li>" for s in diverged) + "</ul>") if diverged else ""
    partly_html = ("<h2>Partly read</h2><ul id=\"partly-read\">" + "".join(
        f"<li>{_e(s['path'])}: {_e(s['reason'])}</li>" for s in partly_read) + "</ul>") if partly_read else ""
    failed_html = ("<h2>Figures not drawn</h2><ul id=\"failed-figures\">" + "".join(
        f"<li>{_e(s['path'])}: {_e(s['reason'])}</li>" for s in failed_figures) + "</ul>") if failed_figures else ""
    refresh, banner = "", ""
    if live is not None:  # report --watch: the page follows the runs
        running = sum(r["status"] == "running" for r in runs)
        refresh = f'<meta http-equiv="refresh" content="{max(1, round(live))}">'
        banner = (f'<p id="live" class="running">Live: written at {_e(time.strftime("%Y-%m-%d %H:%M:%S"))}, '
                  f"rewritten every {live:g} s while runs train; {running} of the {len(runs)} runs shown are running "
                  "(their last evaluations are not final; runs with no evaluation yet are under Skipped).</p>")
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">{refresh}<title>{_e(title)}</title><style>{_STYLE}</style></head>
<body><h1>{_e(title)}</h1>{banner}
<p>{len(runs)} runs ({_e(", ".join(f"{k}: {v}" for k, v in _counts(runs).items()))}); seeds are the unit of every
statistic; configurations that differ in anything but the seed are never pooled.</p>
<h2>Summary</h2>{summary_html}
<div class="filters">{_options("suite", [r["suite"] for r in runs])}{_options("env", [r["env"] for r in runs])}
{_options("algo", [r["algo"] for r in runs])} <span><b id="shown">{len(runs)}</b> runs shown</span></div>
<h2>Figures</h2><div id="figures">{figs}</div>
<h2>What the figures show</h2>{glossary_html}
<h2>Runs</h2><table id="runs"><thead><tr><th>experiment</th><th>env</th><th>configuration</th><th>seed</th>
<th>status</th><th>last step</th><th>final value</th><th>differs from siblings</th><th>directory</th><th>config</th>
</tr></thead><tbody>{"".join(rows)}</tbody></table>
<h2>Skipped</h2><ul id="skipped">{skipped_html}</ul>{diverged_html}{partly_html}{failed_html}
<script>{_SCRIPT}</script></body></html>
"""
    path = out / "index.html"
    path.write_text(page)
    return path


def _counts(runs: List[dict]) -> Dict[str, int]:
    counts: Dict[str, int] = {}
    for r in runs:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return counts
