"""Training figures: a DQN's training log and its greedy learning curve (PNG files,
drawn outside pyplot, in matplotlib's default style rather than the paper's)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis import style


def draw_greedy_curve(ax, rows, reference, label: str = "greedy", color=None) -> None:
    """Greedy SR per snapshot (95 % Wilson bars) and the reference levels on `ax`."""
    x = [int(r["rollout"]) for r in rows if r["sr"] != ""]
    sr = [100 * float(r["sr"]) for r in rows if r["sr"] != ""]
    lo = [100 * float(r["sr_lo"]) for r in rows if r["sr"] != ""]
    hi = [100 * float(r["sr_hi"]) for r in rows if r["sr"] != ""]
    err = [[s - a for s, a in zip(sr, lo, strict=True)], [b - s for s, b in zip(sr, hi, strict=True)]]
    line = ax.errorbar(x, sr, yerr=err, marker="o", ms=4, capsize=2, label=label, color=color)
    for r in reference:
        if int(r["dv"]) or int(r["best"]):
            name = "DV" if int(r["dv"]) else f"best fixed ({r['config']})"
            ax.axhline(100 * float(r["sr"]), ls="--" if int(r["dv"]) else ":", lw=1,
                       color=line[0].get_color() if color else ("0.3" if int(r["dv"]) else "0.55"),
                       label=name)  # fmt: skip
    ax.set_xlabel("training rollouts")
    ax.set_ylabel("greedy SR (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, loc="lower right")


def plot_greedy_curve(rows, reference, path: Path, title: str = "") -> Path:
    """Greedy SR per snapshot with 95 % Wilson bars, DV and best-fixed levels."""
    fig = style.new_figure(7, 3.6, layout=None)
    ax = fig.subplots()
    draw_greedy_curve(ax, rows, reference, label=title)
    ax.set_title(f"{title}: greedy policy on held-out training episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def plot_training_curves(rows: list[dict], path: Path, title: str = "", window: int = 50) -> Path:
    """Return, success rate over the last `window` rollouts (the log's sr_window),
    epsilon and loss per rollout, to a PNG."""
    def col(name):
        return np.array([float(r[name]) if r[name] != "" else np.nan for r in rows])

    x = col("rollout")
    ret = col("return")
    k = min(window, len(ret))
    smooth = np.convolve(ret, np.ones(k) / k, mode="valid")
    fig = style.new_figure(7, 9, layout=None)
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(x, ret, ".", ms=2, alpha=0.4, label="per rollout")
    axes[0].plot(x[k - 1 :], smooth, lw=1.5, label=f"mean of {k}")
    axes[0].set_ylabel("return")
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].plot(x, col("sr_window"))
    axes[1].set_ylabel(f"SR (last {window})")
    axes[1].set_ylim(-0.02, 1.02)
    axes[2].plot(x, col("epsilon"))
    axes[2].set_ylabel("epsilon")
    loss = col("loss")
    axes[3].plot(x, loss)
    axes[3].set_ylabel("loss")
    if np.nanmin(loss, initial=np.inf) > 0:
        axes[3].set_yscale("log")
    axes[3].set_xlabel("rollout")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path
