"""Figures. Each function takes tables (never solvers) and returns a matplotlib Figure.

Figures are built on :class:`matplotlib.figure.Figure` directly, not through pyplot: no global
state, nothing piles up over a long ``regenerate``, and any backend (or none) works. In a
notebook, a returned figure shows when it is the cell's last expression.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from foilopt.model.evaluate import reference_of
from foilopt.studies.paper import ProfileStudy, error_summaries

PROFILE_STYLE = {
    "harmonic": {"color": "tab:blue", "marker": "o"},
    "square": {"color": "black", "marker": "s"},
    "sawtooth": {"color": "tab:green", "marker": "^"},
    "cosine": {"color": "tab:orange", "marker": "v"},
    "modified": {"color": "tab:red", "marker": "D"},
}


def _subtitle(study: ProfileStudy) -> str:
    p = study.problem
    return (
        f"{p.name}: {p.motion.kinematics}, h0/c = {p.motion.heave_amplitude:g}, U = {p.flow.speed:g} m/s, "
        f"alpha_max = {p.motion.alpha_max_deg:g} deg"
    )


def fig10(study: ProfileStudy):
    """Paper Fig. 10: CT/St^2 of each profile, and thrust of modified relative to the others."""
    df = study.profiles
    loss = study.problem.profiles.thrust_loss
    fig = Figure(figsize=(11, 4.3))
    (ax1, ax2) = fig.subplots(1, 2)
    for name, grp in df.groupby("profile", sort=False):
        label = f"modified (largest beta within {loss:.0%} of square)" if name == "modified" else name
        ax1.plot(grp.St, grp.ct / grp.St**2, ms=4, label=label, **PROFILE_STYLE[name])
    ax1.set(xlabel="St", ylabel="CT / St$^2$", title="(a) thrust coefficient over St$^2$")
    ax1.legend(fontsize=8)
    mod = df[df.profile == "modified"].set_index("St").ct
    for name in ("harmonic", "cosine", "sawtooth"):
        other = df[df.profile == name].set_index("St").ct
        ax2.plot(mod.index, mod / other, ms=4, label=f"modified / {name}", **PROFILE_STYLE[name])
    ax2.axhline(1.0, color="gray", lw=0.8)
    ax2.set(xlabel="St", ylabel="CT(modified) / CT(profile)", title="(b) thrust of modified relative to the others")
    ax2.legend(fontsize=8)
    fig.suptitle(_subtitle(study), fontsize=9)
    fig.tight_layout()
    return fig


def fig9(study: ProfileStudy):
    """Paper Fig. 9: contours of CT(modified)/CT(square) over beta and St, with Table 1."""
    bm = study.beta_map.pivot(index="beta", columns="St", values="ct_ratio")
    fig = Figure(figsize=(6.5, 4.8))
    ax = fig.subplots()
    levels = np.round(np.arange(0.5, 1.001, 0.05), 2)
    cs = ax.contour(bm.columns, bm.index, bm.values, levels=levels, cmap="viridis")
    ax.clabel(cs, fontsize=7, fmt="%.2f")
    t1 = study.table1
    loss = study.problem.profiles.thrust_loss
    ax.plot(t1.St, t1.beta, "r-", lw=2, label=f"Table 1: largest beta with CT >= {1 - loss:.2f} CT(square)")
    ax.set(xlabel="St", ylabel="slope factor beta", title="CT(modified) / CT(square)", ylim=(0, 1.02))
    ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(_subtitle(study), fontsize=9)
    fig.tight_layout()
    return fig


def fig5(study: ProfileStudy):
    """Paper Fig. 5: the model's harmonic motion against the measured CT and efficiency, with the
    unsteady model's and the panel method's scores of the same motion at the measured St."""
    val = study.validation
    curve = study.profiles[study.profiles.profile == "harmonic"]
    fig = Figure(figsize=(11, 5.0))
    (ax1, ax2) = fig.subplots(1, 2)
    for ax, q, attr, label in ((ax1, "CT", "ct", "CT"), (ax2, "eta", "efficiency", "efficiency")):
        own = f"{study.problem.model.forces} model"
        ax.plot(curve.St, curve[attr], "k-", label=f"{own} (harmonic motion)")
        ax.plot(val[val.quantity == q].St, val[val.quantity == q].model, "kx", label=f"{own} at the measured St")
        for column, style, scorer in (("panel_fine", "^", "panel method (twice the panels)"),
                                      ("unsteady", "s", "unsteady model")):  # fmt: skip
            if column in val:
                sub = val[(val.quantity == q) & (val.source == "digitised")]
                ax.plot(sub.St, sub[column], style, mfc="none", ms=6, label=f"{scorer} at the measured St")
        for src, mk in (("digitised", "o"), ("point", "*")):
            sub = val[(val.quantity == q) & (val.source == src)]
            if len(sub):
                ax.errorbar(
                    sub.St,
                    sub.measured,
                    yerr=0.02 if src == "digitised" else None,
                    fmt=mk,
                    ms=6,
                    capsize=2,
                    label=f"experiment ({src})",
                )
        ax.set(xlabel="St", ylabel=label)
    # one legend for both panels, below them: inside either it covers the measured points
    fig.legend(*ax1.get_legend_handles_labels(), loc="lower center", bbox_to_anchor=(0.5, 0.04), ncol=3, fontsize=7,
               frameon=False)  # fmt: skip
    errs = error_summaries(val, study.problem)
    for ax, q, what in ((ax1, "CT", "(a) mean thrust coefficient"), (ax2, "eta", "(b) propulsive efficiency")):
        each = [f"{name} {e[q]:+.1%}" for name, e in errs.items()]
        ax.set_title(f"{what}\nerror: {', '.join(each[:2])},\n{', '.join(each[2:])}", fontsize=8)
    fig.text(0.5, 0.005, "error: mean of model/measured - 1 over the digitised points; no coefficient tuned",
             ha="center", fontsize=8)  # fmt: skip
    warn = "" if study.matches_experiment else "  [problem differs from the experiments' h0/c, alpha_max, phase, pivot]"
    fig.suptitle(_subtitle(study) + warn, fontsize=9)
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    return fig


def cycle(solution, references: dict):
    """alpha, h, theta and each limited acceleration over one cycle: the optimum against references.

    Parameters
    ----------
    solution : Solution
        The optimum (its dense-grid trajectory).
    references : dict
        Label -> :class:`foilopt.Metrics` (or a trajectory DataFrame): e.g. the beta baseline,
        square, cosine. A reference whose acceleration is unbounded (a profile with jumps) is
        drawn with its impulses marked, not as a smooth curve inside the limit.
    """
    from foilopt.model.channels import free_channels

    _has_cycle(solution, "cycle")
    p = solution.problem
    period = reference_of(p).period
    chord = p.foil.chord
    channels = free_channels(p.motion.kinematics)
    panels = [
        ("alpha", "alpha (deg)", np.degrees),
        ("h", "h / c", lambda v: v / chord),
        ("theta", "theta (deg)", np.degrees),
        *((ch.accel, f"{ch.name} accel ({ch.accel_unit.replace('^2', '$^2$')})", lambda v: v) for ch in channels),
    ]
    fig = Figure(figsize=(8, 2.2 * len(panels) + 0.8))
    axes = fig.subplots(len(panels), 1, sharex=True)
    # one style per reference (the solve's baseline, square, cosine and a panel-corrected cycle): a
    # corrected cycle drawn like the baseline was read as the baseline
    styles = [("tab:gray", "--"), ("black", ":"), ("tab:orange", "-."), ("tab:green", "-")]
    status = "" if solution.success else f" [{solution.status}]"
    what = "optimum" if solution.has_numbers else "last iterate"  # a failed solve's cycle is no optimum
    by_panel = f", panel method {solution.ct_panel:.4f}" if solution.ct_panel == solution.ct_panel else ""
    curves = [(f"{what}{status} (CT = {solution.ct:.4f} by the {solution.forces} model{by_panel})",
               solution.trajectory, None, ("tab:red", "-"))]  # fmt: skip
    for i, (label, ref) in enumerate(references.items()):
        tr = getattr(ref, "trajectory", ref)
        unbounded = dict(getattr(ref, "unbounded", {}) or {})
        curves.append((label, tr, unbounded, styles[i % len(styles)]))
    for ax, (col, ylabel, fn) in zip(axes, panels, strict=True):
        for label, tr, unbounded, (color, ls) in curves:
            ax.plot(tr.t / period, fn(tr[col].to_numpy()), color=color, ls=ls, lw=1.6 if "optimum" in label else 1.1,
                    label=label)  # fmt: skip
            for tau in (unbounded or {}).get(col, ()):  # an impulse: infinite, not the sampled curve's value
                ax.axvline(tau, color=color, ls=ls, lw=1.0)
                ax.annotate("inf", (tau, 0.95), xycoords=("data", "axes fraction"), color=color, fontsize=7,
                            ha="center", va="top")  # fmt: skip
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax, ch in zip(axes[3:], channels, strict=True):
        lim = solution.limits.accel(ch)
        if np.isfinite(lim):
            for sign in (1, -1):
                ax.axhline(sign * lim, color="tab:red", lw=0.8, alpha=0.6)
            ax.set_ylim(-1.8 * lim, 1.8 * lim)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=1, fontsize=8, bbox_to_anchor=(0.5, 0.95))
    axes[-1].set_xlabel("t / T")
    fig.suptitle(
        f"{p.name}: {p.motion.kinematics}, St = {p.motion.strouhal:g} (achieved {solution.achieved_strouhal:.3g})\n"
        + (f"gain over the beta baseline {solution.gain:+.1%} by the {solution.forces} model"
           if solution.gain == solution.gain else "no relative gain over the beta baseline (a baseline in drag)")
        + (f", {solution.gain_panel:+.1%} by the panel method" if solution.gain_panel == solution.gain_panel else "")
        + status,
        fontsize=9, y=0.995,
    )  # fmt: skip
    fig.tight_layout(rect=(0, 0, 1, 0.955 - 0.0165 * len(curves)))
    return fig


#: The load limits drawn on each panel of :func:`forces` (name, the signs it bounds, line style:
#: the power panel's two drives told apart as their curves are, thick and thin).
LIMIT_LINES: dict[str, tuple[tuple[str, tuple[int, ...], float], ...]] = {
    "heave_force": (("heave_force", (1, -1), 1.2),),
    "pitch_torque": (("pitch_torque", (1, -1), 1.2),),
    "heave_power": (("heave_power", (1,), 1.2), ("pitch_power", (1,), 0.7)),
}


def forces(solution, baseline=None, baseline_label: str = "baseline"):
    """The loads over one cycle: thrust, lateral force and moment of the fluid (whole span), the
    actuators' force and torque, and their power, for the optimum and its baseline.

    Parameters
    ----------
    solution : Solution
        The optimum (its dense-grid trajectory).
    baseline : Metrics or DataFrame, optional
        The baseline's evaluation (or trajectory), drawn dashed.
    baseline_label : str
        Its name in the legend.
    """
    _has_cycle(solution, "forces")
    from foilopt.model.actuators import Drive

    p = solution.problem
    period, span = reference_of(p).period, p.foil.span
    drive = Drive.of(p)
    panels = [
        ("thrust", "thrust (N)", span),
        ("lateral", "lateral force (N)", span),
        ("moment", "moment (N m)", span),
        ("heave_force", "heave actuator\nforce (N)", 1.0),
        ("pitch_torque", "pitch actuator\ntorque (N m)", 1.0),
        ("heave_power", "actuator power (W)", 1.0),
    ]
    fig = Figure(figsize=(8, 10))
    axes = fig.subplots(len(panels), 1, sharex=True)
    status = "" if solution.success else f" [{solution.status}]"
    curves = [(f"optimum{status}", solution.trajectory, "tab:red", "-")]
    if baseline is not None:
        curves.append((baseline_label, getattr(baseline, "trajectory", baseline), "black", "--"))
    for ax, (col, ylabel, factor) in zip(axes, panels, strict=True):
        for label, tr, color, ls in curves:
            x = tr.t / period
            if col == "heave_power":  # both drives on one panel: heave solid/dashed, pitch thin
                ax.plot(x, tr.heave_power, color=color, ls=ls, lw=1.4, label=f"{label}: heave")
                ax.plot(x, tr.pitch_power, color=color, ls=ls, lw=0.8, alpha=0.6, label=f"{label}: pitch")
            else:
                ax.plot(x, tr[col] * factor, color=color, ls=ls, lw=1.4, label=label)
        ax.axhline(0.0, color="0.6", lw=0.6)
        # the drives' limits where set: force and torque both ways, the delivered powers upwards
        drawn = []
        for name, signs, lw in LIMIT_LINES.get(col, ()):
            value = getattr(solution.limits, name)
            if not np.isfinite(value):
                continue
            for sign in signs:  # not the curves' colours: a limit is not a motion
                line = ax.axhline(sign * value, color="tab:purple", ls=(0, (1, 1.5)), lw=lw, label=f"[limits] {name}")
            drawn.append(line)  # one legend entry per limit
        if drawn and ax is not axes[-1]:  # the last panel's legend has every line
            ax.legend(handles=drawn, fontsize=7, loc="upper right")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].legend(fontsize=7, ncol=2)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=2, fontsize=8, bbox_to_anchor=(0.5, 0.96))
    axes[-1].set_xlabel("t / T")
    a = solution.actuators
    fig.suptitle(
        f"{p.name}: loads over one cycle, span {span:g} m, heaving mass {drive.mass:g} kg"
        + (f", static moment {drive.static_moment:g} kg m" if drive.static_moment else "")
        + (f", heave weight {drive.heave_weight:g} N" if drive.heave_weight else "")
        + (f", weight moment {drive.weight_moment:g} N m" if drive.weight_moment else "")
        + f", pitch inertia {drive.inertia:g} kg m$^2$\noptimum: mean thrust {a.get('mean_thrust', np.nan):.3g} N, peak force "
        f"{a.get('peak_heave_force', np.nan):.3g} N, peak torque {a.get('peak_pitch_torque', np.nan):.3g} N m, "
        f"mean power {a.get('mean_power', np.nan):.3g} W",
        fontsize=8.5, y=0.998,
    )  # fmt: skip
    fig.tight_layout(rect=(0, 0, 1, 0.93), h_pad=0.4)
    return fig


def motions(problem, curves: dict):
    """Several motions over one cycle on shared axes: h/c, theta, alpha, thrust and the heave
    actuator's force (e.g. a measured motion against the optimum).

    Parameters
    ----------
    problem : Problem
        The case (its period and chord).
    curves : dict
        Label -> trajectory DataFrame (columns of :func:`foilopt.evaluate`'s trajectories).
    """
    period, chord, span = reference_of(problem).period, problem.foil.chord, problem.foil.span
    panels = [("h", "h / c", lambda v: v / chord), ("theta", "theta (deg)", np.degrees),
              ("alpha", "alpha (deg)", np.degrees), ("thrust", "thrust (N)", lambda v: v * span),
              ("heave_force", "heave actuator\nforce (N)", lambda v: v)]  # fmt: skip
    fig = Figure(figsize=(8, 9))
    axes = fig.subplots(len(panels), 1, sharex=True)
    styles = [("tab:red", "-"), ("black", "--"), ("tab:blue", "-."), ("tab:green", ":")]
    for ax, (col, ylabel, fn) in zip(axes, panels, strict=True):
        for i, (label, tr) in enumerate(curves.items()):
            color, ls = styles[i % len(styles)]
            ax.plot(tr.t / period, fn(tr[col].to_numpy()), color=color, ls=ls, lw=1.3, label=label)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t / T")
    fig.suptitle(f"{problem.name}: motions over one cycle (T = {period:.4g} s)", fontsize=9)
    fig.tight_layout()
    return fig


#: How each status is drawn: optimal filled, anything else hollow (and said so in the legend).
STATUS_MARKERS = {"optimal": "o", "unverified": "v", "unconfirmed": "P", "unconverged": "s", "acceptable": "D",
                  "infeasible": "x", "failed": "X"}  # fmt: skip
#: The gain axis of a front: gains over a baseline that barely makes thrust run to thousands of
#: percent, and would flatten everything else.
GAIN_AXIS = (-40.0, 60.0)


def _by_status(ax, x, y, status, color, label_prefix: str) -> None:
    """Points of a table, one marker per status: filled where optimal, hollow otherwise."""
    for st, marker in STATUS_MARKERS.items():
        sel = (status == st).to_numpy() & np.isfinite(y)
        if not sel.any():
            continue
        filled = st == "optimal"
        ax.plot(x[sel], y[sel], ls="none", marker=marker, ms=4.5 if filled else 6,
                mfc=color if filled else "none", mec=color, label=f"{label_prefix}: {st} ({int(sel.sum())})")  # fmt: skip


def pareto_front(front, curve, named, problem, channel: str | None = None, reference_peak: float | None = None):
    """The front of CT against its limit, over the beta family and the named profiles (square as
    its asymptote); below it, the gain over the beta baseline. Optimal points are filled; every
    other status is hollow and counted in the legend. Panel re-scores whose effective angle goes
    beyond the measured motions' (:mod:`foilopt.model.measured`) are ringed.

    Parameters
    ----------
    front : DataFrame
        :func:`foilopt.pareto`'s table.
    curve, named : DataFrame
        :func:`foilopt.studies.pareto.family_curve`'s tables.
    problem : Problem
        The case (for the title).
    channel : str, optional
        The swept limit (:data:`foilopt.studies.swept.SWEPT`); default the front's own
        (``front.attrs["limit"]``, which :func:`foilopt.pareto` sets). A different one is refused:
        the axes would be labelled with another quantity.
    reference_peak : float, optional
        The harmonic motion's peak of that quantity (for the relative axis; SI); default the
        front's ``attrs["reference_peak"]``.
    """
    from foilopt.studies.swept import axis_label

    traced = front.attrs.get("limit")
    if channel is None or reference_peak is None:
        if traced is None:
            raise ValueError("the front carries no attrs['limit']: give channel and reference_peak")
        channel = channel or traced
        reference_peak = front.attrs["reference_peak"] if reference_peak is None else reference_peak
    if traced is not None and channel != traced:
        raise ValueError(f"channel = {channel!r}: the front was traced against {traced!r}")

    what, si_unit = axis_label(channel)
    unit = si_unit.replace("^2", "$^2$")
    limit, ct, status = front.limit.to_numpy(), front.ct.to_numpy(), front.status
    fig = Figure(figsize=(8, 8))
    (ax, ax2) = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    ax.plot(limit, ct, "-", color="tab:red", lw=1.2)
    _by_status(ax, limit, ct, status, "tab:red", "optimum (collocation NLP)")
    fin = curve[np.isfinite(curve.peak)]
    ax.plot(fin.peak, fin.ct, "-", color="tab:gray", lw=1.4, label="modified(beta), beta in (0, 1]")
    for r in named.itertuples():
        style = PROFILE_STYLE[r.profile]
        if np.isfinite(r.peak):
            ax.plot(r.peak, r.ct, ls="none", ms=8, label=f"{r.profile} (CT = {r.ct:.3f})", **style)
        else:
            ax.axhline(
                r.ct, color=style["color"], ls=":", lw=1.2, label=f"{r.profile}: CT = {r.ct:.3f} at an infinite peak"
            )
    if "ct_panel" in front and front.ct_panel.notna().any():  # the same cycles, re-scored by the panel method
        sel = front.ct_panel.notna().to_numpy()
        ax.plot(limit[sel], front.ct_panel[sel], "^--", color="tab:blue", ms=5, lw=1.0,
                label="optimum re-scored by the panel method")  # fmt: skip
        ax.plot(limit[sel], front.baseline_ct_panel[sel], "v:", color="tab:cyan", ms=5, lw=1.0,
                label="its baseline, panel method")  # fmt: skip
        if "max_alpha_eff_deg" in front:  # where the panel method, inviscid, is the only check of the flow
            from foilopt.model.measured import beyond_measured_rows, largest_measured_alpha_eff_deg

            far = sel & beyond_measured_rows(front.max_alpha_eff_deg)
            if far.any():  # every status: the angle is the cycle's, whatever the verdict
                ax.plot(limit[far], front.ct_panel[far], "o", mfc="none", mec="k", ms=10, mew=0.8,
                        label=f"panel score at an effective angle beyond the measured motions' "
                              f"{largest_measured_alpha_eff_deg():.1f} deg ({int(far.sum())})")  # fmt: skip
    none = ~np.isfinite(ct)
    if none.any():  # infeasible or failed: no cycle, marked on the axis
        ax.plot(limit[none], np.full(none.sum(), ax.get_ylim()[0]), "kx", ms=8, label=f"no cycle ({int(none.sum())})")
    smallest = front.smallest_limit.iloc[0] if "smallest_limit" in front else np.nan
    near = np.isfinite(smallest) and smallest >= 0.5 * front.limit.min()  # else it only stretches the axis
    for a in (ax, ax2):
        if near:
            a.axvline(smallest, color="tab:purple", lw=0.9, ls="--")
        a.grid(alpha=0.3)
    if near:
        ax.text(smallest, 0.5 * sum(ax.get_ylim()), " smallest feasible limit", color="tab:purple", fontsize=8,
                rotation=90, va="center")  # fmt: skip
    ax.set_ylabel(f"mean thrust coefficient CT ({problem.model.forces} model unless marked)")
    ax.legend(fontsize=7, loc="lower right")
    top = ax.secondary_xaxis("top", functions=(lambda x: x / reference_peak, lambda r: r * reference_peak))
    top.set_xlabel(f"limit / harmonic peak ({reference_peak:.3g} {unit})")
    gain = 100 * front.gain.to_numpy()
    ax2.plot(limit, gain, "-", color="tab:red", lw=1.0)
    _by_status(ax2, limit, gain, status, "tab:red", f"gain, {problem.model.forces} model")
    gains = {f"{problem.model.forces} model": gain}
    if "gain_panel" in front and front.gain_panel.notna().any():
        sel = front.gain_panel.notna().to_numpy()
        ax2.plot(limit[sel], 100 * front.gain_panel[sel], "^--", color="tab:blue", ms=5, lw=1.0,
                 label="gain, panel method")  # fmt: skip
        gains["panel method"] = 100 * front.gain_panel.to_numpy()
    ax2.axhline(0.0, color="k", lw=0.7)
    every = np.concatenate(list(gains.values()))
    every = every[np.isfinite(every)]
    if every.size:
        lo, hi = max(GAIN_AXIS[0], every.min() - 5), min(GAIN_AXIS[1], every.max() + 5)
        ax2.set_ylim(lo, hi)
        parts = []  # a tight limit cripples the baseline more than the optimum: its gain runs away
        for by, values in gains.items():
            out = values[np.isfinite(values) & ((values > hi) | (values < lo))]
            if out.size:
                span = f"{out.min():+.0f}%" if out.size == 1 else f"{out.min():+.0f}% to {out.max():+.0f}%"
                parts.append(f"{out.size} by the {by} ({span})")
        if parts:
            ax2.text(0.99, 0.97, f"gains beyond the axis: {', '.join(parts)}", transform=ax2.transAxes, ha="right",
                     va="top", fontsize=7)  # fmt: skip
    ax2.legend(fontsize=7, loc="lower right")
    if "baseline_scale" in front and (front.baseline_scale < 1).any():
        ax2.set_title("at tight limits the baseline is modified(beta) at a reduced amplitude (baseline_scale < 1)",
                      fontsize=7, loc="left")  # fmt: skip
    ax2.set_ylabel("gain over beta baseline (%)")
    ax2.set_xlabel(f"{what} limit ({unit})")
    if front.limit.max() > 30 * front.limit.min():
        ax2.set_xscale("log")  # a front down to ~0 (free mode: pure pitching needs no heave)
        ax2.set_xlim(0.7 * front.limit.min(), 1.4 * front.limit.max())
    else:
        ax2.set_xlim(0, 1.08 * front.limit.max())
    note = f"; smallest feasible limit {smallest:.3g} {unit}" if np.isfinite(smallest) else ""
    fig.suptitle(f"{problem.name}: {problem.motion.kinematics}, St = {problem.motion.strouhal:g}, "
                 f"h0/c = {problem.motion.heave_amplitude:g}{note}", fontsize=9)  # fmt: skip
    fig.tight_layout()
    return fig


def _why_no_gain(sub, column: str) -> np.ndarray:
    """For each row of a sweep table whose ``column`` gain is NaN, why (the rest: '')."""
    reasons = np.full(len(sub), "", dtype=object)
    missing = sub[column].isna().to_numpy()

    def mark(mask, why: str) -> None:
        sel = missing & np.asarray(mask, dtype=bool) & (reasons == "")
        reasons[sel] = why

    if column == "gain_panel":
        mark(sub["ct_panel"].isna() if "ct_panel" in sub else True, "not re-scored by the panel method")
        if "baseline_ct_panel" in sub:
            mark(sub.baseline_ct_panel.isna(), "baseline not re-scored")
            mark(sub.baseline_ct_panel <= 0, "baseline in drag by the panel method")
    else:
        if "baseline_profile" in sub:
            mark(sub.baseline_profile.isna() | (sub.baseline_profile.astype(str) == ""), "no admissible baseline")
        if "baseline_ct" in sub:
            mark(sub.baseline_ct <= 0, "baseline in drag")
    mark(True, "no gain")
    return reasons


def _neutral_legend(ax, keep: tuple[str, ...] = ()):
    """The axes' legend with grey and black markers (a marker's colour in the legend would read as
    a gain), but for the entries whose label starts with one of ``keep`` (a colour that means
    something else)."""
    legend = ax.legend(fontsize=7, loc="best")
    for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=True):
        if text.get_text().startswith(keep) or not hasattr(handle, "get_facecolors"):
            continue
        if len(handle.get_facecolors()) and handle.get_facecolors()[0][3] > 0:
            handle.set_facecolor("0.5")
        handle.set_edgecolor("k")
    return legend


def _gain_map(fig, ax, sub, x, y, column: str, label: str) -> None:
    """One map of a gain column over two sweep axes: every grid point, coloured by its gain (the
    face where optimal, the edge where not), its marker by its status. Gains beyond the colour
    range (a baseline that barely makes thrust, or one a tight limit cripples) are written beside
    their point, and a point with a cycle but no gain is drawn grey with the reason (a baseline in
    drag, none admissible, no panel score), so that neither passes for a gain at the range's end.
    The legend is left to the caller (:func:`_neutral_legend`), which may add to the map first."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    gain = 100 * sub[column].to_numpy(dtype=float)
    finite = np.isfinite(gain)
    lo, hi = np.clip([np.nanmin(gain), np.nanmax(gain)], *GAIN_AXIS) if finite.any() else (0.0, 1.0)
    if hi <= lo:  # one gain, or all beyond one end of the axis
        lo, hi = lo - 1.0, hi + 1.0
    norm, cmap = Normalize(lo, hi), colormaps["viridis"]
    grid = sub.pivot_table(index=y, columns=x, values=column, aggfunc="first", dropna=False) * 100
    if grid.shape[0] >= 2 and grid.shape[1] >= 2 and np.isfinite(grid.values).all():
        levels = np.linspace(lo, hi, 12)
        cf = ax.contourf(grid.columns, grid.index, np.clip(grid.values, lo, hi), levels=levels, cmap=cmap,
                         alpha=0.6)  # fmt: skip
        cs = ax.contour(grid.columns, grid.index, np.clip(grid.values, lo, hi), levels=cf.levels, colors="k",
                        linewidths=0.4)  # fmt: skip
        ax.clabel(cs, fontsize=7, fmt="%.0f")
    has_cycle = ~sub.status.isin(["infeasible", "failed"]).to_numpy()
    for st, marker in STATUS_MARKERS.items():
        sel = (sub.status == st).to_numpy() & finite
        if not sel.any():
            continue
        colors = cmap(norm(np.clip(gain[sel], lo, hi)))
        filled = st == "optimal"
        ax.scatter(sub[x][sel], sub[y][sel], marker=marker, s=30 if filled else 55,
                   facecolors=colors if filled else "none", edgecolors="k" if filled else colors,
                   linewidths=0.6 if filled else 2.0, label=f"{st} ({int(sel.sum())})", zorder=3)  # fmt: skip
    none = ~has_cycle
    if none.any():
        ax.plot(sub[x][none], sub[y][none], ls="none", marker="x", color="tab:red", ms=7,
                label=f"no cycle: {', '.join(sorted(set(sub.status[none])))} ({int(none.sum())})")  # fmt: skip
    reasons = _why_no_gain(sub, column)
    for why in sorted(set(reasons[has_cycle & ~finite])):
        sel = has_cycle & ~finite & (reasons == why)
        ax.plot(sub[x][sel], sub[y][sel], ls="none", marker="o", ms=7, mfc="0.8", mec="0.4",
                label=f"no gain: {why} ({int(sel.sum())})", zorder=3)  # fmt: skip
    beyond = finite & ((gain > hi) | (gain < lo))
    for xi, yi, g in zip(sub[x][beyond], sub[y][beyond], gain[beyond], strict=True):
        ax.annotate(f"{g:+.0f}%", (xi, yi), textcoords="offset points", xytext=(0, 7), ha="center", fontsize=7,
                    color="tab:red")  # fmt: skip
    fig.colorbar(ScalarMappable(norm, cmap), ax=ax, label=f"{label} (%)")
    title = label
    if beyond.any():
        title += f"\n{int(beyond.sum())} beyond the colour range: their gains written beside them"
    for values, set_lim in ((sub[x], ax.set_xlim), (sub[y], ax.set_ylim)):  # a point on the grid's edge drawn whole
        a, b = float(values.min()), float(values.max())
        pad = 0.06 * (b - a) if b > a else 0.06 * max(abs(a), 1.0)
        set_lim(a - pad, b + pad)
    ax.set(xlabel=x, ylabel=y)
    ax.set_title(title, fontsize=10 if not beyond.any() else 9)


