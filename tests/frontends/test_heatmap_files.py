"""Heat maps and the plan view in a results folder: written, each CSV the table its figure draws."""

import json
import re

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import QuadMesh

import anchorplan as ap
from anchorplan import analysis
from anchorplan.frontends._heatmap_figures import HeatmapFigure, plot_heatmap, write_heatmaps
from anchorplan.frontends._plan import plan_drawing

def embedded_data(path):
    """The JSON block of a report.html."""
    block = re.search(r'<script type="application/json" id="report-data">(.*?)</script>',
                      path.read_text(encoding="utf-8"), re.S).group(1)
    return json.loads(block.replace("<\\/", "</"))


@pytest.fixture(scope="module")
def run(two_arrangement_run):
    return two_arrangement_run


@pytest.fixture(scope="module")
def folder(run, tmp_path_factory):
    return ap.write_results(run, tmp_path_factory.mktemp("heatmaps") / "out", figures=True)


def expected_names(run):
    """Quantities × (recommended, each arrangement at the recommended N and device), by hand."""
    quantities = ["mean-error", "p95-error", "F-0.3m"]
    arrangements = list(dict.fromkeys(run.combinations["arrangement"]))
    return [f"heatmap_{q}" for q in quantities] + [f"heatmap_{q}_{a}" for a in arrangements for q in quantities]


def test_every_heat_map_has_its_csv_and_png_and_the_plan_is_drawn(run, folder):
    names = expected_names(run)
    assert sorted(p.stem for p in folder.glob("heatmap_*.csv")) == sorted(names)
    assert sorted(p.stem for p in folder.glob("heatmap_*.png")) == sorted(names)
    assert (folder / "site_plan.png").stat().st_size > 10_000


def test_csv_holds_the_per_location_numbers_of_errors_parquet(run, folder):
    errors = pd.read_parquet(folder / "errors.parquet")
    best = run.best
    csv = pd.read_csv(folder / "heatmap_mean-error.csv")
    assert set(csv["combination"]) == {best.combination} and len(csv) == 9  # a 3 × 3 grid of locations, 2 heights each
    mine = errors[errors.combination == best.combination]
    for row in csv.itertuples():
        here = mine[(mine.x == row.x) & (mine.y == row.y)]["error"]
        assert row.n_heights == len(here) == 2
        assert row.mean_error == pytest.approx(here.mean(), rel=1e-12)
    f = pd.read_csv(folder / "heatmap_F-0.3m.csv")
    np.testing.assert_allclose((f["F_0.3"] * f["n_heights"]).sum() / f["n_heights"].sum(), best.fraction)


def drawn_values(fig):
    """The cell values of a heat-map figure, NaN where masked."""
    mesh = [m for m in fig.axes[0].collections if isinstance(m, QuadMesh) and m.get_zorder() == 2][0]
    return np.ma.filled(mesh.get_array(), np.nan).reshape(-1)


def test_each_figure_draws_its_csv(run, folder):
    plan = plan_drawing(run.scenario)
    maps = analysis.heatmaps(run.errors, run.combinations, run.best.combination, 0.3)
    reused = HeatmapFigure(plan, maps[0].data)  # as write_heatmaps draws them: one figure, map after map
    for heatmap in maps:
        csv = pd.read_csv(folder / f"{heatmap.name}.csv")
        pd.testing.assert_frame_equal(csv, heatmap.data, check_exact=False, rtol=1e-15)
        expected = analysis.heatmap_grid(csv, heatmap.quantity)[2].reshape(-1)
        np.testing.assert_array_equal(drawn_values(reused.draw(heatmap, run.best.anchor_positions, heatmap.name)), expected)
        np.testing.assert_array_equal(drawn_values(plot_heatmap(heatmap, plan, run.best.anchor_positions, "")), expected)
        assert reused.bar.ax.get_ylabel() == heatmap.label


def test_without_figures_only_the_csv_files(run, tmp_path):
    written = write_heatmaps(run, tmp_path, figures=False)
    assert sorted(p.stem for p in written) == sorted(expected_names(run))
    assert not list(tmp_path.glob("*.png"))


def test_report_embeds_the_csv_grids(run, folder):
    data = embedded_data(folder / "report.html")["heatmaps"]
    assert [c["combination"] for c in data["configurations"]] == [
        int(pd.read_csv(folder / f"{name}.csv")["combination"].iloc[0]) for name in expected_names(run)[::3]]
    suffixes = [""] + [f"_{a}" for a in dict.fromkeys(run.combinations["arrangement"])]
    for quantity in data["quantities"]:
        stem = {"mean_error": "mean-error", "p95_error": "p95-error", "F_0.3": "F-0.3m"}[quantity["quantity"]]
        for grid, suffix in zip(quantity["grids"], suffixes, strict=True):
            csv = pd.read_csv(folder / f"heatmap_{stem}{suffix}.csv")
            x, y, values = analysis.heatmap_grid(csv, quantity["quantity"])
            assert grid["x"] == x.tolist() and grid["y"] == y.tolist()
            np.testing.assert_array_equal(np.array(grid["z"], float), values)
    outline = np.array(data["plan"]["outline"][0])
    assert outline.min(axis=0).tolist() == [0.0, 0.0] and outline.max(axis=0).tolist() == [8.0, 6.0]


