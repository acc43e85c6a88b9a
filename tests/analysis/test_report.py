"""report.build: every expected file on a full synthetic set, notes where data is missing."""

from __future__ import annotations

import pytest
from conftest import (
    EVAL_SUCCESS,
    eval_episodes,
    eval_errors,
    greedy_logs,
    layout_episodes,
    make_episode,
    sweep_episodes,
    train_log,
    write_run,
)

import analysis
from analysis import report, value_selection
from navtuner_cli.errors import NavTunerError

FULL_FIGURES = [
    "fig4_best_values",
    "fig5_success_rate",
    "fig6_path_length",
    "fig7_time",
    "fig8_navtuner",
    "dqn_training",
    "paired_vs_dv",
    "paired_vs_best_fixed",
    "greedy_curves",
    "difficulty_success",
]
FULL_TABLES = [
    "table1_sensitivity",
    "table1_sensitivity_long",
    "table2_layouts",
    "table2_layouts_long",
    "fig4_best_values",
    "fig4_candidates",
    "fig5_success_rates",
    "fig5_delta_sr",
    "summary",
    "fig6_common",
    "fig8_navtuner",
    "dqn_training",
    "paired_vs_dv",
    "paired_vs_best_fixed",
    "training_seeds",
    "headroom",
    "greedy_curves",
    "difficulty_means",
    "difficulty_correlation",
    "episode_counts",
    "errors",
]


# Beside the EVAL set (conftest), on its worlds, levels and seeds: a second training of
# dqn_7d (dqn_7d_s1, with dqn_2d_scratch's successes) and a fixed preset static_7d
# (d_LA 1.5) with maze 0: 0123, 0.5: 0123, 1.0: 01 and fixed's successes on sector.
EXTRA_SUCCESS = {
    ("maze", "dqn_7d_s1"): EVAL_SUCCESS[("maze", "dqn_2d_scratch")],
    ("sector", "dqn_7d_s1"): EVAL_SUCCESS[("sector", "dqn_2d_scratch")],
    ("maze", "static_7d"): {0.0: "0123", 0.5: "0123", 1.0: "01"},
    ("sector", "static_7d"): EVAL_SUCCESS[("sector", "fixed")],
}


def extra_episodes():
    out = []
    for (world, tuner), levels in EXTRA_SUCCESS.items():
        fixed = tuner == "static_7d"
        for level, ok in levels.items():
            for seed in range(4):
                spec, result = make_episode(
                    world=world, fraction=level, tuner=tuner, seed=seed, placement="nonuniform",
                    kind="fixed" if fixed else None, params={"max_depth": 1.5} if fixed else None,
                    outcome="success" if str(seed) in ok else "collision",
                    placed=round(200 * level) - 2 * seed if level > 0 else 0,
                )  # fmt: skip
                out.append(({"world": world, "tuner": tuner}, spec, result))
    return out


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    root = tmp_path_factory.mktemp("full")
    ev = write_run(root / "eval", eval_episodes(), eval_errors())
    lay = write_run(root / "layout", layout_episodes())
    sw = write_run(root / "sweep", sweep_episodes())
    extra = write_run(root / "extra", extra_episodes())
    value_selection.write(sw / "best_values.json", value_selection.build(analysis.load(sw)))
    train_log(ev / "models" / "dqn_7d" / "train_log.csv")
    greedy_logs(ev / "models" / "dqn_7d")
    rep = report.build([ev, lay, sw, extra], formats=("png", "pdf"))
    return rep, ev