def sweep_line(table, axis: str, problem):
    """Gain over the baseline against the one sweep axis that varies (a grid with one axis has no
    map), by the NLP's model and, where re-scored, by the panel method; one marker per status,
    hollow when not optimal (a point without a cycle has no gain and is counted in the title)."""
    sub = table.sort_values(axis)
    fig = Figure(figsize=(7.5, 4.5))
    ax = fig.subplots()
    x = sub[axis].to_numpy()
    columns = [("gain", f"{problem.model.forces} model", "tab:blue")]
    if "gain_panel" in sub and sub.gain_panel.notna().any():
        columns.append(("gain_panel", "panel method", "tab:orange"))
    for column, label, color in columns:
        y = 100 * sub[column].to_numpy(dtype=float)
        finite = np.isfinite(y)  # a point not re-scored (or without a cycle) breaks no line
        ax.plot(x[finite], y[finite], color=color, lw=0.8, alpha=0.6)
        _by_status(ax, x, y, sub.status, color, label)
    ax.axhline(0.0, color="0.6", lw=0.6)
    none = int(sub.status.isin(["infeasible", "failed"]).sum())
    title = f"{problem.name}: gain over the baseline" + (f" ({none} points without a cycle)" if none else "")
    ax.set(xlabel=axis, ylabel="gain (%)", title=title)
    ax.legend(fontsize=7, loc="best")
    return fig


