"""The packing study of issue 7: every bed scene in runs/beds, several seeds, on two ranks.

    .venv/bin/python runs/beds/study.py                      # the full study -> docs/packing.md
    .venv/bin/python runs/beds/study.py --count 300 --box-width 0.03 --seeds 3   # a reduced one

For each bed scene (runs/beds/*.toml) and each seed, the script writes a temporary scene
with that [[insert]] seed (and the overrides), runs it with
``scripts/mpirun -n RANKS python -m pardem -q run``, and checks the rest criterion:

    Rest criterion: the kinetic energy per particle (translational + rotational,
    pardem.analysis.bed.kinetic_energies) is below THRESHOLD x m g d_eq of the mean body
    (default 1e-6) in every frame of the last HOLD simulated seconds (default 0.06 s).

Each run is given the criterion as its scene's ``stop_at_rest`` and ``rest_hold``, so it
stops at the first frame that meets it (t_end is a cap). A run not at rest by then is
continued from its checkpoint (``--restart``) by EXTEND seconds, at
most MAX_EXTENSIONS times; one still moving after that is reported "not at rest" and left
out of the statistics (no bed is judged while still moving).  The last frame of a run at
rest is analysed with pardem.analysis.bed (bulk and global packing fraction,
coordination), one image per bed is rendered (OVITO; skipped with a note when it cannot
start), and docs/packing.md gets the table (mean +- standard error over the seeds), the
Fig. 8 counterpart plot docs/packing.png, the images docs/packing/<bed>.png, a discussion
of the seed's two claims computed from the numbers, and the study's total wall time.

Overrides for reduced or quick studies: --count N and --box-width W (the box becomes
W x W, the insertion region its whole cross-section, tall enough that the grains fill
INSERT_FILL of it), --t-end T.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[2]
BEDS_FOLDER = Path(__file__).resolve().parent
MPIRUN = REPO / "scripts" / "mpirun"
DEFAULT_SEEDS = (11, 23, 37)
INSERT_FILL = 0.2  # fraction of the insertion region the grains fill (pardem check refuses > 0.25)
INSERT_FLOOR_GAP = 0.001  # insertion region starts this far above the floor [m]

FAMILY_ORDER = ("sphere", "superquadric", "poly-superquadric", "multi-superquadric")
FAMILY_COLOURS = {"sphere": "0.4", "superquadric": "tab:blue", "poly-superquadric": "tab:green",
                  "multi-superquadric": "tab:red"}


# ----------------------------------------------------------------------------- scenes


def toml_value(value: Any) -> str:
    """One TOML value; dicts become one-line inline tables (TOML 1.0 needs them on one line)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{key} = {toml_value(item)}" for key, item in value.items()) + " }"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def toml_document(document: dict[str, Any]) -> str:
    """A scene document (as tomllib reads it) written back as TOML text."""
    lines: list[str] = []

    def table(header: str, body: dict[str, Any]) -> None:
        lines.append(header)
        lines.extend(f"{key} = {toml_value(item)}" for key, item in body.items())
        lines.append("")

    for key, value in document.items():
        if isinstance(value, dict) and value and all(isinstance(item, dict) for item in value.values()):
            for name, body in value.items():  # [shapes.NAME], [materials.NAME]
                table(f'[{key}."{name}"]', body)
        elif isinstance(value, dict):
            table(f"[{key}]", value)
        elif isinstance(value, list) and value and all(isinstance(item, dict) for item in value):
            for body in value:  # [[insert]], [[walls]], [[particles]], [[interactions]]
                table(f"[[{key}]]", body)
        else:
            lines.insert(0, f"{key} = {toml_value(value)}")
    return "\n".join(lines)


@dataclass(frozen=True)
class Overrides:
    count: int | None = None
    box_width: float | None = None  # [m]
    t_end: float | None = None  # [s]

    def describe(self) -> str:
        parts = []
        if self.count is not None:
            parts.append(f"{self.count} grains per bed")
        if self.box_width is not None:
            parts.append(f"a {self.box_width * 1e3:g} x {self.box_width * 1e3:g} mm box")
        if self.t_end is not None:
            parts.append(f"t_end = {self.t_end:g} s")
        return ", ".join(parts)