def test_full_report_writes_every_file(full):
    rep, ev = full
    assert rep.out == ev / "report"
    names = {p.name for p in rep.out.iterdir()}
    for stem in FULL_FIGURES:
        assert {f"{stem}.png", f"{stem}.pdf"} <= names, stem
        assert (rep.out / f"{stem}.png").stat().st_size > 5000
        assert (rep.out / f"{stem}.pdf").read_bytes().startswith(b"%PDF")
    for stem in FULL_TABLES:
        assert {f"{stem}.csv", f"{stem}.md"} <= names, stem
    assert {"index.md", "index.html", "runs.md", "runs.html"} <= names
    assert rep.notes == []
    assert rep.episodes == 73 + 8 + 40 + 48 and rep.errors == 1
    assert {p.name for p in rep.files} == names


def test_index_embeds_figures_numbers_and_metadata(full):
    rep, _ = full
    md = (rep.out / "index.md").read_text()
    html = (rep.out / "index.html").read_text()
    for stem in FULL_FIGURES:
        assert f"({stem}.png)" in md
        assert f'<img src="{stem}.png"' in html
    # Table I row rho 0.75; fixed's mean SR over the scenes maze layout 0 (66.7 %),
    # maze layout 1 (50 %) and sector (58.3 %) is 58.3 %, its mean dSR (75 + 25) / 2
    row = next(line for line in md.splitlines() if line.startswith("| 0.75 | 50.00 | 18.00 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[4:6] == ["25.00", "4.00"] and 0.0 < float(cells[3]) <= 1.0  # d_LA p between
    assert "| DV (egoTEB) | 3 | 58.3 | 50.0 |" in md
    # The config dumps are on the runs page, linked from the index, not in it.
    runs = (rep.out / "runs.md").read_text()
    assert "v0.1.0-test" in runs and "seeds: 4" in runs  # code version and config
    assert "seeds: 4" not in md and "(runs.md)" in md and '<a href="runs.html">' in html
    assert "config.yaml</summary>" in (rep.out / "runs.html").read_text()
    assert "RuntimeError: planner diverged" in md and "Error episodes: 1" in md
    assert "<table>" in html and "planner diverged" in html


def test_index_opens_with_contents_linking_every_section(full):
    rep, _ = full
    md = (rep.out / "index.md").read_text()
    html = (rep.out / "index.html").read_text()
    toc = md[md.index("## Contents"):md.index("<a id=", md.index("## Contents"))]
    for item in rep.items:
        assert f"(#{item.id})" in toc, item.id
        assert f'<a id="{item.id}"></a>\n## {item.title}' in md
        assert f'<a href="#{item.id}">' in html and f'<h2 id="{item.id}">' in html
    for anchor in ("runs", "counts", "errors"):
        assert f"(#{anchor})" in toc and f'<a id="{anchor}"></a>' in md


def test_missing_data_gives_notes_not_crashes(eval_run, tmp_path):
    rep = report.build(eval_run, out=tmp_path / "out")
    names = {p.name for p in rep.out.iterdir()}
    assert "fig5_success_rate.png" in names and "fig8_navtuner.png" in names
    assert "fig4_best_values.png" not in names and "table1_sensitivity.csv" not in names
    assert not any(n.endswith(".pdf") for n in names)
    text = " ".join(rep.notes)
    for what in ("Table I", "Table II", "Fig. 4", "DQN training", "Greedy learning curves", "Headroom"):
        assert what in text
    md = (rep.out / "index.md").read_text()
    assert "## Not drawn / notes" in md and "Fig. 4: not drawn" in md


def test_sweep_only_report(sweep_run, tmp_path):
    rep = report.build(sweep_run, out=tmp_path / "o")
    names = {p.name for p in rep.out.iterdir()}
    # Fig. 4 from the sweep itself when no best_values.json exists
    assert "fig4_best_values.png" in names and "table1_sensitivity.md" in names
    assert any("no evaluation episodes" in n for n in rep.notes)


def test_corrupt_best_values_is_noted(sweep_run, tmp_path):
    (sweep_run / "best_values.json").write_text("{")
    rep = report.build(sweep_run, out=tmp_path / "o")
    assert any("unreadable best-values" in n for n in rep.notes)
    assert (rep.out / "fig4_best_values.png").exists()  # falls back to the sweep data


def test_bad_format(eval_run):
    with pytest.raises(NavTunerError, match="unknown figure format"):
        report.build(eval_run, formats=("png", "gif"))


def test_paired_headroom_and_greedy_numbers(full):
    rep, _ = full
    import pandas as pd

    p = pd.read_csv(rep.out / "paired_vs_dv.csv")
    assert {"scene", "level", "tuner", "n_pairs", "sr_tuner", "sr_dv", "diff", "diff_lo",
            "diff_hi", "p_mcnemar"} <= set(p.columns)  # fmt: skip
    r = p[(p["scene"] == "sector") & (p["tuner"] == "dqn_7d") & (p["level"] == "all")].iloc[0]
    # sector dqn_7d vs fixed: 0123/0123/012 against 012/01/01 -> 4 tuner-only, 0 DV-only
    assert (r["n_pairs"], r["tuner_only"], r["dv_only"]) == (12, 4, 0)
    assert r["p_mcnemar"] == pytest.approx(0.125)
    assert r["diff"] == pytest.approx(100 * 4 / 12) and r["sr_dv"] < r["sr_tuner"] <= 100  # points
    h = pd.read_csv(rep.out / "headroom.csv").set_index("level")
    # rho 0.75 at 50 %: d_LA 1.5 (SSSC), DV (SSCT, the max_depth sweep's first record),
    # d_LA 4.5 (SCCC), f_GP 0.25 (SSCC) -> seed 3 fails everywhere
    assert h.loc["rho 0.75, 50 %", "best-of-K (%)"] == pytest.approx(75.0)
    assert h.loc["rho 0.75, 50 %", "best single"] == "d_LA 1.5"
    g = pd.read_csv(rep.out / "greedy_curves.csv").iloc[0]
    assert (g["peak SR (%)"], g["at rollout"], g["DV SR (%)"], g["best fixed SR (%)"]) == (60, 200, 40, 50)


def test_best_fixed_numbers(full):
    rep, _ = full
    import pandas as pd

    b = pd.read_csv(rep.out / "paired_vs_best_fixed.csv")
    assert "static_7d" not in set(b["tuner"]) and "fixed" not in set(b["tuner"])
    maze = b[(b["scene"] == "maze/layout0") & (b["tuner"] == "dqn_7d")].set_index("level")
    # maze at 1.0: static_7d 01 beats fixed 0; pooled: static_7d 10 / 12 beats fixed 8 / 12
    assert maze.loc["non-uniform, 100 %", "reference"] == "static_7d"
    assert maze.loc["non-uniform, 0 %", "reference"] == "fixed"  # a tie goes to DV
    r = maze.loc["all"]
    assert (r["reference"], r["n_pairs"], r["tuner_only"], r["reference_only"]) == ("static_7d", 12, 1, 0)
    assert set(b.loc[b["scene"] == "sector", "reference"]) == {"fixed"}  # the same outcomes
    md = (rep.out / "index.md").read_text()
    assert "## Paired comparison with the best fixed setting on shared seeds" in md
    assert "Fixed settings considered: DV (egoTEB), static 7D." in md


def test_training_seed_numbers(full):
    rep, _ = full
    import pandas as pd

    s = pd.read_csv(rep.out / "training_seeds.csv")
    assert set(s["group"]) == {"dqn_7d"}
    m = s[s["scene"] == "maze/layout0"].set_index("tuner")
    # against DV (8 / 12 on maze): dqn_7d 11 / 12, dqn_7d_s1 10 / 12
    assert list(m["diff_dv"]) == pytest.approx([100 * 3 / 12, 100 * 2 / 12, 100 * 2.5 / 12])  # points
    assert m.loc["mean of 2 trainings", "above_ref"] == "0 of 2"
    assert "Groups: dqn_7d (dqn_7d, dqn_7d_s1)." in (rep.out / "index.md").read_text()
