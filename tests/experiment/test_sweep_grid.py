"""Grid expansion: counts, group vs key axes, seeds, empty grids, value formatting."""

from __future__ import annotations

import pytest

from navtuner_cli.config import compose, conf_dir
from navtuner_cli.errors import NavTunerError
from navtuner_cli.experiment.cells import expand, format_value


def _expand(*overrides):
    overrides = list(overrides)
    return expand(compose(overrides), overrides)


def test_counts_and_axis_values():
    cells = _expand(
        "sweep.axes={robot: [kinematic, dynamic], obstacles.fraction: [0, 0.5, 1.0]}",
        "sweep.seeds=4",
    )
    assert len(cells) == 2 * 3 * 4
    assert len({c.key for c in cells}) == 24
    # The group axis swaps the whole option; the key axis sets the value.
    by_axes = {(c.axes["robot"], c.axes["obstacles.fraction"], c.axes["seed"]): c for c in cells}
    cell = by_axes[("dynamic", 0.5, 2)]
    assert cell.spec.robot.mode == "dynamic"
    assert cell.spec.obstacles.fraction == 0.5
    assert cell.spec.seed == 2
    assert cell.overrides == ("robot=dynamic", "obstacles.fraction=0.5", "seed=2")
    assert by_axes[("kinematic", 1.0, 0)].spec.robot.mode == "kinematic"
    # Seeds vary fastest, axes in their declared order.
    assert [c.axes["seed"] for c in cells[:5]] == [0, 1, 2, 3, 0]


def test_no_axes_is_one_cell_per_seed():
    cells = _expand("sweep.seeds=3", "sweep.seed_start=10", "obstacles.fraction=0.25")
    assert [c.spec.seed for c in cells] == [10, 11, 12]
    assert all(c.spec.obstacles.fraction == 0.25 for c in cells)


def test_seed_list_and_base_overrides_kept():
    cells = _expand("sweep.axes={world: [maze]}", "sweep.seeds=[5,9]", "episode.timeout=7")
    assert [c.spec.seed for c in cells] == [5, 9]
    assert all(c.spec.episode.timeout == 7.0 for c in cells)


def test_axes_merge_with_preset_and_free_dict_axis():
    cells = _expand(
        "experiment=sensitivity_dla",
        "sweep.seeds=1",
        "sweep.axes.obstacles.rho=[1.0]",
        "sweep.axes.tuner.params.max_depth=[1.5, 4.0]",
    )
    assert [c.spec.tuner.params for c in cells] == [{"max_depth": 1.5}, {"max_depth": 4.0}]
    assert all(c.spec.obstacles.count == 200 and c.spec.obstacles.rho == 1.0 for c in cells)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["sweep.axes={robot: []}"], "empty grid: sweep.axes.robot"),
        (["sweep.seeds=0"], "empty grid: sweep.seeds"),
        (["sweep.seeds=[]"], "empty grid: sweep.seeds"),
        (["sweep.seeds=-2"], "sweep.seeds must be a count"),
        (["sweep.seeds=[1,1]"], "lists a seed twice"),
        (["sweep.seeds=abc"], "sweep.seeds must be a count"),
        (["sweep.axes={robot: kinematic}"], "must be a list"),
        (["sweep.axes={nosuchgroup: [a]}"], "unknown axis 'nosuchgroup'"),
        (["sweep.axes={seed: [1, 2]}"], "seeds go in sweep.seeds"),
        (["sweep.axes={robot: [kinematic, nosuch]}"], "robot/nosuch"),
        (["sweep.axes={obstacles.fractoin: [0.5]}"], "fractoin"),
        (["sweep.axes={obstacles.fraction: [abc]}"], "obstacles.fraction"),
        (["sweep.axes={robot: [kinematic, kinematic]}"], "same episode twice"),
    ],
)
def test_bad_grids_are_one_line_errors(overrides, message):
    with pytest.raises(NavTunerError) as err:
        _expand(*overrides)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "value", [0, 7, -3, 0.5, 1e-05, 2.0, True, False, None, "maze", "a b", "1.0", "true", "x'y", [1, "a"]]
)
def test_format_value_round_trips_through_hydra(value):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_override(f"k={format_value(value)}")
    assert parsed.value() == value
    assert type(parsed.value()) is type(value)


def test_presets_expand_to_the_study_counts():
    worlds = {p.stem for p in (conf_dir() / "world").glob("*.yaml")}
    assert len(_expand("experiment=sensitivity_fgp")) == 4 * 5 * 50
    cells = _expand("experiment=evaluation", f"sweep.axes.world=[{sorted(worlds)[0]}]")
    assert len(cells) == 1 * 5 * 2 * 50
    assert {c.axes["obstacles.fraction"] for c in cells} == {0.0, 0.25, 0.5, 0.75, 1.0}
    assert len(_expand("experiment=smoke")) == 3 * 3 * 4  # three tuners on the same problems


def test_cells_equal_a_full_hydra_composition_of_their_overrides():
    from navtuner_cli.config import load_spec

    base = [
        "sweep.axes={robot: [kinematic, dynamic], obstacles.fraction: [0, 0.75],"
        " tuner.params.max_depth: [2.5]}",
        "sweep.seeds=[4]",
        "obstacles.fraction=0.25",  # the axis wins over a base override of the same key
        "episode.timeout=9",
    ]
    cells = _expand(*base)
    assert len(cells) == 4
    for cell in cells:
        assert cell.overrides[-2] == "+tuner.params.max_depth=2.5"
        assert load_spec(base + list(cell.overrides)).key() == cell.key