def shape_size(document: dict[str, Any], shape_name: str) -> tuple[float, float]:
    """(volume [m^3], bounding radius [m]) of one shape of the document."""
    from pardem.scene import parse_scene

    # Only the shape tables: the rest of the document may be mid-edit.
    shapes_only = {key: document[key] for key in ("simulation", "materials", "shapes") if key in document}
    scene = parse_scene(toml_document(shapes_only), file="<bed>")
    shape = scene.shapes[shape_name].shape
    return float(shape.volume), float(shape.bounding_radius)


def bed_document(scene_path: Path, seed: int, overrides: Overrides) -> dict[str, Any]:
    """The bed scene with the given [[insert]] seed and overrides applied."""
    document = tomllib.loads(scene_path.read_text())
    insert = document["insert"][0]
    insert["seed"] = seed
    if overrides.t_end is not None:
        document["simulation"].pop("steps", None)
        document["simulation"]["t_end"] = overrides.t_end
    if overrides.count is not None:
        insert["count"] = overrides.count
    if overrides.count is not None or overrides.box_width is not None:
        box = document["container"]["box"]
        if overrides.box_width is not None:
            centre = [(box[0][k] + box[1][k]) / 2 for k in range(2)]
            for k in range(2):
                box[0][k] = centre[k] - overrides.box_width / 2
                box[1][k] = centre[k] + overrides.box_width / 2
        # Region: the box's cross-section, tall enough that the grains fill INSERT_FILL of the
        # space their centres can take (the region shrunk by the bounding radius, which matters
        # in narrow boxes); the open box reaches the region's top.
        volume, radius = shape_size(document, insert["shape"])
        reachable = (box[1][0] - box[0][0] - 2 * radius) * (box[1][1] - box[0][1] - 2 * radius)
        if reachable <= 0:
            raise SystemExit(f"study.py: a {overrides.box_width} m box is narrower than the grain of {scene_path.name}")
        height = insert["count"] * volume / (INSERT_FILL * reachable) + 2 * radius
        floor = box[0][2]
        insert["region"] = [[box[0][0], box[0][1], floor + INSERT_FLOOR_GAP],
                            [box[1][0], box[1][1], floor + INSERT_FLOOR_GAP + height]]
        box[1][2] = floor + 2 * INSERT_FLOOR_GAP + height  # the region must lie inside the box
    return document


# ----------------------------------------------------------------------------- runs


@dataclass(frozen=True)
class RestCriterion:
    threshold: float = 1e-6  # x m g d_eq of the mean body
    hold: float = 0.06  # simulated seconds the energy must stay below it
    extend: float = 0.2  # simulated seconds added per extension
    max_extensions: int = 3

    def describe(self) -> str:
        return (f"kinetic energy per particle (translational + rotational) below {self.threshold:g} m g d_eq "
                f"of the mean body in every frame of the last {self.hold:g} s of simulated time; a run "
                f"not at rest is continued from its checkpoint by {self.extend:g} s, at most "
                f"{self.max_extensions} times, and left out when still moving")


@dataclass
class RunResult:
    bed: str
    seed: int
    at_rest: bool
    simulated_time: float  # [s]
    wall_time: float  # [s], the runs (and extensions) on the ranks
    relative_kinetic: float  # last frame, / m g d_eq
    output: Path
    analysis: Any = None  # pardem.analysis.bed.BedAnalysis of the last frame


