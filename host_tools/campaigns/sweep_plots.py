"""The pictures of a sweep a person looks at first.

* one grid axis: each metric against the axis (the mean over seeds, the band from the
  lowest to the highest seed);
* two grid axes: a heat map per metric (mean over seeds), the first axis down, the second
  across, every cell labelled;
* more grid axes: each metric against each axis, averaged over the others;
* sampled axes: a scatter matrix of the sampled values, coloured by the first metric.

The metrics drawn are the scenario's headline ones that the runs gave.
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from gpcemu.campaigns.axes import SweepSpec

HEADLINE = (
    "settling_time_2pct_ms",
    "overshoot_pct",
    "itse",
    "rate_amplitude_dps",
    "jitter_rms_mil",
    "code_peak",
)


def _metrics(rows: list[dict]) -> list[str]:
    return [m for m in HEADLINE if any(r.get(m) is not None for r in rows)]


def _positions(values: list) -> tuple[np.ndarray, list[str] | None]:
    """Numeric axis values as they are; any other values as categories 0, 1, ..."""
    if all(isinstance(v, (int, float)) for v in values):
        return np.array(values, dtype=float), None
    return np.arange(len(values), dtype=float), [str(v) for v in values]


def _stats(rows: list[dict], metric: str, match: dict) -> tuple[float, float, float]:
    v = [
        r[metric]
        for r in rows
        if r.get(metric) is not None and all(r[k] == x for k, x in match.items())
    ]
    if not v:
        return np.nan, np.nan, np.nan
    return float(np.mean(v)), float(np.min(v)), float(np.max(v))


def _lines(rows, spec: SweepSpec, metrics: list[str], path: str) -> None:
    axes = spec.grid
    fig, ax = plt.subplots(
        len(metrics), len(axes), figsize=(4.2 * len(axes), 2.6 * len(metrics)), squeeze=False
    )
    for j, a in enumerate(axes):
        x, labels = _positions(list(a.values))
        for i, m in enumerate(metrics):
            s = np.array([_stats(rows, m, {a.key: v}) for v in a.values])
            ax[i, j].plot(x, s[:, 0], "o-")
            ax[i, j].fill_between(x, s[:, 1], s[:, 2], alpha=0.25)
            ax[i, j].set_ylabel(m)
            ax[i, j].grid(alpha=0.3)
            if labels:
                ax[i, j].set_xticks(x, labels)
        ax[-1, j].set_xlabel(a.key + (" (mean over the other axes)" if len(axes) > 1 else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _label(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _heatmaps(rows, spec: SweepSpec, metrics: list[str], path: str) -> None:
    a, b = spec.grid
    fig, ax = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 3.8), squeeze=False)
    for i, m in enumerate(metrics):
        z = np.array(
            [[_stats(rows, m, {a.key: u, b.key: v})[0] for v in b.values] for u in a.values]
        )
        im = ax[0, i].imshow(z, aspect="auto", origin="lower", cmap="viridis")
        ax[0, i].set_xticks(
            range(len(b.values)), [f"{v:g}" if isinstance(v, float) else str(v) for v in b.values]
        )
        ax[0, i].set_yticks(
            range(len(a.values)), [f"{v:g}" if isinstance(v, float) else str(v) for v in a.values]
        )
        ax[0, i].set_xlabel(b.key)
        ax[0, i].set_ylabel(a.key)
        ax[0, i].set_title(m)
        for (r, c), val in np.ndenumerate(z):
            if np.isfinite(val):
                ax[0, i].text(c, r, f"{val:.3g}", ha="center", va="center", fontsize=7, color="w")
        fig.colorbar(im, ax=ax[0, i], shrink=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _scatter_matrix(rows, spec: SweepSpec, metric: str, path: str) -> None:
    keys = [a.key for a in spec.sampled]
    d = len(keys)
    c = np.array([np.nan if r.get(metric) is None else r[metric] for r in rows], dtype=float)
    fig, ax = plt.subplots(d, d, figsize=(2.8 * d + 1, 2.6 * d), squeeze=False)
    for i, ki in enumerate(keys):
        for j, kj in enumerate(keys):
            xi = np.array([r[kj] for r in rows], dtype=float)
            yi = np.array([r[ki] for r in rows], dtype=float)
            if i == j:
                ax[i, j].scatter(xi, c, s=8)
                ax[i, j].set_ylabel(metric if j == 0 else "")
            else:
                sc = ax[i, j].scatter(xi, yi, c=c, s=8, cmap="viridis")
                if j == 0:
                    ax[i, j].set_ylabel(ki)
            if i == d - 1:
                ax[i, j].set_xlabel(kj)
    if d > 1:
        fig.colorbar(sc, ax=ax, shrink=0.6, label=metric)  # type: ignore[possibly-undefined]
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_sweep(rows: list[dict], spec: SweepSpec, out_dir: str) -> list[str]:
    """Write the sweep's plots into ``out_dir``; return their file names."""
    metrics = _metrics(rows)
    if not metrics:
        return []
    files = []
    if spec.grid and not spec.sampled:
        if len(spec.grid) == 2:
            files.append("heatmaps.png")
            _heatmaps(rows, spec, metrics, os.path.join(out_dir, files[-1]))
        files.append("metrics_vs_axes.png")
        _lines(rows, spec, metrics, os.path.join(out_dir, files[-1]))
    if spec.sampled:
        files.append("scatter_matrix.png")
        _scatter_matrix(rows, spec, metrics[0], os.path.join(out_dir, files[-1]))
    return files