def sweep_map(table, axes, problem):
    """Gain over the baseline over two sweep axes (other axes at their first value), by the NLP's
    model and, where re-scored, by the panel method: every grid point drawn, coloured by its gain,
    its marker by its status (hollow when not optimal, a cross where no cycle exists), a red ring
    on the panel map where the cycle's effective angle is beyond the measured motions'. ``axes``
    None: ``[sweep] map_axes``, else the first two that vary (:func:`foilopt.studies.sweep.map_axes`)."""
    if axes is None:
        from foilopt.studies.sweep import map_axes

        axes = map_axes(problem, table)
        if axes is None:
            raise ValueError("the sweep varies fewer than two of its axes: no map to draw")
    x, y = axes
    if table.empty:
        raise ValueError("the sweep table has no rows: no map to draw")
    sub = table.copy()
    fixed = []
    for col in ("strouhal", "heave_amplitude", "alpha_max_deg", "heave_accel_ratio", "pitch_accel_ratio"):
        if col in sub and col not in axes and sub[col].nunique() > 1:
            first = sorted(sub[col].unique())[0]
            sub = sub[sub[col] == first]
            fixed.append(f"{col} = {first:g}")
    panel = "gain_panel" in sub and sub.gain_panel.notna().any()
    fig = Figure(figsize=(14 if panel else 7.5, 5.2))
    axs = fig.subplots(1, 2 if panel else 1)
    axs = list(axs) if panel else [axs]
    _gain_map(fig, axs[0], sub, x, y, "gain", f"gain, {problem.model.forces} model")
    if panel:
        _gain_map(fig, axs[1], sub, x, y, "gain_panel", "gain, panel method")
        if "max_alpha_eff_deg" in sub:  # where the panel method, inviscid, is the only check of the flow
            from foilopt.model.measured import beyond_measured_rows, largest_measured_alpha_eff_deg

            far = beyond_measured_rows(sub.max_alpha_eff_deg) & sub.ct_panel.notna().to_numpy()
            if far.any():
                axs[1].scatter(sub[x][far], sub[y][far], s=140, facecolors="none", edgecolors="tab:red", linewidths=0.9,
                               label=f"effective angle beyond the measured motions' "
                                     f"{largest_measured_alpha_eff_deg():.1f} deg ({int(far.sum())})")  # fmt: skip
    for ax in axs:
        _neutral_legend(ax, keep=("effective angle beyond",))  # the ring's red is its meaning
    title = f"{problem.name}: gain of the optimum over the best admissible beta profile"
    fig.suptitle(title + (f" ({', '.join(fixed)})" if fixed else ""), fontsize=9)
    fig.tight_layout()
    return fig