def small_site():
    """A 10 × 6 m plan: a plasterboard wall at x = 4 with a 1 m door 2 m from its south end, a
    metal rack, a keep-out zone, wall places and a ceiling grid."""
    from anchorplan.environment import SiteEnvironment, Site

    return SiteEnvironment(Site.model_validate({
        "outline": [[0, 0], [10, 0], [10, 6], [0, 6]],
        "walls": [{"id": "middle", "points": [[4, 0], [4, 6]], "thickness": 0.1, "material": "plasterboard",
                   "openings": [{"position": 2.0, "width": 1.0}]}],
        "obstacles": [{"polygon": [[6, 2], [8, 2], [8, 3], [6, 3]], "z": [0, 2], "material": "metal"}],
        "keep_out": [{"polygon": [[0, 0], [2, 0], [2, 1], [0, 1]]}],
        "anchor_places": {"walls": [{"walls": "outer", "heights": [2.5], "spacing": 2.0}], "ceiling": {"spacing": 3.0}},
    }))


def test_site_drawing_has_every_wall_opening_and_obstacle():
    from types import SimpleNamespace

    from anchorplan.frontends._heatmap_figures import plot_site_plan
    from anchorplan.frontends._plan import MATERIAL_COLOURS, candidate_places

    environment = small_site()
    scenario = SimpleNamespace(site=environment.site, environment=environment)
    plan = plan_drawing(scenario)
    np.testing.assert_array_equal(plan.outline[0], [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]])
    materials = [material for _, _, material in plan.walls]
    assert materials == ["concrete"] * 4 + ["plasterboard"]  # four outer edges, then the interior wall
    assert plan.walls[-1][1] == pytest.approx(0.1)
    np.testing.assert_allclose(plan.openings, [[[4, 2], [4, 3]]])  # the door, 2 m to 3 m along the wall
    assert [material for _, material in plan.obstacles] == ["metal"] and len(plan.keep_out) == 1
    positions, surfaces = candidate_places(scenario)
    assert "ceiling" in set(surfaces) and len(positions) == len(surfaces)
    fig = plot_site_plan(plan, (positions, surfaces), positions[:4], environment.tag_points(), "small site")
    colours = {tuple(np.round(line.get_color(), 3)) if not isinstance(line.get_color(), str) else line.get_color()
               for line in fig.axes[0].lines}
    assert {MATERIAL_COLOURS["concrete"], MATERIAL_COLOURS["plasterboard"]} <= colours
    labels = [text.get_text() for legend in fig.axes[0].get_children() if type(legend).__name__ == "Legend"
              for text in legend.get_texts()]
    assert {"concrete", "plasterboard", "metal", "tag points", "candidate places", "ceiling places", "anchors"} <= set(labels)


def test_anchor_count_maps_when_the_errors_carry_counts(run, tmp_path):
    import dataclasses

    errors = run.errors.assign(n_anchors_los=run.errors["tag"] % 5, n_anchors_in_range=4 + run.errors["tag"] % 2)
    written = write_heatmaps(dataclasses.replace(run, errors=errors), tmp_path, figures=True)
    names = {p.name for p in written}
    assert {"heatmap_anchors-los.csv", "heatmap_anchors-los.png", "heatmap_anchors-in-range.csv"} <= names
    csv = pd.read_csv(tmp_path / "heatmap_anchors-los.csv")
    mine = errors[errors.combination == run.best.combination]
    worst = mine.groupby(["x", "y"])["n_anchors_los"].min()  # the height that sees the fewest
    np.testing.assert_array_equal(csv.set_index(["x", "y"])["n_anchors_los"].to_numpy(), worst.to_numpy())


#: A 10 × 6 m site split by a concrete wall with a door; a 20 dB link margin loses most ranges through it.
TINY_SITE = {
    "name": "tiny-site",
    "site": {
        "outline": [[0, 0], [10, 0], [10, 6], [0, 6]],
        "walls": [{"id": "middle", "points": [[4, 0], [4, 6]], "thickness": 0.2, "material": "concrete",
                   "openings": [{"position": 2.0, "width": 1.0}]}],
        "tag_regions": [{"heights": [1.0, 1.5], "spacing": 2.0}],
        "anchor_places": {"walls": [{"walls": "outer", "heights": [2.0, 2.8], "spacing": 2.0}]},
    },
    "arrangements": [{"strategy": "even-fill"}],
    "anchors": {"minimum": 4, "maximum": 5},
    "target": {"error_thresholds": [0.3]},
    "devices": [{"name": "short", "accuracy": 0.1, "sigma_bin_edges": [0.0, 20.0], "sigma": [0.03], "link_margin": 20.0}],
    "simulation": {"repeats": [3], "solvers": ["levenberg-marquardt"]},
    "seed": 5,
}


def test_a_site_run_maps_the_anchor_counts_and_draws_its_walls(tmp_path):
    from anchorplan.frontends._plan import MATERIAL_COLOURS

    result = ap.design(ap.Scenario.model_validate(TINY_SITE))
    folder = ap.write_results(result, tmp_path / "out", figures=True)
    for stem in ("heatmap_anchors-los", "heatmap_anchors-in-range", "heatmap_F-0.3m_even-fill", "site_plan"):
        assert (folder / f"{stem}.png").is_file(), stem
    errors = pd.read_parquet(folder / "errors.parquet")
    csv = pd.read_csv(folder / "heatmap_anchors-in-range.csv")
    mine = errors[errors.combination == csv["combination"].iloc[0]]
    np.testing.assert_array_equal(csv["n_anchors_in_range"].to_numpy(),
                                  mine.groupby(["x", "y"])["n_anchors_in_range"].min().to_numpy())
    data = embedded_data(folder / "report.html")["heatmaps"]
    assert [q["quantity"] for q in data["quantities"]] == ["mean_error", "p95_error", "F_0.3", "n_anchors_los",
                                                          "n_anchors_in_range"]
    walls = data["plan"]["walls"]
    assert [w["material"] for w in walls] == ["concrete"] * 5 and walls[-1]["colour"] == MATERIAL_COLOURS["concrete"]
    np.testing.assert_allclose(data["plan"]["openings"], [[[4, 2], [4, 3]]])
