"""The registry of every command output the docs show (``scripts/docs_outputs.py`` runs it).

An :class:`Entry` is one file ``docs/outputs/NAME.txt``: the steps a page shows (each a
shell command, printed as ``$ command`` above its output, so a page cannot show a command
other than the one that ran), the fixtures and hidden commands that prepare its scratch
folder, the excerpt each step keeps (``docs_excerpt``: selectors by content, ``...`` where
lines are cut), the exit code each step must give, and whether it is fast enough for the
suite (``tests/test_docs_outputs.py``). A :class:`Fixture` is a folder built once per run
and copied into each entry that names it.

To add an output: add an entry here, run ``python scripts/docs_outputs.py --only NAME``,
include ``outputs/NAME.txt`` in a page's code fence, and read the page's prose against it.
"""

from __future__ import annotations

from dataclasses import dataclass

from docs_excerpt import Line, Selector, Span

#: The terminal width of every output: the widest a Material code block shows without
#: scrolling sideways at any window from 1000 px up (measured in Chromium screenshots of the
#: built site: 80 columns fit at a 1220 px window, the narrowest with both sidebars).
WIDTH = 80


@dataclass(frozen=True)
class Step:
    """One shell command and what of its output the page keeps (nothing given: all of it)."""

    command: str
    keep: tuple[Selector | str, ...] = ()
    exit: int = 0
    prompt: bool = True


@dataclass(frozen=True)
class Fixture:
    """A folder made by shell commands (after copying in its own fixtures), built once per run.

    ``cache`` keeps it across runs in ``tests/.cache/docs_outputs/`` (keyed by its commands
    and the pycolmap version), as the suite keeps its workspaces: for a workspace built from
    a capture's images, which takes minutes. A cached fixture's outputs are not reused.
    """

    commands: tuple[str, ...]
    fixtures: tuple[str, ...] = ()
    data: tuple[str, ...] = ()
    timeout: float = 1800.0
    width: int = WIDTH
    exits: tuple[int, ...] = (0,)
    cache: bool = False


@dataclass(frozen=True)
class Entry:
    """One output file: its steps, its setup, its width; ``fast`` ones run in the suite.

    With ``reuse``, a step whose command one of the entry's fixtures ran (a long sweep)
    shows that run's output instead of running again; the fixture must run it at the
    entry's width, in the state the entry starts from.
    """

    name: str
    steps: tuple[Step, ...]
    fixtures: tuple[str, ...] = ()
    prepare: tuple[str, ...] = ()
    fast: bool = False
    data: tuple[str, ...] = ()
    width: int = WIDTH
    timeout: float = 1800.0
    reuse: bool = False


#: The headline of every finding of a check panel, and the panel's sections.
FINDINGS = r"^(Completeness|Internal consistency|External accuracy|3D points|Products|warnings):|^$"
#: The end of a check: the panel's last rule, what was written, the verdict line.
CHECK_END = Span(r"^╰", None)
#: A check panel from its title to its warnings.
PANEL = Span(r"^╭─ CHECK", r"^warnings:")


def finding(name: str) -> Span:
    """One finding of a check panel: its headline and its lines."""
    return Span(f"^{name}:", FINDINGS)


def headline(name: str) -> Line:
    """A finding's headline in a check panel (not its warnings, which start with its name too)."""
    return Line(f"^{name}: (PASS|FAIL|UNVERIFIED|WARNING)")


def title() -> Span:
    """A check panel's title and its summary line(s), up to the first blank line."""
    return Span(r"^╭─ CHECK", r"^$")


#: Three deliveries of the sample for the batch: as it is, one camera's GNSS tag 3.8 km off, a cut model file.
DELIVERIES = """\
SAMPLE=$(python -c 'import colmap_holdout.sample as s; print(s.sample_workspace())')
mkdir deliveries
for f in flight01 flight02 flight03; do cp -r "$SAMPLE" deliveries/$f; done
head -c 1000 "$SAMPLE/sparse/0/points3D.bin" > deliveries/flight03/sparse/0/points3D.bin
python - <<'EOF'
import sqlite3, numpy as np
db = sqlite3.connect("deliveries/flight02/database.db")
pid, blob = db.execute("SELECT pose_prior_id, position FROM pose_priors JOIN images"
                       " ON corr_data_id = image_id WHERE name = 'DJI_0030.JPG'").fetchone()
lat_lon_alt = np.frombuffer(blob, dtype="<f8").copy()
lat_lon_alt[1] += 0.05  # 0.05 degrees east: 3.8 km
db.execute("UPDATE pose_priors SET position = ? WHERE pose_prior_id = ?",
           (lat_lon_alt.tobytes(), pid))
db.commit()
EOF"""

SURFACE = ("python scripts/synthetic_surface.py {name} \\\n"
           "    --centre 46.84266,-91.99400 --height {height} --crs EPSG:32615")
IMAGES = "../shared/data/brighton_beach/images"

#: The paper walkthrough's copy of the sample: the commands write beside their input workspace.
BRIGHTON = """\
SAMPLE=$(python -c 'import colmap_holdout.sample as s; print(s.sample_workspace())')
cp -r "$SAMPLE" brighton"""
TEMPLE_BUILD = "python scripts/build_workspace.py ../shared/data/temple_ring/images temple"
#: seneca80 mapped cheaply (80 images at 1000 px, 2048 features): about 20 minutes on two cores, so cached.
SENECA_BUILD = ("python scripts/build_workspace.py ../shared/data/seneca80/images seneca80 \\\n"
                "    --max-image-size 1000 --max-features 2048")
D1 = "colmap-holdout sweep brighton --mode sparsity --levels 1,2,3 -o d1"
TEMPLE_D1 = ("colmap-holdout sweep temple --mode sparsity --levels 1,2,3 \\\n"
             "    --reference ../shared/data/temple_ring/ground_truth/colmap_text --capture temple_ring -o temple_d1")
D2 = "colmap-holdout sweep brighton --mode corruption -o d2"
TEMPLE_VARIANTS = ("colmap-holdout sweep ../shared/data/temple_ring --mode variants \\\n"
                   "    --reference ../shared/data/temple_ring/ground_truth/colmap_text -o temple_ring_variants")
BRIGHTON_VARIANTS = ("colmap-holdout sweep ../shared/data/brighton_beach --mode variants --max-image-size 1600 \\\n"
                     "    -o brighton_beach_variants")
