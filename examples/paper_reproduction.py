"""Which of the paper's unstated choices reproduce its Tables IV–V? (issue 12)

    python examples/paper_reproduction.py                       # full study, writes docs/paper-reproduction/
    python examples/paper_reproduction.py --out DIR --quick     # fewer variants (a smoke test)

Runs the bundled ``paper-case-study`` over the choices the paper leaves open, scores every
variant against Tables IV–V and the four findings of Section V-B
(``anchorplan.analysis.paper_score``), and prints the variant table:

1. exploration with Levenberg–Marquardt (the same seed for every variant, so the ranges of a
   tag and anchor are the same draws wherever the tag grid and layout allow: common random
   numbers), a factorial over tag grid × start × bounded × bias mode × σ scale;
2. the anchor heights, configuration 2's corner order and the repeats' fusion, on the best
   exploration variants;
3. the finalists with the paper's solver, Nelder–Mead, both as scipy's ``minimize`` and as
   MATLAB's ``fminsearch`` (``variant: fminsearch``, its default TolX = TolFun = 1e-4,
   MaxIter = MaxFunEvals = 200·n, 5 % / 0.00025 initial simplex);
4. the static validation (``paper-static-validation``, Table I, Fig. 6) with the same starts.

Writes into ``--out``: ``variants.csv`` / ``variants.md`` (every variant's score),
``finalists_F.csv`` (F per cell of every Nelder–Mead finalist) and ``static-validation.csv``;
into ``--figures`` the figures ``paper-reproduction_F-against-N_<variant>.png`` (the paper's
F(0.6 m) against N beside ours, per configuration and device). About 580 s of CPU time: 5–6
minutes on 2 idle cores (30 minutes on a shared machine with a load average of 10–15).
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import anchorplan as ap  # noqa: E402
from anchorplan.analysis import FINDING_NAMES, our_tables, paper_score  # noqa: E402
from anchorplan.pipeline._paper_configurations import (  # noqa: E402
    FEWEST_ANCHORS,
    MOST_ANCHORS,
    PAPER_DEVICES,
    PAPER_TABLES,
    configuration_2,
)

LM, NM = "levenberg-marquardt", "nelder-mead"
GRIDS = ("cell-centres", "inclusive", "interior")
STARTS = ("linear", "centroid", "origin", "nearest-anchor")
SIGMA_SCALES = (1.0, 2.0, 3.0)


def base_scenario() -> dict:
    """The bundled case study as a plain dict, to be varied."""
    return ap.load_scenario("paper-case-study").model_dump(mode="json")


def vary(base: dict, *, grid: str = "cell-centres", start: str = "linear", bounded: bool = False,
         bias: str = "per-pair", sigma_scale: float = 1.0, fusion: str = "mean-position",
         c1_heights: tuple[float, float] = (0.75, 2.25), c2_centre: tuple[float, ...] = (2.25, 0.75, 2.25, 0.75),
         corner_order: str = "diagonal", solver: str = LM, nm_variant: str = "scipy") -> dict:
    """One variant of the case study (every argument at the bundled scenario's value by default)."""
    scenario = {**base, "tag_region": {**base["tag_region"], "layout": grid}}
    devices = []
    for device in base["devices"]:
        devices.append({**device, "sigma": [sigma_scale * s for s in device["sigma"]],
                        "name": device["name"]})
    scenario["devices"] = devices
    c2_options = {"centre_heights": list(c2_centre), "corner_heights": [0.0, 3.0]}
    arrangements = [{"strategy": "configuration-1", "options": {"heights": list(c1_heights)}}]
    if corner_order == "diagonal":
        arrangements.append({"strategy": "configuration-2", "options": c2_options})
    else:
        arrangements.append({"label": "configuration-2", "strategy": "explicit",
                             "options": {"layouts": corner_layouts(corner_order, c2_options)}})
    scenario["arrangements"] = arrangements
    options = {NM: {"variant": nm_variant}} if solver == NM and nm_variant != "scipy" else {}
    scenario["simulation"] = {**base["simulation"], "start": start, "bounded": bounded, "bias_mode": bias,
                              "fusion": [fusion], "solvers": [solver], "solver_options": options}
    return scenario


def corner_layouts(order: str, options: dict) -> dict[int, list[list[float]]]:
    """Configuration 2 with A5–A12 in another order: ``floor-first`` (the four floor corners
    counter-clockwise, then the ceiling's) or ``ceiling-first``."""
    domain = ap.models.Domain(size=(15.0, 15.0, 3.0))
    full = configuration_2(MOST_ANCHORS, None, domain, **options)
    corners = full[4:]
    plan_angle = np.arctan2(corners[:, 1] - 7.5, corners[:, 0] - 7.5)
    floor = corners[corners[:, 2] == 0.0][np.argsort(plan_angle[corners[:, 2] == 0.0])]
    ceiling = corners[corners[:, 2] == 3.0][np.argsort(plan_angle[corners[:, 2] == 3.0])]
    ordered = np.concatenate([floor, ceiling] if order == "floor-first" else [ceiling, floor])
    anchors = np.concatenate([full[:4], ordered])
    return {n: anchors[:n].tolist() for n in range(FEWEST_ANCHORS, MOST_ANCHORS + 1)}


def run(label: str, scenario: dict) -> tuple[dict, pd.DataFrame, float]:
    start = time.perf_counter()
    result = ap.design(ap.Scenario.model_validate(scenario))
    elapsed = time.perf_counter() - start
    return {"variant": label, **paper_score(result.combinations), "seconds": round(elapsed, 2)}, result.combinations, elapsed


def label_of(**choices) -> str:
    defaults = {"grid": "cell-centres", "start": "linear", "bounded": False, "bias": "per-pair", "sigma_scale": 1.0,
                "fusion": "mean-position", "c1_heights": (0.75, 2.25), "c2_centre": (2.25, 0.75, 2.25, 0.75),
                "corner_order": "diagonal", "solver": LM, "nm_variant": "scipy"}
    parts = [f"{k}={v}" for k, v in choices.items() if defaults.get(k) != v and k not in ("solver", "nm_variant")]
    return ", ".join(parts) or "as bundled"


def rank_key(row: dict) -> tuple:
    return (row["within"] + 9 * sum(bool(row[f]) for f in FINDING_NAMES), row["within"])


def figure(path: Path, title: str, combinations: pd.DataFrame, reference: pd.DataFrame | None = None) -> None:
    """The paper's F(0.6 m) against N beside ours: a panel per configuration and device."""
    counts = np.arange(FEWEST_ANCHORS, MOST_ANCHORS + 1)
    ours = our_tables(combinations)
    theirs = our_tables(reference) if reference is not None else None
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharex=True, sharey=True)
    for row, configuration in enumerate(("configuration-1", "configuration-2")):
        for column, device in enumerate(PAPER_DEVICES):
            ax = axes[row, column]
            printed = np.asarray(PAPER_TABLES[configuration][device])
            ax.fill_between(counts, printed[:, 1], printed[:, 2], color="0.85", label="paper 95 % limits")
            ax.plot(counts, printed[:, 0], "k-o", ms=3, label="paper")
            ax.plot(counts, ours[configuration][device], "C3-s", ms=3, label="this variant")
            if theirs is not None:
                ax.plot(counts, theirs[configuration][device], "C0--", lw=1, label="as bundled")
            ax.set_title(f"{'Table IV' if row == 0 else 'Table V'} · {device}", fontsize=9)
            ax.set_ylim(0, 102)
            ax.grid(alpha=0.3)
            if row == 1:
                ax.set_xlabel("N anchors")
            if column == 0:
                ax.set_ylabel("F(0.6 m) [%]")
    axes[0, 0].legend(fontsize=7, loc="lower right")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def markdown(table: pd.DataFrame) -> str:
    """A DataFrame as a Markdown table (booleans as yes/no)."""
    cells = table.map(lambda v: ("yes" if v else "no") if isinstance(v, (bool, np.bool_)) else str(v))
    lines = ["| " + " | ".join(table.columns) + " |", "|" + " --- |" * len(table.columns)]
    lines += ["| " + " | ".join(row) + " |" for row in cells.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def static_validation(starts: tuple[str, ...]) -> pd.DataFrame:
    """The static validation's simulated mean error per start, against the paper's 0.20 m."""
    rows = []
    experiment = ap.load_experiment("paper-static-validation").model_dump(mode="json")
    for start, bounded, variant in itertools.product(starts, (True, False), ("scipy", "fminsearch")):
        if start not in ("linear", "centroid"):
            continue
        data = {**experiment, "start": start, "domain": experiment["domain"] if bounded else None,
                "solver_options": {"variant": variant}}
        result = ap.validate(ap.Experiment.model_validate(data))
        table = result.static.points_table()
        row = {"start": start, "bounded": bounded, "nelder-mead": variant,
               "mean error [m]": round(result.static.simulated.mean, 3), "paper [m]": 0.20}
        row.update({p: round(m, 3) for p, m in zip(table["point"], table["simulated_mean_error"])})
        rows.append(row)
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("docs/paper-reproduction"))
    parser.add_argument("--figures", type=Path, default=Path("docs/img"), help="where the F-against-N figures go")
    parser.add_argument("--quick", action="store_true", help="a handful of variants only")
    parser.add_argument("--finalists", type=int, default=5, help="best exploration variants confirmed with Nelder-Mead")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    args.figures.mkdir(parents=True, exist_ok=True)
    base = base_scenario()
    clock = time.perf_counter()
    rows: list[dict] = []
    choices_of: dict[str, dict] = {}

    def explore(**choices) -> dict:
        label = label_of(**choices)
        if label in choices_of:
            return next(r for r in rows if r["variant"] == label)
        row, _, _ = run(label, vary(base, **choices))
        row["stage"] = "explore (LM)"
        rows.append(row)
        choices_of[label] = choices
        return row

    grids = GRIDS[:2] if args.quick else GRIDS
    scales = SIGMA_SCALES[:2] if args.quick else SIGMA_SCALES
    for grid, start, bounded, bias, scale in itertools.product(
            grids, STARTS, (False, True), ("per-pair", "per-measurement"), scales):
        if args.quick and bias == "per-measurement":
            continue
        explore(grid=grid, start=start, bounded=bounded, bias=bias, sigma_scale=scale)
    print(f"factorial: {len(rows)} variants in {time.perf_counter() - clock:.0f} s", flush=True)
    pd.DataFrame(rows).to_csv(args.out / "variants.csv", index=False)

    # Geometry choices on the best few of the factorial.
    leaders = sorted(rows, key=rank_key, reverse=True)[: (2 if args.quick else 6)]
    for leader in leaders:
        choices = dict(choices_of[leader["variant"]])
        for heights in ((0.5, 2.5), (1.0, 2.0), (0.0, 3.0)):
            explore(**{**choices, "c1_heights": heights})
        for centre in ((1.5, 1.5, 1.5, 1.5), (0.75, 2.25, 0.75, 2.25), (2.25, 2.25, 0.75, 0.75)):
            explore(**{**choices, "c2_centre": centre})
        for order in ("floor-first", "ceiling-first"):
            explore(**{**choices, "corner_order": order})
        explore(**{**choices, "fusion": "mean-range"})
    print(f"exploration: {len(rows)} variants in {time.perf_counter() - clock:.0f} s", flush=True)
    pd.DataFrame(rows).to_csv(args.out / "variants.csv", index=False)

    # Nelder-Mead on the finalists, the bundled scenario and the start points a MATLAB user writes.
    ranked = [r["variant"] for r in sorted(rows, key=rank_key, reverse=True)]
    must = [label_of(), label_of(grid="inclusive", start="centroid")]
    finalists = list(dict.fromkeys(ranked[: args.finalists] + must + [label_of(start=s) for s in STARTS[1:]]))
    if args.quick:
        finalists = finalists[:3]
    tables = []
    bundled_nm = None
    for label in finalists:
        for nm_variant in ("scipy", "fminsearch"):
            choices = {**choices_of.get(label, {}), "solver": NM, "nm_variant": nm_variant}
            row, combinations, _ = run(label, vary(base, **choices))
            row["stage"] = f"Nelder-Mead ({nm_variant})"
            rows.append(row)
            pd.DataFrame(rows).to_csv(args.out / "variants.csv", index=False)
            print(f"  {row['stage']}: {label}: {row['within']} within", flush=True)
            if label == label_of() and nm_variant == "scipy":
                bundled_nm = combinations
            ours = our_tables(combinations)
            for configuration, devices in ours.items():
                for device, values in devices.items():
                    tables.append(pd.DataFrame({"variant": label, "nelder-mead": nm_variant, "configuration": configuration,
                                                "device": device, "n_anchors": np.arange(FEWEST_ANCHORS, MOST_ANCHORS + 1),
                                                "F_ours [%]": np.round(values, 1),
                                                "F_paper [%]": [c[0] for c in PAPER_TABLES[configuration][device]]}))
            stem = "bundled" if label == label_of() else f"finalist-{finalists.index(label)}"
            if nm_variant == "fminsearch":
                figure(args.figures / f"paper-reproduction_F-against-N_{stem}.png", f"{label} · Nelder-Mead ({nm_variant}) · "
                       f"{row['within']}/54 cells within the paper's limits", combinations, bundled_nm)
    print(f"Nelder-Mead finalists: {len(finalists)} x 2 in {time.perf_counter() - clock:.0f} s")

    table = pd.DataFrame(rows)
    order = ["stage", "variant", "within"] + [c for c in table.columns if c[:2] in ("IV", "V ")] + \
        ["largest deviation", *FINDING_NAMES, "seconds"]
    table = table[order]
    table.to_csv(args.out / "variants.csv", index=False)
    pd.concat(tables).to_csv(args.out / "finalists_F.csv", index=False)
    nm = table[table["stage"] != "explore (LM)"].sort_values(["within"], ascending=False, kind="stable")
    lm = table[table["stage"] == "explore (LM)"].sort_values(["within"], ascending=False, kind="stable")
    with open(args.out / "variants.md", "w") as out:
        out.write("# Variants of the paper's case study scored against Tables IV–V\n\n"
                  "Written by `python examples/paper_reproduction.py`. `within`: cells (of 54) whose F(0.6 m) lies in "
                  "the paper's printed 95 % limits; per table and device of 9; findings as "
                  "`anchorplan.analysis._paper_tables` tests them.\n\n## Nelder–Mead finalists\n\n")
        out.write(markdown(nm) + "\n## Exploration with Levenberg–Marquardt (best first)\n\n")
        out.write(markdown(lm))
    static = static_validation(STARTS)
    static.to_csv(args.out / "static-validation.csv", index=False)
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.max_colwidth", 70):
        print("\nNelder-Mead finalists:")
        print(nm.drop(columns=["seconds"]).to_string(index=False))
        print("\nbest 15 of the exploration (Levenberg-Marquardt):")
        print(lm.head(15).drop(columns=["seconds"]).to_string(index=False))
        print("\nstatic validation (paper: mean error 0.20 m simulated):")
        print(static.to_string(index=False))
    print(f"\ntotal {time.perf_counter() - clock:.0f} s; written to {args.out}")


if __name__ == "__main__":
    main()
