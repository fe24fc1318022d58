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
    (grey,) = [
        line
        for line in panel_ax.get_lines()
        if line.get_label().startswith("no gain: baseline in drag by the panel method")
    ]
    np.testing.assert_allclose(np.c_[grey.get_xdata(), grey.get_ydata()], drag[["strouhal", "heave_accel_ratio"]])
    # the unsteady model's own map: all its gains defined, none grey
    assert not [line for line in fig.axes[0].get_lines() if line.get_label().startswith("no gain")]


def test_a_fronts_gains_beyond_its_axis_are_counted_by_model_with_their_span():
    """The committed paper-st04 front: its quasi-steady gains run to +3254% at the tightest limits
    (a baseline of CT 0.016), 8 of them past the axis's +60% (+86% the least), and 3 by the panel
    method (+100% to +430%); the line used to blame a 'baseline CT near zero', false at a baseline
    of CT 0.53 (+86%)."""
    from foilopt.studies.pareto import family_curve

    problem = foilopt.Problem.from_toml(ROOT / "problems" / "paper-st04.toml")
    front = pd.read_csv(ROOT / "results" / "paper-st04" / "pareto.csv")
    curve, named = family_curve(problem, "heave", betas=8)
    fig = plots.pareto_front(
        front, curve, named, problem, "heave", float(front.limit.iloc[0] / front.limit_ratio.iloc[0])
    )
    (text,) = [t.get_text() for ax in fig.axes for t in ax.texts if "beyond the axis" in t.get_text()]
    assert text == ("gains beyond the axis: 8 by the quasi-steady model (+86% to +3254%), 3 by the panel method "
                    "(+100% to +430%)")  # fmt: skip


def test_the_sweep_maps_legend_is_grey_but_for_the_rings_red(unsteady_sweep):
    """A marker's colour in the legend would read as a gain: the status entries are grey or black,
    on both maps; the beyond-the-measured-angle ring keeps its red (the panel map's legend is built
    after the rings are drawn: it once undid the greying)."""
    from matplotlib.colors import to_rgba

    _, _, fig = unsteady_sweep
    for ax in fig.axes[:2]:
        legend = ax.get_legend()
        for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=True):
            if not isinstance(handle, PathCollection):
                continue
            edges = {tuple(np.round(c, 3)) for c in handle.get_edgecolors()}
            faces = {tuple(np.round(c, 3)) for c in handle.get_facecolors() if c[3] > 0}
            if text.get_text().startswith("effective angle beyond"):
                assert edges == {tuple(np.round(to_rgba("tab:red"), 3))}
            else:
                assert edges == {(0.0, 0.0, 0.0, 1.0)}, text.get_text()
                assert faces <= {tuple(np.round(to_rgba("0.5"), 3))}, text.get_text()


def test_a_sweep_map_says_why_a_point_has_no_gain_and_draws_one_beyond_its_range():
    """A missing gain is labelled by its cause, from the table (no baseline; not re-scored); a
    table whose every gain is past the axis's end is drawn (it raised on an inverted colour range,
    and the sweep's files are written after the map)."""
    table = pd.read_csv(ROOT / "results" / "sweep-st-limit-unsteady" / "sweep.csv")
    problem = foilopt.Problem.from_toml(ROOT / "problems" / "sweep-st-limit-unsteady.toml")
    t = table.copy()
    t.loc[0, ["baseline_profile", "baseline_ct", "gain", "gain_panel", "baseline_ct_panel"]] = np.nan
    t.loc[1, ["ct_panel", "gain_panel"]] = np.nan
    fig = plots.sweep_map(t, ["strouhal", "heave_accel_ratio"], problem)
    labels = {ax.get_title().split("\n")[0]: [ln.get_label() for ln in ax.get_lines()] for ax in fig.axes[:2]}
    assert labels["gain, unsteady model"] == ["no gain: no admissible baseline (1)"]
    assert sorted(labels["gain, panel method"]) == [
        "no gain: baseline in drag by the panel method (1)",
        "no gain: baseline not re-scored (1)",
        "no gain: not re-scored by the panel method (1)",
    ]
    high = table.assign(gain=0.8 + 0.01 * table.index, gain_panel=0.9)  # every gain past +60%
    fig = plots.sweep_map(high, ["strouhal", "heave_accel_ratio"], problem)
    assert "30 beyond the colour range" in fig.axes[0].get_title()
    with pytest.raises(ValueError, match="no rows"):
        plots.sweep_map(table.iloc[:0], ["strouhal", "heave_accel_ratio"], problem)