SENECA_VARIANTS = "colmap-holdout sweep ../shared/data/seneca80 --mode variants --workers 2 -o seneca80_variants"
VARIANT_TABLES = "temple_ring_variants/sweep.csv brighton_beach_variants/sweep.csv"
REMAP_BRIGHTON = "colmap-holdout remap brighton --train-only --repeat 2 --threads 1 -o brighton_v2"
#: The illustrative (typed-in, not measured) sweep tables of the stats and plot pages.
TABLES = """\
cat > helen.csv <<'EOF'
level,n_models,n_registered,confidence,median_rot_err_deg,error_m,reproj_error_px,mean_track_length
1,1,176,1.00,0.0081,0.33,0.71,5.9
2,1,88,1.00,0.0094,0.41,0.69,5.1
3,1,59,1.00,0.0102,0.38,0.66,4.8
4,1,44,1.00,0.0120,0.52,0.64,4.4
5,1,36,1.00,0.0111,0.61,0.63,4.1
6,1,30,1.00,0.0135,0.47,0.60,3.9
7,1,26,1.00,0.0152,0.70,0.58,3.6
8,1,22,1.00,0.0141,0.88,0.57,3.4
EOF
cat > tuniu.csv <<'EOF'
level,n_models,n_registered,confidence,median_rot_err_deg,error_m,reproj_error_px,mean_track_length
1,1,160,1.00,0.0102,1.48,0.74,6.1
2,1,80,1.00,0.0121,2.10,0.71,5.4
3,1,54,0.97,0.0150,3.95,0.69,4.9
4,1,40,1.00,0.0133,6.20,0.66,4.6
5,1,32,1.00,0.0171,4.40,0.64,4.2
6,1,27,0.89,0.0240,20.87,0.60,3.7
7,1,23,1.00,0.0190,11.30,0.59,3.5
8,2,17,0.67,0.0450,15.60,0.55,3.0
9,1,16,,,,0.52,2.8
EOF
cat > bellus.csv <<'EOF'
level,n_models,n_registered,confidence,median_rot_err_deg,error_m,reproj_error_px,mean_track_length
1,1,105,1.00,0.0210,3.19,0.80,5.2
2,1,53,1.00,0.0190,2.40,0.78,4.7
3,1,35,1.00,0.0250,1.90,0.76,4.3
4,1,27,1.00,0.0170,2.70,0.73,4.0
5,1,21,1.00,0.0300,1.13,0.71,3.8
6,1,18,1.00,0.0280,1.60,0.69,3.5
EOF"""
#: The confidence signal of holdout_stats.json, first two captures, rounded to 4 digits.
STATS_JSON = """\
python - <<'EOF'
import json
signals = json.load(open("holdout_stats.json"))["signals"]
confidence = next(s for s in signals if s["signal"] == "confidence")
confidence["captures"] = confidence["captures"][:2]
rounded = json.loads(json.dumps(confidence), parse_float=lambda x: round(float(x), 4))
print(json.dumps(rounded, indent=1))
EOF"""
#: The ranking table of stats needs this many.
STATS_WIDTH = 96
#: The sweep tables' twelve columns need this many.
SWEEP_WIDTH = 132

#: A copy of the sample with the pose prior of DJI_0035.JPG moved 0.09 degrees north (10 km).
PLANT = """\
python - <<'EOF'
import shutil, sqlite3, struct
from colmap_holdout.sample import sample_workspace
shutil.copytree(sample_workspace(), "planted")
db = sqlite3.connect("planted/database.db")
pid, blob = db.execute("SELECT pose_prior_id, position FROM pose_priors JOIN images"
                       " ON corr_data_id = image_id WHERE name = 'DJI_0035.JPG'").fetchone()
lat, lon, alt = struct.unpack("<3d", blob)
db.execute("UPDATE pose_priors SET position = ? WHERE pose_prior_id = ?",
           (struct.pack("<3d", lat + 0.09, lon, alt), pid))
db.commit()
EOF"""

#: A survey file edited by a few lines of Python: every line's X, Y, Z moved where ``pick`` says.
MOVE = """\
python - <<'EOF'
lines = open("gcp_list.txt").read().splitlines()
out = [lines[0]]
for line in lines[1:]:
    x, y, z, *rest = line.split()
    {move}
    out.append(" ".join([repr(float(x) + dx), repr(float(y) + dy), z, *rest]))
open("{target}", "w").write("\\n".join(out) + "\\n")
EOF"""
#: cp04 surveyed 3 m east of where it is: a control point that disagrees with the others.
MOVE_CP04 = MOVE.format(move='dx, dy = (3.0, 0.0) if rest[-1] == "cp04" else (0.0, 0.0)',
                        target="gcp_list_shifted.txt")
