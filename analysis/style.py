"""Names, colours, markers and figure geometry shared by every table and figure.

Each tuner has one display name, colour, marker and line style, used in all
figures, so a method reads the same everywhere (the paper's "legend same as in
Figure 5"). Names not listed get a colour from a hash of the name: stable across
runs and processes, unlike Python's salted `hash`.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass

from navtuner_cli import params as P


@dataclass(frozen=True)
class TunerStyle:
    label: str  # display name in legends and tables
    color: str
    marker: str = "o"
    linestyle: str = "-"
    short: str = ""  # column header in compact tables (Table II)


TUNERS: dict[str, TunerStyle] = {
    "fixed": TunerStyle("DV (egoTEB)", "#222222", "s", "-", "DV"),
    "oracle": TunerStyle("BV oracle", "#8c510a", "D", "--", "BV"),
    "static": TunerStyle("Best static", "#b8860b", "P", "-.", "ST"),
    # The fixed settings a study derives itself: the best of a static search on the
    # training seeds, and the setting each 7D policy holds longest (its policy's colour,
    # dotted, square markers).
    "static_7d": TunerStyle("static 7D", "#d95f02", "P", "-.", "ST 7D"),
    "static_2d": TunerStyle("static 2D", "#66a61e", "X", "-.", "ST 2D"),
    "dqn_7d_mode": TunerStyle("7D mode", "#7b3294", "s", ":", "7D mode"),
    "dqn_7d_s1_mode": TunerStyle("7D mode (s1)", "#1f77b4", "s", ":", "7D mode s1"),
    "dqn_7d_s2_mode": TunerStyle("7D mode (s2)", "#17becf", "s", ":", "7D mode s2"),
    "classifier_linear": TunerStyle("Classifier L", "#9ecae1", "v", "-", "Cls L"),
    "classifier_mlp": TunerStyle("Classifier NN", "#4292c6", "v", "-", "Cls NN"),
    "classifier_cnn": TunerStyle("Classifier CNN", "#08519c", "v", "-", "Cls CNN"),
    "regressor_linear": TunerStyle("Regressor L", "#a1d99b", "^", "-", "Reg L"),
    "regressor_mlp": TunerStyle("Regressor NN", "#41ab5d", "^", "-", "Reg NN"),
    "regressor_cnn": TunerStyle("Regressor CNN", "#006d2c", "^", "-", "Reg CNN"),
    "dqn_2d_scratch": TunerStyle("2D-DQN scratch", "#d62728", "o", "-", "DQN Sc"),
    "dqn_2d_warm": TunerStyle("2D-DQN warm start", "#ff7f0e", "o", "-", "DQN WS"),
    "dqn_2d_long": TunerStyle("2D-DQN, 7D budget", "#a50f15", "o", "--", "DQN 2D-L"),
    "dqn_2d_long_s1": TunerStyle("2D-DQN, 7D budget (s1)", "#e7298a", "s", "--", "DQN 2D-L s1"),
    "dqn_2d_long_s2": TunerStyle("2D-DQN, 7D budget (s2)", "#8c564b", "^", "--", "DQN 2D-L s2"),
    "dqn_7d": TunerStyle("7D-DQN", "#7b3294", "*", "-", "7D-DQN"),
    "dqn_7d_s1": TunerStyle("7D-DQN (s1)", "#1f77b4", "*", "-", "7D-DQN s1"),
    "dqn_7d_s2": TunerStyle("7D-DQN (s2)", "#17becf", "*", "-", "7D-DQN s2"),
}

# The reference line every family panel carries (DV), drawn in grey so the family's
# own colours stand out.
REFERENCE_COLOR = "#9a9a9a"

# Tuner families: one column each in the small-multiple figures (Figs. 5-7).
FAMILIES = ("fixed settings", "oracle + supervised", "2D DQN", "7D DQN", "other")

# Group labels of the NavTuner comparison (paper Fig. 8).
SYSTEM_LABELS = {
    "fixed": "egoTEB",
    "dqn_2d_scratch": "2D NavTuner",
    "dqn_2d_warm": "2D NavTuner (warm)",
    "dqn_2d_long": "2D NavTuner (7D budget)",
    "dqn_7d": "7D NavTuner",
}

# Colours for names outside TUNERS: qualitative, none equal to a listed colour.
_HASH_PALETTE = (
    "#e377c2", "#bcbd22", "#2ca02c", "#f781bf", "#a65628", "#66c2a5",
    "#e6ab02", "#7570b3", "#6a3d9a", "#b15928", "#fb9a99", "#cab2d6",
)  # fmt: skip
_HASH_MARKERS = ("o", "s", "^", "v", "D", "P", "X", "<", ">")

WORLDS = {"maze": "Maze", "campus": "Campus", "sector": "Sector", "office": "Office"}

# Geometry: a panel column is one paper column wide and figures wrap at two
# panel columns (the double-column text width), so at print size no font is
# scaled below FONT_MIN.
PANEL_WIDTH = 3.5  # [in]
PANEL_HEIGHT = 2.3  # [in]
MAX_PANEL_COLUMNS = 2
FONT = 8.0  # [pt]
FONT_MIN = 7.0  # [pt]
DPI = 200


def _digest(name: str) -> int:
    return int(hashlib.sha256(name.encode()).hexdigest()[:8], 16)


_SEED_VARIANT = re.compile(r"^(?P<base>.+)_s(?P<k>\d+)$")  # a training-seed variant X_s<k>


def seed_variant(name: str) -> tuple[str, int] | None:
    """(X, k) for a tuner named X_s<k> (k an integer), else None."""
    m = _SEED_VARIANT.match(str(name))
    return (m["base"], int(m["k"])) if m else None


def tuner_style(name: str) -> TunerStyle:
    """The listed style of `name`; for others, a colour and marker from a hash of the
    name, and for a training-seed variant X_s<k> of a listed X, X's label with (s<k>)."""
    name = str(name)
    if name in TUNERS:
        return TUNERS[name]
    h = _digest(name)
    label = short = name
    variant = seed_variant(name)
    if variant and variant[0] in TUNERS:
        base = TUNERS[variant[0]]
        label, short = f"{base.label} (s{variant[1]})", f"{base.short} s{variant[1]}"
    return TunerStyle(
        label,
        _HASH_PALETTE[h % len(_HASH_PALETTE)],
        _HASH_MARKERS[(h // len(_HASH_PALETTE)) % len(_HASH_MARKERS)],
        "-",
        short,
    )


def tuner_label(name: str) -> str:
    return tuner_style(name).label


def tuner_color(name: str) -> str:
    return tuner_style(name).color


def tuner_order(names) -> list[str]:
    """Known tuners in the paper's order (baselines, supervised, RL), then the rest sorted."""
    known = list(TUNERS)
    names = {str(n) for n in names}
    return [n for n in known if n in names] + sorted(names - set(known))


def tuner_family(name: str, kind: str | None = None) -> str:
    """The family (one of FAMILIES) of tuner `name`, of tuner kind `kind` if known:
    fixed settings (every fixed-kind tuner: DV, static_*, *_mode; and the static kind),
    oracle + supervised (oracle, classifier_*, regressor_*), 2D DQN (dqn_2d*), 7D DQN
    (dqn_7d*), or other."""
    name = str(name)
    if kind in ("fixed", "static") or name in ("fixed", "static"):
        return FAMILIES[0]
    if name.startswith("static_") or name.endswith("_mode"):
        return FAMILIES[0]
    if kind in ("oracle", "classifier", "regressor") or name == "oracle":
        return FAMILIES[1]
    if name.startswith(("classifier_", "regressor_")):
        return FAMILIES[1]
    if name.startswith("dqn_2d"):
        return FAMILIES[2]
    if name.startswith("dqn_7d"):
        return FAMILIES[3]
    return FAMILIES[4]


def tuner_families(names, kinds: dict | None = None) -> dict[str, list[str]]:
    """{family: its tuners in `tuner_order`}, families in FAMILIES order, only those
    with a tuner; `kinds` maps a name to its tuner kind where known."""
    kinds = kinds or {}
    out: dict[str, list[str]] = {}
    for t in tuner_order(names):
        out.setdefault(tuner_family(t, kinds.get(t)), []).append(t)
    return {f: out[f] for f in FAMILIES if f in out}


def world_label(name: str) -> str:
    return WORLDS.get(str(name), str(name).replace("_", " ").title())


def world_order(names) -> list[str]:
    names = {str(n) for n in names}
    return [n for n in WORLDS if n in names] + sorted(names - set(WORLDS))


def param_label(name: str) -> str:
    """Axis label of a parameter, with its unit: 'd_LA (m)'."""
    symbol = P.SYMBOLS.get(name, name)
    unit = P.UNITS.get(name, "")
    return f"{symbol} ({unit})" if unit else symbol


def rc() -> dict:
    """matplotlib rcParams for paper figures (use with matplotlib.rc_context)."""
    return {
        "font.size": FONT,
        "axes.titlesize": FONT,
        "axes.labelsize": FONT,
        "xtick.labelsize": FONT_MIN,
        "ytick.labelsize": FONT_MIN,
        "legend.fontsize": FONT_MIN,
        "figure.titlesize": FONT,
        "axes.linewidth": 0.6,
        "axes.grid": True,
        "grid.linewidth": 0.4,
        "grid.alpha": 0.4,
        "axes.spines.top": False,
        "axes.spines.right": False,
        "lines.linewidth": 1.1,
        "lines.markersize": 3.5,
        "xtick.major.width": 0.6,
        "ytick.major.width": 0.6,
        "xtick.major.size": 2.5,
        "ytick.major.size": 2.5,
        "legend.frameon": False,
        "savefig.dpi": DPI,
        "savefig.bbox": "tight",
        "savefig.pad_inches": 0.03,
        "pdf.fonttype": 42,  # embed TrueType so text stays editable in the paper's PDF
    }


def rc_context():
    """A context in which new figures take the paper's rcParams (`rc`)."""
    import matplotlib

    return matplotlib.rc_context(rc())


def new_figure(width: float, height: float, layout: str | None = "constrained"):
    """A matplotlib Figure of `width` x `height` inches, outside pyplot (no global
    state, nothing to close); the paper's figures use the constrained layout."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout=layout)


def figure_legend(fig, handles, labels, ncol: int | None = None) -> None:
    """One legend for the whole figure, above the panels (nothing if no handles)."""
    if not handles:
        return
    ncol = ncol or min(len(labels), 4)
    fig.legend(handles, labels, loc="outside upper center", ncol=ncol, handlelength=1.8)


def grid_shape(n_panels: int, max_columns: int = MAX_PANEL_COLUMNS) -> tuple[int, int]:
    cols = max(1, min(n_panels, max_columns))
    rows = max(1, -(-n_panels // cols))
    return rows, cols
