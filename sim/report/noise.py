"""The noise identification of Tables 2.2-2.3 (``osmc.published.ch2_noise``) as a summary
entry, a figure and a markdown section: printed against ours across the family of held
noises."""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from sim.report import style

__all__ = ["noise_identification", "plot_family", "section_markdown"]


def plot_family(fit, path: str | Path) -> Path:
    """Two panels over the hold time: the ratio E[I2_smc] / E[I2_opt] (it depends on the
    hold time only) against the printed ratio and its band, and the two expected means at
    the W fitted for each hold time, as z-scores against the printed means."""
    from osmc.published import ch2_noise

    T = np.array([r.hold_time for r in fit.rows]) * 1e3
    fig, (ax1, ax2) = style.figure(2, 1, sharex=True)
    (m_opt, se_opt), (m_smc, se_smc) = (
        ch2_noise.printed_mean_and_se(n) for n in ("optimal", "smc")
    )
    ratio = m_smc / m_opt
    band = ratio * math.hypot(se_opt / m_opt, se_smc / m_smc)
    ax1.plot(
        T,
        [r.ratio for r in fit.rows],
        color=style.series_color(0),
        marker="o",
        markersize=3,
        label="ours: E[I2] SMC / optimal",
    )
    ax1.axhline(ratio, **{**style.PRINTED, "label": "printed 0.1612 / 2.577"})
    ax1.axhspan(ratio - band, ratio + band, color="#999999", alpha=0.2, label="±1 standard error")
    style.label(ax1, y="I2 ratio (-)", title="the ratio fixes the hold time")
    style.legend(ax1, loc="upper right")
    for i, (name, key) in enumerate((("optimal control", "z_optimal"), ("SMC", "z_smc"))):
        ax2.plot(
            T,
            [getattr(r, key) for r in fit.rows],
            color=style.series_color(i + 1),
            marker="o",
            markersize=3,
            label=name,
        )
    ax2.axhspan(-1.0, 1.0, color="#999999", alpha=0.2, label="within 1 standard error")
    ax2.axvline(
        fit.best.hold_time * 1e3,
        color="#333333",
        linewidth=0.8,
        linestyle=":",
        label=f"best: {fit.best.hold_time * 1e3:g} ms",
    )
    ax2.set_xscale("log")
    ax2.set_ylim(-6.0, 6.0)
    style.label(
        ax2, x="hold time (ms)", y="z of the mean I2 (-)", title="each mean at the W fitted to both"
    )
    style.legend(ax2, loc="upper left")
    style.title(fig, "Tables 2.2-2.3: which held noise reproduces the printed I2 means")
    return style.save(fig, path)


def noise_identification(out: Path) -> dict[str, Any]:
    """The ``noise`` step of ``reproduce``: the fit, the family, the figure."""
    from osmc.published import ch2_noise

    fit = ch2_noise.identify()
    png = plot_family(fit, out / "noise" / "family.png")
    sim_fit = ch2_noise.simulable_fit()
    result = {
        "best": asdict(fit.best),
        "variance": fit.variance,
        "layer_fraction": fit.layer_fraction,
        "distributions": [asdict(d) for d in fit.distributions],
        "simulable": asdict(sim_fit),
        "models": {d: asdict(m) for d, m in ch2_noise.fitted_models().items()},
        "rows": [asdict(r) for r in fit.rows],
        "plot": png.relative_to(out).as_posix(),
    }
    return {**result, "table_markdown": section_markdown(result)}


def section_markdown(result: dict[str, Any]) -> str:
    b = result["best"]
    lines = [
        f"Best fit: held noise of **{b['hold_time'] * 1e3:g} ms**, intensity W = "
        f"{b['intensity']:.4g} (sample variance {result['variance']:.4g}): expected mean I2 "
        f"{b['mean_optimal']:.4g} (optimal control, printed 2.577, {b['z_optimal']:+.2f} "
        f"standard errors) and {b['mean_smc']:.4g} (SMC, printed 0.1612, {b['z_smc']:+.2f}). "
        f"The SMC's loop leaves its boundary layer with probability "
        f"{result['layer_fraction']:.1e} (linear: E[I2] is exact).",
        "",
        "| distribution | parameter | keeps abs(xi) < 15 | why |",
        "|---|---|---|---|",
    ]
    for d in result["distributions"]:
        lines.append(
            f"| {d['distribution']} | {d['parameter']} {d['value']:.4g} | "
            f"{'yes' if d['bound_holds'] else 'no'} | {d['why'].replace('|', chr(92) + '|')} |"
        )
    s = result["simulable"]
    lines += [
        "",
        f"The 1 ms simulation runs the nearest whole multiple of the control period, "
        f"{s['hold_time'] * 1e3:g} ms (W = {s['intensity']:.4g}; {s['z_optimal']:+.2f} and "
        f"{s['z_smc']:+.2f} standard errors), for each distribution that keeps the bound; "
        "their Table 2.2/2.3 rows stand beside ours in the chapter's tables (keys ending "
        "`fitted_<distribution>`).",
        "",
        "| hold time (ms) | W | I2 ratio | optimal mean | z | SMC mean | z |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['hold_time'] * 1e3:g} | {r['intensity']:.4g} | {r['ratio']:.4f} | "
            f"{r['mean_optimal']:.4g} | {r['z_optimal']:+.2f} | {r['mean_smc']:.4g} | "
            f"{r['z_smc']:+.2f} |"
        )
    return "\n".join(lines)