def run_pardem(scene_file: Path, output: Path, ranks: int, restart: Path | None) -> float:
    """Run one scene on ``ranks`` ranks; the wall time [s]. A failed run raises with its log."""
    command = [str(MPIRUN), "-n", str(ranks), sys.executable, "-m", "pardem", "-q", "run",
               str(scene_file), "--out", str(output)]
    if restart is not None:
        command += ["--restart", str(restart)]
    # Compile the kernels on one process first: ranks compiling the same kernels at once
    # race on the Numba cache (slurm/pardem-env.sh does the same).
    subprocess.run([sys.executable, "-m", "pardem", "-q", "check", "--compile", str(scene_file)],
                   cwd=REPO, capture_output=True, text=True, check=True)
    # A launcher started from a process that initialised MPI (a singleton, e.g. under
    # pytest) inherits its OMPI_/PMIX_ variables and then fails: start mpirun clean.
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    started = time.perf_counter()
    completed = subprocess.run(command, cwd=REPO, capture_output=True, text=True, env=clean)
    wall = time.perf_counter() - started
    if completed.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed with exit {completed.returncode}:\n"
                           f"{completed.stdout[-2000:]}{completed.stderr[-2000:]}")
    return wall


def held_at_rest(times: np.ndarray, relative: np.ndarray, criterion: RestCriterion) -> bool:
    """The criterion at the last frame, by the rule the runs stop on (pardem.analysis.rest)."""
    from pardem.analysis.rest import RestMonitor

    monitor = RestMonitor(criterion.threshold, criterion.hold)
    for t, value in zip(times, relative):
        monitor.update(float(t), float(value))
    return len(times) > 0 and monitor.at_rest(float(times[-1]))


def run_bed(scene_path: Path, seed: int, overrides: Overrides, criterion: RestCriterion, ranks: int,
            work: Path, margin: float, reuse: bool = False) -> RunResult:
    """One bed and seed: run, extend until at rest (or give up), analyse the last frame.
    reuse: take a finished run recorded in `work` (its <bed>-seed<seed>.json) instead of
    running it again."""
    from pardem.analysis.bed import analyze_bed, bed_from_output, relative_kinetic_history
    from pardem.io.paths import checkpoint_path_for
    from pardem.io.reader import open_output

    bed = scene_path.stem
    document = bed_document(scene_path, seed, overrides)
    simulation = document["simulation"]
    # The run stops itself once the criterion holds (pardem.analysis.rest, the same rule).
    simulation["stop_at_rest"] = criterion.threshold
    simulation["rest_hold"] = criterion.hold
    # Extensions restart from the checkpoint written at the run's end.
    simulation["checkpoint_every"] = simulation.get("checkpoint_every") or simulation.get("t_end", 1.0)
    if criterion.extend < criterion.hold:
        raise ValueError("an extension must span the holding time (--extend >= --hold)")
    t_end = float(simulation["t_end"])
    scene_file = work / f"{bed}-seed{seed}.toml"
    record = work / f"{bed}-seed{seed}.json"  # the finished run, for --reuse
    if reuse and record.exists():
        done = json.loads(record.read_text())
        output, wall = work / done["output"], float(done["wall_time"])
        times, relative = relative_kinetic_history(output)
    else:
        scene_file.write_text(toml_document(document))
        output = work / f"{bed}-seed{seed}.h5"
        wall = run_pardem(scene_file, output, ranks, restart=None)
        times, relative = relative_kinetic_history(output)
        extensions = 0
        while not held_at_rest(times, relative, criterion) and extensions < criterion.max_extensions:
            extensions += 1
            t_end += criterion.extend
            simulation["t_end"] = t_end
            scene_file.write_text(toml_document(document))
            restart = checkpoint_path_for(str(output))
            output = work / f"{bed}-seed{seed}-ext{extensions}.h5"
            wall += run_pardem(scene_file, output, ranks, restart=Path(restart))
            times, relative = relative_kinetic_history(output)
        record.write_text(json.dumps({"output": output.name, "wall_time": wall}))
    result = RunResult(bed, seed, held_at_rest(times, relative, criterion), float(times[-1]), wall,
                       float(relative[-1]), output)
    if result.at_rest:
        with open_output(output) as out:
            result.analysis = analyze_bed(bed_from_output(out, out.frames[-1]), margin_diameters=margin)
    return result