#: Every point surveyed 1 m north of where it is: a georeferencing error.
MOVE_NORTH = MOVE.format(move="dx, dy = 0.0, 1.0", target="gcp_list_north.txt")
#: Bad survey files made from a good one.
BAD_GCPS = """\
sed '1s/.*/WGS84 UTM 13N/' gcp_list.txt > zone.txt      # the wrong UTM zone
sed '1s/.*/EPSG:32615+5703/' gcp_list.txt > geoid.txt   # NAVD88 heights
awk 'NR > 1 {t = $1; $1 = $2; $2 = t} {print}' gcp_list.txt > swapped.txt
tail -n +2 gcp_list.txt > headless.txt                  # no CRS header"""
SHAPES = "python scripts/planted_shapes.py shapes"
#: The head of a command's JSON record, without its long lists.
RECORD = """\
python - <<'EOF'
import json
record = json.load(open("{file}"))
for key in ("command", "inputs", "parameters", "status"):
    print(f"{{key}}: {{json.dumps(record[key])}}")
print("summary:", json.dumps({{key: value for key, value in record["summary"].items()
                               if not isinstance(value, (list, dict))}}))
EOF"""
#: The stability figures of a remap.
STABILITY = """\
python - <<'EOF'
import json
summary = json.load(open("{folder}/holdout_stability.json"))["summary"]
for key in ("n_shared", "n_reregistered", "median_rot_err_deg",
            "median_centre_residual", "confidence"):
    print(f"{{key}}: {{summary[key]}}")
EOF"""
#: brighton_beach and temple_ring side by side after remap --train-only --repeat 2.
REMAP_TABLE = """\
python - <<'EOF'
import json
def shown(value):
    if isinstance(value, list):
        return " ".join(name.split(".")[0] for name in value)
    return f"{value:.4g}" if isinstance(value, float) else str(value)
runs = [json.load(open(f"{name}_v2/holdout_stability.json"))["summary"]
        for name in ("brighton", "temple")]
print(f"{'':28} {'brighton_beach':>24} {'temple_ring':>26}")
for key in ("held_out", "n_shared", "n_reregistered", "median_rot_err_deg",
            "p90_rot_err_deg", "median_centre_residual", "median_centre_residual_rel",
            "confidence", "floor_median_rot_err_deg", "floor_median_centre_residual"):
    print(f"{key:28} {shown(runs[0][key]):>24} {shown(runs[1][key]):>26}")
EOF"""
#: The match-graph figures of two graph records.
GRAPH_FIELDS = """\
python - <<'EOF'
import json
graphs = [json.load(open(name))["summary"]
          for name in ("temple_graph.json", "temple_graph100.json")]
print(f"{'':26} {'all pairs':>12} {'>= 100 inliers':>16}")
for key in ("n_images", "n_pairs", "density", "fiedler_value", "n_components",
            "n_articulation_points", "n_bridges", "median_inliers_per_pair",
            "mean_inliers_per_pair", "median_degree"):
    print(f"{key:26} {graphs[0][key]:>12.4g} {graphs[1][key]:>16.4g}")
EOF"""
#: A bare model: the sample's sparse/ without its database.
BARE = """\
SAMPLE=$(python -c 'import colmap_holdout.sample as s; print(s.sample_workspace())')
mkdir bare && cp -r "$SAMPLE/sparse" bare/"""
#: holdout_score.json with its view rows last, one per line.
SCORE_JSON = """\
python - <<'EOF'
import json
document = json.load(open("holdout_score.json"))
views = document.pop("views")
rows = ",\\n".join("    " + json.dumps(view) for view in views)
head = json.dumps(document, indent=2)[:-2]
print(head + ',\\n  "views": [\\n' + rows + "\\n  ]\\n}")
EOF"""
#: The first 8 temple_ring views and three variants: rich, lean, and one too starved to align.
STARVED = """\
mkdir -p temple8/images
for f in $(ls ../shared/data/temple_ring/images/*.png | head -8); do
    ln -s "$(realpath "$f")" temple8/images/
done
cat > starved.toml <<'EOF'
[[variants]]
name = "rich"
max_num_features = 512

[[variants]]
name = "lean"
max_num_features = 512
pairing = "sequential"
overlap = 2

[[variants]]
name = "starved"
max_num_features = 96
pairing = "sequential"
overlap = 1
EOF"""
#: The JSON's inputs block.
INPUTS = """\
python - <<'EOF'
import json
print(json.dumps(json.load(open("{file}"))["inputs"], indent=1))
EOF"""
#: Two variant files with mistakes.
BAD_VARIANTS = """\
printf '[[variants]]\\nname = "wide"\\nmax_features = 4096\\n' > bad.toml
printf '[[variants]]\\nname = "loose"\\nmax_ratio = 1.2\\n' > bad2.toml"""
#: The report's table of the GCP checkpoints as delivered, as the page writes it.
REPORT_TABLE = """\
python - <<'EOF'
page = open("report.html").read()
table = page[page.index('<h3 id="survey_gcp_delivered">'):]
end = table.index("</table>", table.index("</table>") + 1) + len("</table>")
print(table[:end].replace("</tr>", "</tr>\\n").replace("</thead>", "</thead>\\n"))
EOF"""
#: The survey data in the align summary of a check, and one image's row.
SURVEY_FIELDS = """\
python - <<'EOF'
import json
align = json.load(open("holdout_check.json"))["align"]
for key in ("survey_data_units", "gsd_median_m", "gsd_p10_m", "gsd_p90_m",
            "tie_points_min", "tie_points_median", "tie_points_max",
            "mean_track_length", "n_weakly_tied", "area_covered_m2", "overlap_median",
            "overlap_ge5_share", "orientation_bias_deg", "orientation_heading_bias_deg",
            "orientation_n_bias", "orientation_error_after_bias_median_deg",
            "n_orientation_outliers", "orientation_outliers"):
    print(f"{key}: {align['summary'][key]}")
row = next(row for row in align["images"] if row["name"] == "DJI_0024.JPG")
print("DJI_0024.JPG:")
for key, value in row.items():
    if key.startswith(("gsd", "tie", "reproj_median", "weakly", "overlap",
                       "low_overlap", "orientation", "gimbal")):
        print(f"  {key}: {value}")
EOF"""
#: The 3D-points finding of a check: its lines and warnings.
POINTS_FINDING = """\
python - <<'EOF'
import json
findings = json.load(open("holdout_check.json"))["findings"]
finding = next(f for f in findings if f["finding"] == "points_3d")
print("\\n".join(finding["lines"]))
print("warnings:", *finding["warnings"], sep="\\n  ")
EOF"""
#: A reference surface's figures in holdout_align.json.
SURFACE_FIELDS = """\
python - <<'EOF'
import json
summary = json.load(open("holdout_align.json"))["summary"]
for key in ("surface_n", "surface_n_uncovered", "surface_dz_median_m"):
    print(f"{key}: {summary[key]}")
EOF"""

FIXTURES: dict[str, Fixture] = {
    "gcps": Fixture(("python scripts/sample_checkpoints.py gcp_list.txt",)),
    "control": Fixture(("python scripts/sample_checkpoints.py gcp_list.txt --without-gnss sample_nognss "
                        "--utm-delivery delivery_utm",)),
    "deliveries": Fixture((DELIVERIES,)),
    "brighton": Fixture((BRIGHTON,)),
    "d1": Fixture((D1,), fixtures=("brighton",), width=SWEEP_WIDTH),
    "temple": Fixture((TEMPLE_BUILD,), data=("temple_ring/images",), width=SWEEP_WIDTH),
    "seneca80": Fixture((SENECA_BUILD,), data=("seneca80/images",), cache=True),
    "temple_d1": Fixture((TEMPLE_D1,), fixtures=("temple",), width=SWEEP_WIDTH),
    "d2": Fixture((D2,), fixtures=("brighton",), width=SWEEP_WIDTH),
    "planted": Fixture((PLANT,)),
    "georef": Fixture(("python scripts/sample_georeferenced.py georef",)),
    "shapes": Fixture((SHAPES,)),
    "temple_variants": Fixture((TEMPLE_VARIANTS,), data=("temple_ring/images",), width=SWEEP_WIDTH, cache=True),
    "brighton_variants": Fixture((BRIGHTON_VARIANTS,), data=("brighton_beach/images",), width=SWEEP_WIDTH,
                                 cache=True),
    "seneca_variants": Fixture((SENECA_VARIANTS,), data=("seneca80/images",), width=SWEEP_WIDTH, cache=True,
                               timeout=4 * 3600.0),
    "tables": Fixture((TABLES,)),
    "remap_v2": Fixture((REMAP_BRIGHTON,
                         "colmap-holdout remap temple --train-only --repeat 2 --threads 1 -o temple_v2"),
                        fixtures=("brighton", "temple"), width=WIDTH),
    "survey": Fixture(("python scripts/sample_survey_points.py shots.csv --products products",)),
    "odm": Fixture(("python scripts/sample_odm_project.py odm_project",
                    "python scripts/sample_odm_project.py odm_shifted --shift-north 1e-4")),
}

#: What an ODM project's check read, and the survey-control fields of its align document.
ODM_GCP_SUMMARY = """\
python - <<'EOF'
import json
document = json.load(open("odm_gcp.json"))
print(json.dumps(document["inputs"], indent=1))
summary = document["align"]["summary"]
for key in ("gcp_reference", "gcp_in_sample", "n_control", "n_checkpoints",
            "checkpoint_rmse_m", "checkpoint_reason", "control_rmse_m"):
    print(f"{key}: {summary[key]}")
EOF"""

