"""What a paper figure needs from the report: short configuration labels, one colour per
configuration across every figure, each experiment's own x unit, and panel grids."""
import matplotlib
import pandas as pd
import yaml

from discor_platform.analysis.style import Style, colours, short_labels, x_unit
from discor_platform.analysis.report import report
from conftest import make_run


def test_short_labels_keep_what_differs_and_drop_the_shared_algo():
    names = ["fqi [weighting=per]", "fqi [weighting=discor]",
             "fqi [weighting=discor, algo.weighting.exact_base=replay]"]
    assert short_labels(names) == {"fqi [weighting=per]": "per", "fqi [weighting=discor]": "discor",
                                   "fqi [weighting=discor, algo.weighting.exact_base=replay]":
                                       "discor, exact_base=replay"}
    # several algorithms: the algorithm stays in front
    assert short_labels(["sac [weighting=uniform]", "dqn [weighting=uniform]"]) == {
        "sac [weighting=uniform]": "sac: uniform", "dqn [weighting=uniform]": "dqn: uniform"}
    assert short_labels(["sac"]) == {"sac": "sac"}


def test_one_colour_per_configuration_whatever_the_subset():
    every = colours(["c", "a", "b"])
    assert len(set(every.values())) == 3
    assert every == colours(["a", "b", "c"])  # the order a figure meets them in does not matter
    style = Style(["a", "b"], {"cliffwalk": x_unit("tabular", "exact")})
    assert style.xlabel("cliffwalk") == "FQI iterations" and style.xlabel("hopper") == "environment steps"
    assert x_unit("atari", "online") == "agent steps (4 frames each)"


def _exact_run(root, env, weighting, seed, values):
    d = make_run(root, env=env, algo="fqi", seed=seed, values=values, suite="tabular")
    cfg = yaml.safe_load((d / ".hydra" / "config.yaml").read_text())
    cfg["algo"]["weighting"]["name"] = weighting
    cfg["trainer"]["source"] = "exact"
    (d.parent.parent / f"fqi-{weighting}").mkdir(exist_ok=True)
    target = d.parent.parent / f"fqi-{weighting}" / d.name
    d.rename(target)
    (target / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    ev = pd.read_csv(target / "eval.csv").assign(value_error=[5.0, 1.0], delta_value_error=[0.0, 2.0],
                                                 delta_spearman=[float("nan"), 0.5], delta_covers_frac=[0.0, 1.0])
    ev.to_csv(target / "eval.csv", index=False)


def test_an_exact_mode_report_has_grids_the_error_figure_and_fqi_iterations(tmp_path, monkeypatch):
    for env in ("cliffwalk", "sparsegraph"):
        for w in ("uniform", "discor"):
            for s in range(2):
                _exact_run(tmp_path / "runs", env, w, s, (0.0, 1.0 + s))
    seen = {}
    real = matplotlib.axes.Axes.set

    def spy(self, **kw):  # the x labels every figure sets
        if "xlabel" in kw:
            seen.setdefault(kw["xlabel"], 0)
            seen[kw["xlabel"]] += 1
        return real(self, **kw)

    monkeypatch.setattr(matplotlib.axes.Axes, "set", spy)
    out = tmp_path / "rep"
    report([tmp_path / "runs"], out, quiet=True)
    figs = {p.name for p in (out / "figures").iterdir()}
    assert {"grid_curve_return_mean.png", "grid_final_return_mean.png", "grid_curve_value_error.png",
            "delta_vs_value_error.png"} <= figs
    # two environments: each one's own curve is a PNG for the dashboard; its vector panel is in the grid
    assert {"curve_cliffwalk.png", "grid_curve_return_mean.svg"} <= figs and "curve_cliffwalk.svg" not in figs
    assert seen.get("FQI iterations", 0) > 0 and "environment steps" not in seen


def test_solved_at_is_the_first_step_from_which_the_criterion_holds():
    import numpy as np

    from discor_platform.analysis.solve import solved_at

    steps = np.arange(5)
    assert solved_at(steps, np.array([5, 0.5, 2, 0.005, 0.001]), "<=", 0.01) == 3  # 0.5 then 2: not yet
    assert solved_at(steps, np.array([0.0, 0, 0, 0, 0.5]), "<=", 0.01) == float("inf")  # fails at the end
    assert solved_at(steps, np.array([0.95, 0.91, 0.92, 0.99, 1.0]), ">=", 0.9) == 0


def test_figures_keep_text_as_text_a_palette_png_and_a_long_legend_off_the_curves(tmp_path):
    import matplotlib.pyplot as plt
    from PIL import Image

    from discor_platform.analysis.figures import _save, legend

    fig, ax = plt.subplots(figsize=(4, 3))
    for i in range(8):
        ax.plot([0, 1], [i, i + 1], label=f"config {i}")
    ax.set(xlabel="FQI iterations")
    legend(ax)
    fig.canvas.draw()
    box = ax.get_legend().get_window_extent()
    assert box.x0 > ax.get_window_extent().x1  # 8 lines: the legend is right of the axes, not over them
    _save(fig, tmp_path, "f")
    svg = (tmp_path / "f.svg").read_text()
    assert ">FQI iterations</text>" in svg and ">config 7</text>" in svg  # searchable, editable text
    import re

    coords = [x for d in re.findall(r'\sd="([^"]*)"', svg) for x in re.findall(r"-?[\d.]+", d)]
    assert coords and all(len(x.partition(".")[2]) <= 2 for x in coords)  # paths to 0.01 pt
    assert any("." in x for x in coords)  # rounded, not truncated to integers
    png = Image.open(tmp_path / "f.png")
    assert png.mode == "P" and png.size[0] > 4 * 110  # palette; the legend widened the picture
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="one")
    legend(ax)
    fig.canvas.draw()
    assert ax.get_window_extent().contains(*ax.get_legend().get_window_extent().p0)  # a short one stays inside