MODEL_COLORS = {"quasi-steady": "tab:red", "unsteady": "tab:green", "panel": "tab:blue"}


def crosscheck(table, problem):
    """CT of each motion by each force model (bars), and the optimum's gain over its baseline by
    each model: where the models disagree on the sign, the optimum is the model's, not the flow's.

    Parameters
    ----------
    table : DataFrame
        :func:`foilopt.studies.crosscheck.crosscheck`'s table.
    problem : Problem
        The case (for the title).
    """
    motions = list(dict.fromkeys(table.motion))
    models = list(dict.fromkeys(table.model))
    has_gain = table.gain.notna().any()
    fig = Figure(figsize=(9, 4.5 if not has_gain else 7))
    axes = fig.subplots(2 if has_gain else 1, 1, gridspec_kw={"height_ratios": [2, 1]} if has_gain else None)
    ax = axes[0] if has_gain else axes
    width = 0.8 / len(models)
    x = np.arange(len(motions))
    for j, model in enumerate(models):
        sub = table[table.model == model].set_index("motion").reindex(motions)
        ax.bar(x + (j - (len(models) - 1) / 2) * width, sub.ct, width, color=MODEL_COLORS.get(model), label=model)
    within = table.groupby("motion", sort=False).within_limits.all() if "within_limits" in table else {}
    labels = [m if within.get(m, True) else f"{m}\n(breaks the limits)" for m in motions]
    ax.set_xticks(x, labels, rotation=15, ha="right", fontsize=8)
    ax.set_ylabel("mean thrust coefficient CT")
    ax.axhline(0.0, color="k", lw=0.7)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    if has_gain:
        opt = table[table.kind == "optimum"]
        axes[1].bar(np.arange(len(opt)), 100 * opt.gain, color=[MODEL_COLORS.get(m) for m in opt.model])
        axes[1].set_xticks(np.arange(len(opt)), list(opt.model), fontsize=8)
        axes[1].axhline(0.0, color="k", lw=0.7)
        axes[1].set_ylabel("gain of the optimum\nover its baseline (%)")
        axes[1].grid(alpha=0.3, axis="y")
    fig.suptitle(f"{problem.name}: {problem.motion.kinematics}, St = {problem.motion.strouhal:g}; the same cycles "
                 "scored by three force models (same friction term)", fontsize=9)  # fmt: skip
    fig.tight_layout()
    return fig