def render_bed(output: Path, image: Path) -> str | None:
    """Render the last frame to ``image``; None, or the reason it could not be drawn."""
    from pardem.analysis.render import RendererUnavailable, render_bodies
    from pardem.io.reader import open_output
    from pardem.scene import parse_scene

    with open_output(output) as out:
        rows = out.frame(out.frames[-1])
        scene = parse_scene(out.attrs["scene"], file=str(output))
    try:
        render_bodies([spec.shape for spec in scene.shapes.values()], rows["shape"], rows["position"],
                      rows["orientation"], image, size=(800, 600))
    except RendererUnavailable as exc:
        return str(exc)
    return None


# ----------------------------------------------------------------------------- statistics


@dataclass
class BedSummary:
    bed: str
    family: str
    parameters: str
    rolling_friction: float = 0.0  # mu_r of the grain-grain and grain-wall pairs (Eq. 18)
    runs: list[RunResult] = field(default_factory=list)
    image: str | None = None
    image_note: str | None = None

    @property
    def at_rest(self) -> list[RunResult]:
        return [run for run in self.runs if run.at_rest]

    def statistic(self, name: str) -> tuple[float, float]:
        """(mean, standard error) of an analysis attribute over the runs at rest."""
        values = np.array([getattr(run.analysis, name) for run in self.at_rest], dtype=np.float64)
        values = values[np.isfinite(values)]
        if len(values) == 0:
            return math.nan, math.nan
        error = float(np.std(values, ddof=1) / math.sqrt(len(values))) if len(values) > 1 else math.nan
        return float(np.mean(values)), error


def describe_shape(document: dict[str, Any]) -> tuple[str, str]:
    """(family, parameters) of a bed's one shape, from its scene table."""
    shape = next(iter(document["shapes"].values()))
    kind = shape["kind"]

    def ratio(axes: list[float]) -> str:
        return ":".join(f"{value / axes[0]:.3g}" for value in axes)

    if kind == "superquadric":
        axes, blockiness = shape["semi_axes"], shape["blockiness"]
        family = "sphere" if len(set(axes)) == 1 and blockiness == [2.0, 2.0] else "superquadric"
        return family, f"a:b:c = {ratio(axes)}, n1 = {blockiness[0]:g}, n2 = {blockiness[1]:g}"
    if kind == "poly-superquadric":
        plus, minus, blockiness = shape["semi_axes_plus"], shape["semi_axes_minus"], shape["blockiness"]
        return kind, (f"r+ = {plus}, r- = {minus}, n1 = {blockiness[0]:g}, n2 = {blockiness[1]:g}")
    return kind, f"{len(shape['elements'])} elements (concave union)"


def rolling_friction_of(document: dict[str, Any]) -> float:
    """The largest mu_r a bed's [[interactions]] give (pardem's default is 0)."""
    return max((float(entry.get("rolling_friction", 0.0)) for entry in document.get("interactions", [])),
               default=0.0)


def formatted(mean: float, error: float, digits: int = 3) -> str:
    if not math.isfinite(mean):
        return "n/a"
    if not math.isfinite(error):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {error:.{digits}f}"


def family_mean(summaries: list[BedSummary], families: tuple[str, ...], name: str) -> tuple[float, float]:
    """Mean over the runs at rest of the given families, with the standard error of the mean of bed means."""
    means = [summary.statistic(name)[0] for summary in summaries if summary.family in families]
    means = [value for value in means if math.isfinite(value)]
    if not means:
        return math.nan, math.nan
    error = float(np.std(means, ddof=1) / math.sqrt(len(means))) if len(means) > 1 else math.nan
    return float(np.mean(means)), error


def compare(label_a: str, a: tuple[float, float], label_b: str, b: tuple[float, float], claim: str) -> str:
    """A sentence on whether a < b (the claim) from two (mean, error) pairs, judged at 2 combined errors."""
    if not (math.isfinite(a[0]) and math.isfinite(b[0])):
        return f"{claim}: cannot be judged (no bed at rest in one of the groups)."
    difference = b[0] - a[0]
    spread = math.hypot(a[1] if math.isfinite(a[1]) else 0.0, b[1] if math.isfinite(b[1]) else 0.0)
    verdict = ("holds" if difference > 2 * spread else
               "is contradicted" if difference < -2 * spread else "is not resolved (within 2 standard errors)")
    spread_text = f" ± {spread:.3f}" if spread > 0 else " (no error estimate: one value)"
    return (f"{claim} {verdict}: {label_a} {a[0]:.3f} against {label_b} {b[0]:.3f}, "
            f"difference {difference:+.3f}{spread_text}.")


