"""The report's plots show what they plot: every policy's label inside the saved figure."""

import pandas as pd

from pose6daug.report import plots


def test_hard_plot_legend_names_every_policy_inside_the_figure(monkeypatch, tmp_path):
    pols = ["base", "expert", "base_ft", "edit2d", "mimicgen", "swap", "swap_mix", "swap_raycast_fit"]
    t2 = pd.DataFrame({"object_id": ["bottle_1", "jar_3", "all hard objects"]})
    for k, p in enumerate(pols):
        t2[f"{p}_mean"] = 0.1 * k
        t2[f"{p}_ci_lo"], t2[f"{p}_ci_hi"] = 0.0, 0.1 * k + 0.05
    saved = {}

    def keep(fig, path):
        fig.canvas.draw()
        saved["fig"] = fig

    monkeypatch.setattr(plots, "_save_figure", keep)
    plots.plot_hard(t2, tmp_path / "hard_objects.png")
    fig = saved["fig"]
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    texts = fig.axes[0].get_legend().get_texts()
    assert [t.get_text() for t in texts] == pols
    for t in texts:
        box = t.get_window_extent(renderer)
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1, (
            t.get_text()
        )