def tracking(result, problem):
    """CT of the optimum and of its baseline under each tracking error (bars), and the optimum's
    gain over the baseline there: where a bar of the gain crosses zero, a rig's error takes the
    optimum's advantage away.

    Parameters
    ----------
    result : Tracking
        :func:`foilopt.studies.tracking.tracking`'s result.
    problem : Problem
        The case (for the title).
    """
    table = result.table
    fig = Figure(figsize=(9, 7))
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    x = np.arange(len(table))
    top.bar(x - 0.2, table.ct_optimum, 0.4, color="C0", label="optimum")
    top.bar(x + 0.2, table.ct_baseline, 0.4, color="0.5", label="baseline")
    top.set_ylabel(f"mean thrust coefficient CT\n({result.model})")
    top.set_ylim(top=1.2 * max(float(table.ct_optimum.max()), float(table.ct_baseline.max()), 0.0) or None)
    top.axhline(0.0, color="k", lw=0.7)
    top.legend(fontsize=8)
    top.grid(alpha=0.3, axis="y")
    margin = table.ct_optimum - table.ct_baseline
    bottom.bar(x, 100 * table.gain, color=np.where(margin > 0, "C2", "C3"))
    bottom.axhline(0.0, color="k", lw=0.7)
    bottom.set_ylabel("gain of the optimum\nover its baseline (%)")
    bottom.grid(alpha=0.3, axis="y")
    bottom.set_xticks(x, list(table.case), rotation=30, ha="right", fontsize=7)
    through = f",\nthrough {result.drive}" if getattr(result, "drive", "") else ""
    fig.suptitle(f"{problem.name}: the optimum and its baseline under the same tracking errors of a rig{through} "
                 f"({'all beaten' if result.success else 'not all beaten'})", fontsize=9)  # fmt: skip
    fig.tight_layout()
    return fig


def _has_cycle(solution, call: str) -> None:
    """A plot of a cycle needs one: an infeasible solution (whatever Ipopt's last iterate was), or
    one whose solver gave up without an iterate, has none to draw (a failed one with a cycle is
    drawn as its last iterate, its status in the legend)."""
    if getattr(solution, "trajectory", None) is None or solution.status == "infeasible":
        raise ValueError(
            f"plots.{call}: the solution is {solution.status} and has no cycle to draw ({solution.message})"
        )