# ----------------------------------------------------------------------------- report


def write_plot(summaries: list[BedSummary], path: Path) -> None:
    """The Fig. 8 counterpart: bulk and global packing fraction per bed, error bars = standard error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(9, 4.5))
    positions = np.arange(len(summaries))
    for offset, name, marker, label in ((-0.12, "bulk_fraction", "o", "bulk"),
                                        (0.12, "global_fraction", "s", "global")):
        for index, summary in enumerate(summaries):
            mean, error = summary.statistic(name)
            if math.isfinite(mean):
                axes.errorbar(index + offset, mean, yerr=error if math.isfinite(error) else None, fmt=marker,
                              color=FAMILY_COLOURS[summary.family], mfc="white" if label == "global" else None,
                              capsize=3)
        axes.plot([], [], marker, color="k", mfc="white" if label == "global" else None, ls="none", label=label)
    for family in FAMILY_ORDER:
        if any(summary.family == family for summary in summaries):
            axes.plot([], [], "s", color=FAMILY_COLOURS[family], ls="none", label=family)
    axes.set_xticks(positions, [summary.bed for summary in summaries], rotation=30, ha="right")
    axes.set_ylabel("packing fraction")
    axes.set_title("Packing fraction by grain shape (mean ± standard error over seeds)")
    axes.grid(axis="y", alpha=0.3)
    axes.legend(fontsize=8, ncol=2)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def write_report(summaries: list[BedSummary], docs: Path, label: str, overrides: Overrides,
                 criterion: RestCriterion, seeds: list[int], ranks: int, total_wall: float, margin: float) -> Path:
    rows = []
    for summary in summaries:
        rest = summary.at_rest
        bulk = summary.statistic("bulk_fraction")
        global_ = summary.statistic("global_fraction")
        coordination = summary.statistic("coordination")
        bulk_coordination = summary.statistic("bulk_coordination")
        walls = [run.wall_time for run in summary.runs]
        settle = max((run.simulated_time for run in summary.runs), default=math.nan)
        rows.append(f"| {summary.bed} | {summary.family} | {summary.parameters} | {formatted(*bulk)} | "
                    f"{formatted(*global_)} | {formatted(*coordination, digits=2)} | "
                    f"{formatted(*bulk_coordination, digits=2)} | {len(rest)}/{len(summary.runs)} | "
                    f"{settle:.2f} | {np.mean(walls):.0f} |")
    convex = family_mean(summaries, ("sphere", "superquadric", "poly-superquadric"), "bulk_fraction")
    concave = family_mean(summaries, ("multi-superquadric",), "bulk_fraction")
    symmetric = family_mean(summaries, ("superquadric",), "bulk_fraction")
    asymmetric = family_mean(summaries, ("poly-superquadric",), "bulk_fraction")
    by_name = {summary.bed: summary for summary in summaries}
    pair = ""
    if "asymmetric-block" in by_name and "rounded-cube" in by_name:
        pair = ("\n- Like for like (the seed's Fig. 5a against 5b grain, both n = 4): " + compare(
            "rounded-cube", by_name["rounded-cube"].statistic("bulk_fraction"), "asymmetric-block",
            by_name["asymmetric-block"].statistic("bulk_fraction"),
            "asymmetric-block denser than rounded-cube"))
    if "egg" in by_name and "ellipsoid" in by_name:
        pair += ("\n- Like for like at n = 2 (an egg against the ellipsoid of the same length): " + compare(
            "ellipsoid", by_name["ellipsoid"].statistic("bulk_fraction"), "egg",
            by_name["egg"].statistic("bulk_fraction"), "egg denser than ellipsoid"))
    not_rest = [f"{run.bed} seed {run.seed} (E_k = {run.relative_kinetic:.2g} m g d_eq at t = "
                f"{run.simulated_time:.2f} s)" for summary in summaries for run in summary.runs if not run.at_rest]
    rolling = sorted({summary.rolling_friction for summary in summaries})
    rolling_text = ", ".join(f"{value:g}" for value in rolling)
    images = [f"![{summary.bed}](packing/{summary.image})" for summary in summaries if summary.image]
    notes = sorted({summary.image_note for summary in summaries if summary.image_note})
    reduced = f"**{label}**: {overrides.describe()}." if overrides.describe() else f"**{label}**."
    text = f"""# Packing study (issue 7)

