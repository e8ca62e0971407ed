"""Figure of ``lostmetric compare``: each method's Table 2 rank under each run."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib import colormaps

from lostmetric.benchmark.compare import Ranking
from lostmetric.report.figures import new_figure


def plot_rankings(rankings: Sequence[Ranking]):
    """A bump chart: one line per method through its rank (1 = best) in each run."""
    common = sorted(set.intersection(*(set(r.rmse) for r in rankings))) if rankings else []
    ranks = [r.rank(common) for r in rankings]
    fig = new_figure(figsize=(2.2 + 1.8 * len(rankings), 0.6 + 0.28 * max(1, len(common))))
    ax = fig.subplots()
    xs = list(range(len(rankings)))
    cmap = colormaps["tab20"]
    for i, label in enumerate(sorted(common, key=lambda k: ranks[0][k])):
        ys = [rk[label] for rk in ranks]
        ax.plot(xs, ys, marker="o", ms=4, lw=1.4, color=cmap(i % 20))
        ax.annotate(
            label,
            (xs[0], ys[0]),
            xytext=(-6, 0),
            textcoords="offset points",
            ha="right",
            va="center",
            fontsize=7,
        )
        ax.annotate(
            label,
            (xs[-1], ys[-1]),
            xytext=(6, 0),
            textcoords="offset points",
            ha="left",
            va="center",
            fontsize=7,
        )
    ax.set_xticks(xs, [r.name for r in rankings], fontsize=8)
    ax.set_ylim(len(common) + 0.5, 0.5)
    ax.set_ylabel("Table 2 rank (1 = lowest RMSE)")
    ax.set_xlim(-1.6, len(rankings) - 1 + 1.6)
    ax.set_title("Ranks of the methods under each run")
    fig.tight_layout()
    return fig
