"""What the sweep map draws is what the table holds: a point's colour is its gain (hollow
markers too), a gain beyond the colour range is written out, and a point whose baseline is in
drag (no relative gain) is drawn apart, not at the range's end."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib import colormaps
from matplotlib.collections import PathCollection

import foilopt
from foilopt import plots
from foilopt.plots import GAIN_AXIS

ROOT = Path(__file__).parents[1]


@pytest.fixture(scope="module")
def unsteady_sweep():
    table = pd.read_csv(ROOT / "results" / "sweep-st-limit-unsteady" / "sweep.csv")
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "sweep-st-limit-unsteady.toml")
    return table, problem, plots.sweep_map(table, ["strouhal", "heave_accel_ratio"], problem)


def _gain_from_colour(rgba, lo, hi):
    """Invert viridis by its nearest entry: the gain (%) a colour stands for."""
    lut = colormaps["viridis"](np.linspace(0.0, 1.0, 256))[:, :3]
    i = np.argmin(((lut - np.asarray(rgba)[:3]) ** 2).sum(axis=1))
    return lo + (hi - lo) * i / 255


@pytest.mark.parametrize("panel, column", [(0, "gain"), (1, "gain_panel")])
def test_every_marker_of_the_sweep_map_is_coloured_by_its_own_gain(unsteady_sweep, panel, column):
    table, _, fig = unsteady_sweep
    ax = fig.axes[panel]  # the two maps, then their colour bars
    assert ax.get_title().startswith("gain, panel method" if panel else "gain, unsteady model")
    gain = 100 * table[column].to_numpy(dtype=float)
    finite = np.isfinite(gain)
    lo, hi = max(GAIN_AXIS[0], gain[finite].min()), min(GAIN_AXIS[1], gain[finite].max())
    step = (hi - lo) / 255
    seen = 0
    for coll in ax.collections:
        if not isinstance(coll, PathCollection) or coll.get_label().split(" (")[0] not in plots.STATUS_MARKERS:
            continue
        status = coll.get_label().split(" (")[0]
        faces, edges = coll.get_facecolors(), coll.get_edgecolors()
        colours = faces if status == "optimal" else edges  # hollow markers carry the colour on their edge
        if status != "optimal":
            assert len(faces) == 0 or np.all(faces[:, 3] == 0)  # hollow
        for (x, y), rgba in zip(coll.get_offsets(), colours, strict=True):
            row = table[np.isclose(table.strouhal, x) & np.isclose(table.heave_accel_ratio, y)]
            assert len(row) == 1 and row.status.iloc[0] == status
            expected = float(np.clip(100 * row[column].iloc[0], lo, hi))
            assert _gain_from_colour(rgba, lo, hi) == pytest.approx(expected, abs=1.5 * step)
            seen += 1
    assert seen == int(finite.sum())  # every point with a gain, none twice


def test_the_sweep_map_writes_out_gains_beyond_its_colours_and_sets_apart_a_baseline_in_drag(unsteady_sweep):
    table, _, fig = unsteady_sweep
    panel_ax = fig.axes[1]
    assert panel_ax.get_title().startswith("gain, panel method")
    written = sorted(t.get_text() for t in panel_ax.texts if t.get_text().endswith("%"))
    # the committed sweep's two panel gains over 60%: +258% (St 0.6, ratio 1.1) and +7803% (1.0)
    beyond = 100 * table.gain_panel[table.gain_panel * 100 > GAIN_AXIS[1]]
    assert written == sorted(f"{g:+.0f}%" for g in beyond) and len(written) == 2
    assert "2 beyond the colour range" in panel_ax.get_title()
    # St 0.6, ratio 0.9: a cycle (CT_panel 0.78) over a baseline in drag (-0.31): grey, not a colour
    drag = table[table.baseline_ct_panel <= 0]
    assert len(drag) == 1 and drag.ct_panel.notna().all()
    (grey,) = [line for line in panel_ax.get_lines() if line.get_label().startswith("no gain: baseline CT <= 0")]
    np.testing.assert_allclose(np.c_[grey.get_xdata(), grey.get_ydata()], drag[["strouhal", "heave_accel_ratio"]])
    # the unsteady model's own map: all its gains defined, none grey
    assert not [line for line in fig.axes[0].get_lines() if line.get_label().startswith("no gain")]


def test_a_fronts_gains_beyond_its_axis_are_counted_with_their_span():
    from foilopt.studies.pareto import family_curve

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    front = pd.read_csv(ROOT / "results" / "paper-st04" / "pareto.csv")
    curve, named = family_curve(problem, "heave", betas=8)
    fig = plots.pareto_front(
        front, curve, named, problem, "heave", float(front.limit.iloc[0] / front.limit_ratio.iloc[0])
    )
    every = 100 * np.concatenate([front.gain.to_numpy(), front.gain_panel.dropna().to_numpy()])
    lo, hi = fig.axes[-1].get_ylim() if len(fig.axes) == 2 else fig.axes[1].get_ylim()
    out = every[(every > hi) | (every < lo)]
    assert out.size >= 2  # the committed front has gains to +3254% over a baseline of CT 0.016
    (text,) = [t.get_text() for ax in fig.axes for t in ax.texts if "beyond the axis" in t.get_text()]
    assert text == f"{out.size} gains beyond the axis: {out.min():+.0f}% to {out.max():+.0f}%"