{reduced} Produced by `{shlex.join(['python', 'runs/beds/study.py'] + sys.argv[1:])}`; every
number below is computed by that run. Beds: the scenes in `runs/beds/` (Table 1 material,
d_eq = 5 mm, poured from rest into an open box), seeds {', '.join(map(str, seeds))}, {ranks} ranks.

**Total wall time of the study: {total_wall:.0f} s ({total_wall / 60:.1f} min)** on this machine
(2 cores), runs, rest checks, analysis and images included.

Rest criterion: {criterion.describe()}.
{'Runs not at rest (left out): ' + '; '.join(not_rest) + '.' if not_rest else 'Every run reached rest.'}

Definitions (`pardem analyze`): bulk fraction in the box {margin:g} d_eq away from the walls, floor
and free surface (median column top); global fraction = particle volume / (floor area x highest
body top); coordination = 2 contacts / particles (all particles; "bulk" = those centred in the
bulk box). ± is the standard error of the mean over the seeds at rest (none shown for one seed).

| bed | family | parameters | bulk fraction | global fraction | coordination | bulk coordination | at rest | at rest by (s), latest seed | wall time per run (s) |
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

![packing fraction by shape](packing.png)

The counterpart of the seed's Fig. 8: filled markers bulk, open markers global packing
fraction, coloured by family, error bars the standard error over seeds.

## The seed's two claims, from these numbers

Family means of the bulk packing fraction (mean of the bed means, ± standard error over beds):

- Claim 1, concave multi-superquadric beds pack looser than convex ones: {compare(
        "multi-superquadric", concave, "convex (sphere, superquadric, poly-superquadric)", convex,
        "convex beds denser than concave")}
- Claim 2, asymmetric poly-superquadric beds pack denser than symmetric superquadric ones: {compare(
        "symmetric superquadric", symmetric, "poly-superquadric", asymmetric,
        "poly-superquadric beds denser than superquadric")}{pair}

A claim "holds" here only when the difference exceeds twice the combined standard error.
The family means mix very different grains (aspect ratio and blockiness move the packing
fraction as much as the family does), so the like-for-like pair is the sharper test of
claim 2. {"Beds this small have few grains in the bulk box, so the wall and free-surface layers weigh on the global fraction more than in the seed's 1500-grain beds." if overrides.describe() else ""}

## Rolling friction

The beds' rolling friction (seed Eq. 18, a torque mu_r R* |F_n| against the relative
rotation): mu_r = {rolling_text}. Table 1 of the seed gives no value. With mu_r = 0 a grain
balanced on one curved contact (on the floor, against a wall, or on one neighbour at the free
surface) rocks like a rocking chair. Rolling without slip keeps the contact point at rest, so
neither the normal nor the tangential damping takes energy from the rocking. A handful of
such grains then keep a bed above the rest criterion for good. docs/full-size/pairs/packing.md
has mu_r = 0 beds for comparison.

## Bed images

Last frame of the first seed of each bed (OVITO, Tachyon).
{chr(10).join(notes) if notes else ''}