#: The mixed batch of the ODM walkthrough: the two projects (the first with its own gcp_list.txt) and a COLMAP copy.
MIXED = """\
SAMPLE=$(python -c 'import colmap_holdout.sample as s; print(s.sample_workspace())')
mkdir mixed && cp -r odm_project odm_shifted mixed/
cp gcp_list.txt mixed/odm_project/
cp -r "$SAMPLE" mixed/colmap_flight"""

ENTRIES: tuple[Entry, ...] = (
    # docs/elevation.md and the walkthrough's step "Check the heights at surveyed points"
    Entry("elevation_sample_points", (Step("python scripts/sample_survey_points.py shots.csv --products products"),
                                      Step("head -4 shots.csv"))),
    Entry("elevation_check_sample", (Step("colmap-holdout check --sample --checkpoints shots.csv", keep=(
        Span("^elevation at surveyed points", "^inputs:"), Line("checkpoints: "), title(), finding("3D points"),
        CHECK_END)),), fixtures=("survey",)),
    Entry("elevation_check_raised", (Step("python scripts/sample_survey_points.py raised.csv --raise 1"),
                                     Step("colmap-holdout check --sample --checkpoints raised.csv --tolerance 0.5",
                                          exit=1, keep=(Span("^elevation at surveyed points", "rtk03"),
                                                        Span("^frame:", "^inputs:"), title(), finding("3D points"),
                                                        CHECK_END))), fixtures=("survey",)),
    Entry("elevation_headerless", (Step("python scripts/sample_survey_points.py shots.txt --headerless"),
                                   Step("head -2 shots.txt"),
                                   Step("colmap-holdout check --sample --checkpoints shots.txt", exit=2))),
    Entry("elevation_navd88", (Step("sed '1s/.*/EPSG:32615+5703/' shots.csv > navd88.csv"),
                               Step("colmap-holdout check --sample --checkpoints navd88.csv", exit=2)),
          fixtures=("survey",)),
    Entry("elevation_products", (Step("colmap-holdout elevation products/dsm.tif products/cloud.laz \\\n"
                                      "    products/cloud_f32.ply --product-crs EPSG:32615 --checkpoints shots.csv \\\n"
                                      "    --vertical-tolerance 0.1", exit=5, keep=(
        Span("^elevation at surveyed points: dsm.tif", "rtk03"), Span("^frame: WGS 84", "^elevation at"),
        Line("^elevation at surveyed points: cloud.laz"), Line("^NVA over"), Line("^warning"),
        Span("^╭─ ELEVATION", None))),
        Step("head -4 holdout_elevation.csv"),
        Step(RECORD.format(file="holdout_elevation.json"), prompt=False)), fixtures=("survey",)),
    Entry("elevation_odm_untested", (Step("colmap-holdout check odm_project", exit=5, keep=(
        title(), finding("Products"), CHECK_END)),), fixtures=("odm", "survey"),
        prepare=("mkdir odm_project/odm_dem && cp products/dsm.tif odm_project/odm_dem/",)),
    # README.md (its block between <!-- docs_outputs: readme_check_sample --> and <!-- /docs_outputs -->)
    Entry("readme_check_sample", (Step("colmap-holdout check --sample", exit=5, keep=(
        title(), headline("Completeness"), headline("Internal consistency"), headline("External accuracy"),
        finding("3D points"), CHECK_END)),)),
    # docs/walkthroughs/colmap-delivery.md
    Entry("check_sample", (Step("colmap-holdout check --sample", exit=5, keep=(PANEL, CHECK_END)),)),
    Entry("align_sample", (Step("colmap-holdout align --sample", keep=(
        Span("^absolute accuracy", "in-sample robust RMSE"), "^│ GNSS sigma", "^│ consensus inlier",
        "^│ CV out-of-sample RMSE / median", Span("^┏", "DJI_0020"), "DJI_0030", Line("DJI_0035", after=1),
        Span("^3D points: the depth scale", "k 0.9"), "^│ focal_tolerance_gnss", "^│ camera GNSS optimum",
        "^│ focal_tolerance \\(combined", "^│ depth_uncertainty", "^wrote ")),)),
    Entry("sample_checkpoints", (Step("python scripts/sample_checkpoints.py gcp_list.txt"),
                                 Step("head -3 gcp_list.txt")), fast=True),
    Entry("align_sample_gcps", (Step("colmap-holdout align --sample --gcps gcp_list.txt \\\n"
                                     "    --checkpoint-accuracy 0.02,0.03", keep=(
        Span("^ground-control points", "cp03"), Line("cp24", after=1),
        Span("^survey statistics: GCP checkpoints", "^survey statistics: cameras"),
        Line("^note: GCP errors"), Line("^note: the camera GNSS is consumer"),
        Span("GCP reference: ", "^GSD:"), "^wrote ")),), fixtures=("gcps",), width=96),
    Entry("check_sample_gcps", (Step("colmap-holdout check --sample --gcps gcp_list.txt", keep=(
        title(), finding("3D points"), Line("External accuracy: the camera GNSS is consumer"), CHECK_END)),),
        fixtures=("gcps",)),
    Entry("report_sample_gcps", (Step("colmap-holdout report --sample --gcps gcp_list.txt \\\n"
                                      "    --output sample_report.html"),), fixtures=("gcps",)),
    Entry("sample_checkpoints_control", (Step("python scripts/sample_checkpoints.py gcp_list.txt \\\n"
                                              "    --without-gnss sample_nognss --utm-delivery delivery_utm"),),
          fast=True),
    Entry("check_nognss_checkpoints", (Step("colmap-holdout check sample_nognss --gcps gcp_list.txt \\\n"
                                            "    --checkpoints cp00,cp05,cp10,cp15,cp20 --tolerance 0.5", keep=(
        title(), finding("External accuracy"), finding("3D points"), "Completeness: GCP\\(s\\) in cells",
        CHECK_END)),), fixtures=("control",)),
    Entry("check_utm_delivered", (Step("colmap-holdout check delivery_utm --model-frame EPSG:32615 \\\n"
                                       "    --gcps gcp_list.txt --tolerance 0.5", exit=5, keep=(
        title(), Span("^Completeness:", "^GSD:"), finding("External accuracy"), finding("3D points"),
        CHECK_END)),), fixtures=("control",)),
    Entry("surface_flat160", (Step(SURFACE.format(name="flat160.tif", height=160)),
                              Step("colmap-holdout check --sample --reference-surface flat160.tif", exit=1,
                                   keep=(title(), Span("^3D points:", "^the images fix"), CHECK_END)))),
    Entry("surface_ground", (Step(SURFACE.format(name="ground.tif", height=152.55)),
                             Step("colmap-holdout check --sample --reference-surface ground.tif", exit=1,
                                  keep=(Span("^3D points:", "^the images fix"),)),
                             Step("colmap-holdout check --sample --reference-surface ground.tif --tolerance 1.5",
                                  keep=(Span(r"^╭─ CHECK", "^$"), Span("^3D points:", "^tolerance:"))))),
    Entry("batch_deliveries", (Step(DELIVERIES, prompt=False),), fast=True),
    Entry("batch_loop", (Step('for w in deliveries/*/; do\n'
                              '    colmap-holdout check "$w" -q --no-depth-profile; echo "$w exit $?"\n'
                              'done'),), fixtures=("deliveries",)),
    Entry("batch_workers", (Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv", exit=1),),
          fixtures=("deliveries",), width=132),
    Entry("batch_csv", (Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv -q", exit=1),
                        Step("cat summary.csv")), fixtures=("deliveries",)),
    Entry("batch_csv_header", (Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv -q", exit=1),
                               Step("head -1 summary.csv | tr , ' ' | fold -s -w 80")), fixtures=("deliveries",)),
    Entry("batch_rerun", (Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv -q", exit=1,
                               prompt=True),
                          Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv \\\n"
                               "    --force --skip-done -q", exit=1),
                          Step("cut -d, -f1,3,20 summary.csv")), fixtures=("deliveries",)),
    Entry("check_sample_3gsd", (Step(f"colmap-holdout check --sample --image_path {IMAGES} \\\n"
                                     "    --tolerance 3gsd", exit=1, keep=(
        PANEL, Line("Completeness: 18.1%"), Line("External accuracy: DJI_0024"), Line("3D points: barometric"),
        CHECK_END)),), data=("brighton_beach/images",)),
    Entry("report_sample_images", (Step(f"colmap-holdout report --sample --image_path {IMAGES} \\\n"
                                        "    --output survey_report.html"),), data=("brighton_beach/images",)),

    # docs/walkthroughs/opendronemap.md
    Entry("odm_projects", (Step("python scripts/sample_odm_project.py odm_project"),
                           Step("python scripts/sample_odm_project.py odm_shifted --shift-north 1e-4"),
                           Step("ls odm_project/opensfm")), fast=True),
    Entry("check_odm", (Step("colmap-holdout check odm_project", exit=5, keep=(
        Span("^survey statistics", "^┌"), PANEL, CHECK_END)),), fixtures=("odm",)),
    Entry("check_odm_shifted", (Step("colmap-holdout check odm_shifted", exit=1, keep=(
        title(), finding("External accuracy"), CHECK_END)),), fixtures=("odm",)),
    Entry("check_odm_gcp", (Step("cp gcp_list.txt odm_project/ && colmap-holdout check odm_project \\\n"
                                 "    --output odm_gcp.json", exit=5, keep=(title(), finding("3D points"), CHECK_END)),
                            Step(ODM_GCP_SUMMARY)),
          fixtures=("odm", "gcps")),
    Entry("check_odm_checkpoints", (Step("python scripts/sample_checkpoints.py checkpoints.txt --count 5 --seed 4 "
                                         "--unnamed"),
                                    Step("colmap-holdout check odm_project --checkpoints checkpoints.txt \\\n"
                                         "    --output odm_cp.json", keep=(
                                        title(), finding("External accuracy"), finding("3D points"), CHECK_END))),
          fixtures=("odm", "gcps"), prepare=("cp gcp_list.txt odm_project/",)),
    Entry("mixed_batch_setup", (Step(MIXED, prompt=False),), fast=True),
    Entry("mixed_batch", (Step("colmap-holdout check 'mixed/*' --workers 2 --summary mixed.csv", exit=1),
                          Step("cut -d, -f1-7,13,23-25 mixed.csv")),
          fixtures=("odm", "gcps"), prepare=(MIXED,), width=132),
    Entry("check_berlin", (Step("cp -r ../shared/data/opensfm_berlin berlin && colmap-holdout check berlin", exit=1,
                                keep=(PANEL, CHECK_END)),), data=("opensfm_berlin",)),

    # docs/walkthroughs/paper.md
    Entry("paper_setup", (Step(BRIGHTON, prompt=False),), fast=True),
    Entry("paper_degrade", (Step("colmap-holdout subsample brighton --every 2 -o brighton_k2", keep=(
        Span("^subsample", "^│ rows: cameras"), "^wrote ")),
                            Step("colmap-holdout corrupt brighton --fraction 0.5 --seed 0 -o brighton_f05")),
          fixtures=("brighton",), fast=True),
    Entry("paper_remap", (Step("colmap-holdout remap brighton_f05 --no-structure-less-fallback --threads 1 \\\n"
                               "    -o brighton_f05_fast", keep=(Span("^remap", "^│ shared with"), "^wrote ")),
                          Step("colmap-holdout score brighton_f05_fast", exit=3, keep=(
                              Span("^╭─ NO SCORE", "^only 2 held-out"), Span("^wrote ", None)))),
          fixtures=("brighton",),
          prepare=("colmap-holdout corrupt brighton --fraction 0.5 --seed 0 -o brighton_f05 -q",)),
    Entry("paper_d1", (Step(D1),), fixtures=("d1",), reuse=True, width=SWEEP_WIDTH),
    Entry("paper_temple_d1", (Step(TEMPLE_BUILD), Step(TEMPLE_D1)), fixtures=("temple_d1",), reuse=True,
          width=SWEEP_WIDTH),
    Entry("paper_d2", (Step(D2),), fixtures=("d2",), reuse=True, width=SWEEP_WIDTH),
    Entry("paper_seeds", (Step("colmap-holdout sweep brighton --mode seeds --levels 0..9 -o seeds"),),
          fixtures=("brighton",), width=SWEEP_WIDTH),
    Entry("paper_stats_clash", (Step("colmap-holdout stats d2/sweep.csv temple_d1/sweep.csv d1/sweep.csv",
                                     exit=2),),
          fixtures=("d1", "d2", "temple_d1")),
    Entry("paper_stats", (Step("colmap-holdout stats d1/sweep.csv temple_d1/sweep.csv"),),
          fixtures=("d1", "temple_d1")),
    Entry("paper_plot", (Step("colmap-holdout plot d1/sweep.csv temple_d1/sweep.csv -o figs_d1"),),
          fixtures=("d1", "temple_d1")),

    # docs/align.md
    Entry("align_planted", (Step(PLANT), Step("colmap-holdout align planted", keep=(
        Span("^absolute accuracy", "^images: in-sample"), Span("^┏", "DJI_0020"), Line("DJI_0023"),
        Line("DJI_0028"), Line("DJI_0035", after=1), Line("^note: 1 outlier"), Span("^╭─ EXTERNAL CHECK", None))))),
    Entry("shapes_scenes", (Step(SHAPES),), fast=True),
    Entry("check_shapes_drift", (Step("colmap-holdout check shapes/drift --gnss shapes/drift/gnss.csv \\\n"
                                      "    --gnss-accuracy 1 --tolerance 2", exit=1,
                                      keep=(Span("^External accuracy:", "^tolerance:"),)),), fixtures=("shapes",)),
    Entry("align_shapes_delay", (Step("colmap-holdout align shapes/delay --gnss shapes/delay/gnss.csv \\\n"
                                      "    --gnss-accuracy 3", keep=(
        Span("^╭─ EXTERNAL CHECK", "^cross-validation"), Span("^residual shapes", "^the paper's"),
        Line("the GNSS tags lag"))),), fixtures=("shapes",)),
    Entry("align_shapes_dome", (Step("colmap-holdout align shapes/dome --gnss shapes/dome/gnss.csv \\\n"
                                     "    --gnss-accuracy 1", keep=(
        Span("^residual shapes", "^the paper's"), Line("the block is dome-shaped"))),), fixtures=("shapes",)),
    Entry("align_sample_shapes", (Step("colmap-holdout align --sample", keep=(
        Span("^residual shapes", "^the paper's"),)),)),
    Entry("align_sample_images_shapes", (Step(f"colmap-holdout align --sample --image_path {IMAGES}", keep=(
        Span("^residual shapes", "^the paper's"),)),), data=("brighton_beach/images",)),
    Entry("align_seneca80", (Step(SENECA_BUILD), Step("colmap-holdout align seneca80 \\\n"
                                                      "    --image_path ../shared/data/seneca80/images", keep=(
        Span("^absolute accuracy", "^│ in-sample RMSE horizontal"), Span("^╭─ EXTERNAL CHECK", "^the paper's"),
        Line("the GNSS tags"), Line("the block is dome-shaped"), "^wrote ")),),
        fixtures=("seneca80",), reuse=True),
    Entry("align_control", (Step("head -2 gcp_list.txt"),
                            Step("colmap-holdout align sample_nognss --gcps gcp_list.txt --no-depth-profile", keep=(
                                Span("GCP reference: ", "^$"),)),
                            Step("colmap-holdout align sample_nognss --gcps gcp_list.txt \\\n"
                                 "    --checkpoints cp00,cp05,cp10,cp15,cp20 --no-depth-profile", keep=(
                                Span("GCP reference: ", "^$"),))), fixtures=("control",)),
    Entry("align_bad_gcps", (Step(BAD_GCPS, prompt=False),
                             Step("colmap-holdout align --sample --gcps gcp_list.txt --checkpoints cp00,cp99", exit=2),
                             Step("colmap-holdout align --sample --gcps gcp_list.txt --checkpoints headless.txt",
                                  exit=2),
                             Step("colmap-holdout align --sample --gcps zone.txt", exit=2),
                             Step("colmap-holdout align --sample --gcps geoid.txt", exit=2),
                             Step("colmap-holdout align sample_nognss --gcps swapped.txt", exit=2)),
          fixtures=("control",)),
    Entry("georef_copies", (Step("python scripts/sample_georeferenced.py georef"),), fast=True),
    Entry("align_georef_ecef", (Step("colmap-holdout align georef/ecef --model-frame ecef", keep=(
        Span("^absolute accuracy", "^│ images with GNSS"), Span("^│ as delivered: frame", "^└"),
        Span("^images as delivered", "DJI_0021"), Span("^╭─ EXTERNAL CHECK", "^GNSS \\(pose_priors\\)"))),),
        fixtures=("georef",)),
    Entry("align_georef_shifted", (Step("colmap-holdout align georef/shifted --model-frame ecef", keep=(
        Span("^│ as delivered: frame", "^└"), Span("^images as delivered", "DJI_0021"),
        Span("^survey statistics: cameras against GNSS, as delivered", "^╭─ EXTERNAL CHECK"))),),
        fixtures=("georef",)),
    Entry("align_georef_bad_frames", (Step("colmap-holdout align --sample --model-frame ecef", exit=2),
                                      Step("colmap-holdout align georef/ecef --model-frame EPSG:32615", exit=2),
                                      Step("colmap-holdout align georef/enu --model-frame enu:-33.9,151.2,20", exit=2),
                                      Step("colmap-holdout align georef/scaled --model-frame ecef", exit=2)),
          fixtures=("georef",)),
    Entry("align_sample_images", (Step(f"colmap-holdout align --sample --image_path {IMAGES}", keep=(
        Span("^absolute accuracy", "^images: in-sample"), Span("^╭─ EXTERNAL CHECK", None))),),
        data=("brighton_beach/images",)),
    Entry("align_sample_exif", (Step(f"colmap-holdout align --sample --image_path {IMAGES} \\\n"
                                     "    --gnss-source exif", keep=(
        Span("^absolute accuracy", "^│ in-sample robust"), "^│ out-of-sample RMSE", "^│ CV out-of-sample RMSE / median",
        Span("^╭─ EXTERNAL CHECK", "^the RMSE includes"))),), data=("brighton_beach/images",)),
    Entry("align_temple_reference", (Step("colmap-holdout align temple \\\n"
                                          "    --reference ../shared/data/temple_ring/ground_truth/colmap_text", keep=(
        Span("^absolute accuracy", None),)),), fixtures=("temple",)),
    # docs/check.md
    Entry("check_sample_full", (Step("colmap-holdout check --sample", exit=5),)),
    Entry("check_sample_tolerances", (Step("colmap-holdout check --sample --tolerance 12", keep=(title(), CHECK_END)),
                                      Step("colmap-holdout check --sample --tolerance 0.45", exit=1, keep=(
                                          title(), headline("External accuracy"), headline("Internal consistency"),
                                          CHECK_END)),
                                      Step("colmap-holdout check --sample --fraction 0.3 --no-depth-profile", exit=5,
                                           keep=(Span("^Internal consistency:", "^tolerance:"),
                                                 Line("^hold-out split GNSS RMSE"),
                                                 Line("^GNSS cross-validation RMSE over")))),),
    Entry("check_planted", (Step("colmap-holdout check planted --tolerance 10", exit=1,
                                 keep=(PANEL, CHECK_END)),), fixtures=("planted",)),
    Entry("check_georef_fitted", (Step("colmap-holdout check georef/shifted --tolerance 1", exit=5,
                                       keep=(title(), finding("External accuracy"), CHECK_END)),),
          fixtures=("georef",)),
    Entry("check_georef_delivered", (Step("colmap-holdout check georef/shifted --tolerance 1 --model-frame ecef",
                                          exit=1, keep=(Span("^survey statistics: cameras against GNSS, as delivered",
                                                             "^╭─ CHECK"), title(), finding("External accuracy"),
                                                        CHECK_END)),), fixtures=("georef",)),
    Entry("check_acceptance", (Step("colmap-holdout check delivery_utm --model-frame EPSG:32615 \\\n"
                                    "    --gcps gcp_list.txt --tolerance 0.5 --no-depth-profile", exit=5,
                                    keep=(title(), finding("External accuracy"), finding("3D points"), CHECK_END)),
                               Step(MOVE_NORTH),
                               Step("colmap-holdout check delivery_utm --model-frame EPSG:32615 \\\n"
                                    "    --gcps gcp_list_north.txt --tolerance 0.5 --no-depth-profile", exit=1,
                                    keep=(title(), headline("External accuracy"), headline("3D points"), CHECK_END))),
          fixtures=("control",)),
    Entry("check_control_outlier", (Step(MOVE_CP04),
                                    Step("colmap-holdout check sample_nognss --gcps gcp_list_shifted.txt \\\n"
                                         "    --tolerance 0.5 --no-depth-profile", exit=1,
                                         keep=(title(), finding("External accuracy"), CHECK_END))),
          fixtures=("control",)),
    Entry("check_temple", (Step("colmap-holdout check temple", exit=5, keep=(PANEL, CHECK_END)),),
          fixtures=("temple",)),
    # docs/index.md
    Entry("score_sample", (Step("colmap-holdout score --sample"),), fast=True),
    Entry("worked_example", (Step("python scripts/worked_example.py"),), fast=True),
    # docs/score.md
    Entry("score_json", (Step("colmap-holdout score --sample -q"), Step(SCORE_JSON)), fast=True),
    Entry("score_temple", (Step("colmap-holdout score temple"),), fixtures=("temple",)),
    Entry("score_no_score", (Step('colmap-holdout score --sample --tau 50; echo "exit $?"', keep=(
        Span("^held-out views", None),)),), fast=True),
    # docs/report.md
    Entry("report_sample", (Step("colmap-holdout report --sample"),)),
    Entry("report_georef", (Step("colmap-holdout report georef/shifted --tolerance 1 --model-frame ecef \\\n"
                                 "    --gcps gcp_list.txt --checkpoint-accuracy 0.02,0.03 --output report.html"),
                            Step(REPORT_TABLE)), fixtures=("georef", "gcps")),
    # docs/points.md
    Entry("points_sample_images", (Step(f"colmap-holdout align --sample --image_path {IMAGES}", keep=(
        Span("^3D points: the depth scale", "^╭─ EXTERNAL CHECK"),)),), data=("brighton_beach/images",)),
    Entry("points_check_sample", (Step("colmap-holdout check --sample", exit=5, keep=(
        title(), finding("External accuracy"), finding("3D points"), Line("^3D points: focal drift"), CHECK_END)),
                                   Step("colmap-holdout check --sample --gnss-accuracy 0.435", exit=5, keep=(
                                       headline("3D points"),)))),
    Entry("points_baro", (Step(f"colmap-holdout check --sample --image_path {IMAGES} -q", exit=5),
                          Step(POINTS_FINDING)), data=("brighton_beach/images",)),
    # docs/survey_data.md
    Entry("survey_data_sample", (Step(f"colmap-holdout check --sample --image_path {IMAGES} \\\n"
                                      "    --no-depth-profile --tolerance 3gsd", exit=1, keep=(
        title(), finding("Completeness"), Span("^External accuracy:", "^GNSS cross-validation"),
        Line("^orientation against the gimbal record"), Line("^Completeness: 18"), Line("^External accuracy: DJI"),
        CHECK_END)), Step(SURVEY_FIELDS)), data=("brighton_beach/images",)),
    # docs/surfaces.md
    Entry("surface_align", (Step(SURFACE.format(name="flat160.tif", height=160)),
                            Step("colmap-holdout align --sample --reference-surface flat160.tif", keep=(
                                Span("^│ reference surface", "^│ dz p5"), Line("^│ dz p5"),
                                Span("^survey statistics: 3D points against the reference surface", "^┌"),
                                Line("^warning: 3D points against the reference surface"),
                                Line("^note: reference surface"), Line("^reference surface \\(dem")))),),
    Entry("surface_small", (Step(SURFACE.format(name="small.laz", height=160) + " --size 60 --cell 0.5"),
                            Step("colmap-holdout align --sample --reference-surface small.laz -q"),
                            Step(SURFACE_FIELDS))),
    Entry("surface_navd88", (Step("colmap-holdout align --sample --reference-surface flat160.tif \\\n"
                                  "    --surface-crs EPSG:32615+5703 --no-depth-profile", keep=(
                                      Line("^note: reference surface: PROJ"),)),),
          prepare=(SURFACE.format(name="flat160.tif", height=160),)),
    # docs/results.md
    Entry("results_sweep_brighton_variants", (Step(BRIGHTON_VARIANTS),), fixtures=("brighton_variants",), reuse=True,
          width=SWEEP_WIDTH),
    Entry("results_sweep_seneca_variants", (Step(SENECA_VARIANTS),), fixtures=("seneca_variants",), reuse=True,
          width=SWEEP_WIDTH),
    Entry("results_stats_variants_error", (Step(f"colmap-holdout stats {VARIANT_TABLES} \\\n"
                                                "    seneca80_variants/sweep.csv --truth error_m"),),
          fixtures=("temple_variants", "brighton_variants", "seneca_variants"), width=STATS_WIDTH),
    Entry("results_stats_variants", (Step(f"colmap-holdout stats {VARIANT_TABLES} \\\n"
                                          "    seneca80_variants/sweep.csv"),),
          fixtures=("temple_variants", "brighton_variants", "seneca_variants"), width=STATS_WIDTH),
    # docs/subsample.md
    Entry("help_subsample", (Step("colmap-holdout subsample --help"),), fast=True),
    Entry("subsample_brighton", (Step("colmap-holdout subsample brighton --every 2 -o brighton_every2"),
                                 Step("sha256sum -c brighton.sha256"),
                                 Step(RECORD.format(file="brighton_every2/holdout_subsample.json"))),
          fixtures=("brighton",), prepare=("sha256sum brighton/database.db > brighton.sha256",), fast=True),
    Entry("subsample_bad", (Step('colmap-holdout subsample brighton --every 0 -o x; echo "exit $?"'),
                            Step('colmap-holdout subsample brighton --every 2 -o brighton_every2; echo "exit $?"')),
          fixtures=("brighton",), prepare=("colmap-holdout subsample brighton --every 2 -o brighton_every2 -q",),
          fast=True),
    # docs/corrupt.md
    Entry("help_corrupt", (Step("colmap-holdout corrupt --help"),), fast=True),
    Entry("corrupt_brighton", (Step("colmap-holdout corrupt brighton --fraction 0.5 --seed 1 -o brighton_f05"),
                               Step(RECORD.format(file="brighton_f05/holdout_corrupt.json"))),
          fixtures=("brighton",), fast=True),
    Entry("corrupt_temple", (Step("colmap-holdout subsample temple --every 2 -o temple_every2 -q"),
                             Step("colmap-holdout corrupt temple_every2 --fraction 0.8 --seed 1 \\\n"
                                  "    -o temple_every2_f08 -q"),
                             Step("colmap-holdout remap temple_every2_f08 --no-structure-less-fallback --threads 1 \\\n"
                                  "    -o temple_every2_f08_mapped"),
                             Step('colmap-holdout score temple_every2_f08_mapped; echo "exit $?"')),
          fixtures=("temple",)),
    Entry("corrupt_temple_nominal", (Step("colmap-holdout remap temple_every2_f08 --input_path temple/sparse/0 \\\n"
                                          "    --no-structure-less-fallback --threads 1 -o temple_f08_vs_nominal"),),
          fixtures=("temple",), prepare=("colmap-holdout subsample temple --every 2 -o temple_every2 -q",
                                         "colmap-holdout corrupt temple_every2 --fraction 0.8 --seed 1 "
                                         "-o temple_every2_f08 -q")),
    Entry("corrupt_bad", (Step('colmap-holdout corrupt brighton --fraction 1.5 -o x; echo "exit $?"'),),
          fixtures=("brighton",), fast=True),
    # docs/remap.md
    Entry("help_remap", (Step("colmap-holdout remap --help"),), fast=True),
    Entry("remap_v2_brighton", (Step(REMAP_BRIGHTON),),
          fixtures=("remap_v2",), reuse=True),
    Entry("remap_v2_table", (Step(REMAP_TABLE),), fixtures=("remap_v2",)),
    Entry("remap_other", (Step("colmap-holdout remap brighton --threads 1 -o brighton_full -q"),
                          Step(STABILITY.format(folder="brighton_full")),
                          Step("colmap-holdout remap brighton --mapper global --threads 1 -o brighton_global -q"),
                          Step(STABILITY.format(folder="brighton_global"))), fixtures=("brighton",)),
    Entry("remap_bad", (Step("colmap-holdout remap brighton --repeat 1 -o x", exit=2),
                        Step("colmap-holdout remap brighton_every2 --train-only -o x", exit=2)),
          fixtures=("brighton",), prepare=("colmap-holdout subsample brighton --every 2 -o brighton_every2 -q",),
          fast=True),
    # docs/graph.md
    Entry("graph_brighton", (Step("colmap-holdout graph brighton"),), fixtures=("brighton",), fast=True),
    Entry("graph_brighton_400", (Step("colmap-holdout graph brighton --min-inliers 400 --json - > graph400.json"),),
          fixtures=("brighton",), fast=True),
    Entry("graph_temple", (Step("colmap-holdout graph temple -q --json - > temple_graph.json"),
                           Step("colmap-holdout graph temple -q --min-inliers 100 --json - > temple_graph100.json"),
                           Step(GRAPH_FIELDS)),
          fixtures=("temple",)),
    # docs/sweep.md
    Entry("help_sweep", (Step("colmap-holdout sweep --help"),), fast=True),
    Entry("sweep_bad_variants", (Step(BAD_VARIANTS, prompt=False),
                                 Step("colmap-holdout sweep ../shared/data/temple_ring --mode variants "
                                      "--variants bad.toml -o out", exit=2),
                                 Step("colmap-holdout sweep ../shared/data/temple_ring --mode variants "
                                      "--variants bad2.toml -o out", exit=2)), data=("temple_ring/images",), fast=True),
    Entry("sweep_temple_variants", (Step(TEMPLE_VARIANTS),), fixtures=("temple_variants",), reuse=True,
          width=SWEEP_WIDTH),
    # docs/stats.md
    Entry("stats_tables", (Step(TABLES, prompt=False),), fast=True),
    Entry("stats_example", (Step("colmap-holdout stats helen.csv tuniu.csv bellus.csv --catastrophic 10"),
                            Step(STATS_JSON)), fixtures=("tables",), fast=True),
    Entry("stats_variants", (Step(f"colmap-holdout stats {VARIANT_TABLES}"),),
          fixtures=("temple_variants", "brighton_variants"), width=STATS_WIDTH),
    Entry("stats_starved", (Step(STARVED, prompt=False),
                            Step("colmap-holdout sweep temple8 --mode variants --variants starved.toml \\\n"
                                 "    --max-image-size 320 \\\n"
                                 "    --reference ../shared/data/temple_ring/ground_truth/colmap_text \\\n"
                                 "    --capture temple8 -o temple8_variants"),
                            Step("colmap-holdout stats temple8_variants/sweep.csv")),
          data=("temple_ring/images",), width=SWEEP_WIDTH),
    # docs/plot.md
    Entry("plot_example", (Step("colmap-holdout plot helen.csv tuniu.csv bellus.csv -o figures"),),
          fixtures=("tables",), fast=True),
    Entry("plot_variants", (Step("colmap-holdout plot temple_ring_variants/sweep.csv -o figs"),),
          fixtures=("temple_variants",)),
    # docs/opensfm.md
    Entry("opensfm_berlin", (Step("cp -r ../shared/data/opensfm_berlin berlin"),
                             Step("colmap-holdout score berlin", exit=3, keep=(
                                 Span("^┏", "^╭─"), Span("^╭─ NO SCORE", "^registration rate"), CHECK_END)),
                             Step("colmap-holdout align berlin", keep=(
                                 "^│ source", Span("^│ images with GNSS", "^│ in-sample RMSE horizontal"),
                                 "^│ scale", Span("^│ GNSS sigma", "^│ consensus inliers"),
                                 Span("^│ as delivered: frame", "^│ as delivered: RMSE horizontal"),
                                 "^│ as delivered: scale")),
                             Step("colmap-holdout check berlin", exit=1, keep=(
                                 title(), headline("Internal consistency"), headline("External accuracy"),
                                 Line("^GNSS RMSE as delivered"), Line("^as delivered: bias"), finding("3D points"),
                                 CHECK_END)),
                             Step(INPUTS.format(file="berlin/holdout_check.json"))), data=("opensfm_berlin",)),
    Entry("opensfm_projected", (Step("mv odm_project/opensfm/reconstruction.topocentric.json \\\n"
                                     "    odm_project/opensfm/reconstruction.json"),
                                Step("colmap-holdout check odm_project --no-depth-profile", exit=5,
                                     keep=(Line("model: odm_project"), Line("note: ODM project without"),))),
          fixtures=("odm",)),
    Entry("opensfm_no_database", (Step("colmap-holdout remap odm_project -o x", exit=2),), fixtures=("odm",)),
    # docs/delivery.md
    Entry("delivery_bare", (Step(BARE, prompt=False),
                            Step("colmap-holdout check bare --no-depth-profile", exit=5, keep=(
                                title(), headline("Completeness"), Line("^registration rate"),
                                headline("External accuracy"), headline("3D points"), CHECK_END))), fast=True),
    Entry("delivery_geoid", (Step("sed '1s/.*/EPSG:32615+5703/' gcp_list.txt > geoid.txt"),
                             Step("colmap-holdout align --sample --gcps geoid.txt", exit=2)),
          fixtures=("gcps",), fast=True),
)