{chr(10).join(images)}
"""
    path = docs / "packing.md"
    path.write_text(text)
    return path


# ----------------------------------------------------------------------------- main


def parse_arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--beds", nargs="*", help="bed names (scene stems in runs/beds; default: all)")
    parser.add_argument("--seeds", type=int, default=len(DEFAULT_SEEDS), help="how many seeds per bed")
    parser.add_argument("--count", type=int, help="grains per bed instead of the scene's")
    parser.add_argument("--box-width", type=float, help="box side [m] instead of the scene's")
    parser.add_argument("--t-end", type=float, help="simulated time [s] of the first run")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--rest-threshold", type=float, default=RestCriterion.threshold,
                        help="kinetic energy per particle at rest, in m g d_eq")
    parser.add_argument("--hold", type=float, default=RestCriterion.hold, help="simulated seconds held at rest")
    parser.add_argument("--extend", type=float, default=RestCriterion.extend, help="seconds per extension")
    parser.add_argument("--max-extensions", type=int, default=RestCriterion.max_extensions)
    parser.add_argument("--margin", type=float, default=2.0, help="bulk-region margin in d_eq")
    parser.add_argument("--docs", type=Path, default=REPO / "docs", help="folder for packing.md and images")
    parser.add_argument("--label", default=None, help="title of the study in packing.md")
    parser.add_argument("--no-render", action="store_true", help="skip the bed images")
    parser.add_argument("--keep", type=Path, help="keep the runs' files in this folder")
    parser.add_argument("--reuse", action="store_true",
                        help="with --keep: take the runs already finished there instead of rerunning them")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    started = time.perf_counter()
    args = parse_arguments(argv)
    if args.reuse and args.keep is None:
        print("study.py: --reuse needs --keep FOLDER (where the finished runs are)", file=sys.stderr)
        return 2
    sys.path.insert(0, str(REPO / "src"))  # runnable without installing pardem
    scenes = sorted(BEDS_FOLDER.glob("*.toml"))
    if args.beds:
        scenes = [BEDS_FOLDER / f"{name}.toml" for name in args.beds]
        missing = [str(path) for path in scenes if not path.is_file()]
        if missing:
            raise SystemExit(f"study.py: no bed scene {', '.join(missing)}")
    seeds = list(DEFAULT_SEEDS[: args.seeds]) + [101 + 13 * k for k in range(max(0, args.seeds - len(DEFAULT_SEEDS)))]
    overrides = Overrides(args.count, args.box_width, args.t_end)
    criterion = RestCriterion(args.rest_threshold, args.hold, args.extend, args.max_extensions)
    reduced = overrides.count is not None or overrides.box_width is not None or overrides.t_end is not None
    label = args.label or ("Reduced study" if reduced else "Full study")
    args.docs.mkdir(parents=True, exist_ok=True)
    images = args.docs / "packing"
    work = args.keep or Path(tempfile.mkdtemp(prefix="pardem-beds-"))
    work.mkdir(parents=True, exist_ok=True)
    summaries = []
    try:
        for scene_path in scenes:
            document = tomllib.loads(scene_path.read_text())
            family, parameters = describe_shape(document)
            summary = BedSummary(scene_path.stem, family, parameters, rolling_friction_of(document))
            for seed in seeds:
                result = run_bed(scene_path, seed, overrides, criterion, args.ranks, work, args.margin,
                                 args.reuse)
                summary.runs.append(result)
                state = (f"bulk {result.analysis.bulk_fraction:.4f} global {result.analysis.global_fraction:.4f} "
                         f"Z {result.analysis.coordination:.2f}" if result.at_rest else "NOT AT REST")
                print(f"{summary.bed} seed {seed}: t = {result.simulated_time:.2f} s, E_k "
                      f"{result.relative_kinetic:.2g} m g d_eq, {state}, {result.wall_time:.0f} s", flush=True)
            if not args.no_render:
                images.mkdir(exist_ok=True)
                image = images / f"{summary.bed}.png"
                summary.image_note = render_bed(summary.runs[0].output, image)
                summary.image = image.name if summary.image_note is None else None
            summaries.append(summary)
            # Rewritten after every bed, so a study cut short still leaves what completed.
            complete = len(summaries) == len(scenes)
            write_plot(summaries, args.docs / "packing.png")
            path = write_report(summaries, args.docs, label if complete else
                                f"{label}, partial ({len(summaries)} of {len(scenes)} beds done)",
                                overrides, criterion, seeds, args.ranks, time.perf_counter() - started,
                                args.margin)
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)
    print(f"study.py: wrote {path} in {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
