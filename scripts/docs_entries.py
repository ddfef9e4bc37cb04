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


def title() -> Span:
    """A check panel's title and its summary line(s), up to the first blank line."""
    return Span(r"^╭─ CHECK", r"^$")


#: Three deliveries of the sample for the batch: as it is, one camera's GNSS tag 3.8 km off, a cut model file.
DELIVERIES = """\
SAMPLE=$(python -c 'from colmap_holdout.sample import sample_workspace; print(sample_workspace())')
mkdir deliveries && for f in flight01 flight02 flight03; do cp -r "$SAMPLE" deliveries/$f; done
head -c 1000 "$SAMPLE/sparse/0/points3D.bin" > deliveries/flight03/sparse/0/points3D.bin
python - <<'EOF'
import sqlite3, numpy as np
db = sqlite3.connect("deliveries/flight02/database.db")
pid, blob = db.execute("SELECT pose_prior_id, position FROM pose_priors JOIN images "
                       "ON corr_data_id = image_id WHERE name = 'DJI_0030.JPG'").fetchone()
lat_lon_alt = np.frombuffer(blob, dtype="<f8").copy()
lat_lon_alt[1] += 0.05  # 0.05 degrees east: 3.8 km
db.execute("UPDATE pose_priors SET position = ? WHERE pose_prior_id = ?", (lat_lon_alt.tobytes(), pid))
db.commit()
EOF"""

SURFACE = ("python scripts/synthetic_surface.py {name} \\\n"
           "    --centre 46.84266,-91.99400 --height {height} --crs EPSG:32615")
IMAGES = "../shared/data/brighton_beach/images"

#: The paper walkthrough's copy of the sample: the commands write beside their input workspace.
BRIGHTON = """\
SAMPLE=$(python -c 'from colmap_holdout.sample import sample_workspace; print(sample_workspace())')
cp -r "$SAMPLE" brighton"""
TEMPLE_BUILD = "python scripts/build_workspace.py ../shared/data/temple_ring/images temple"
#: seneca80 mapped cheaply (80 images at 1000 px, 2048 features): about 20 minutes on two cores, so cached.
SENECA_BUILD = ("python scripts/build_workspace.py ../shared/data/seneca80/images seneca80 \\\n"
                "    --max-image-size 1000 --max-features 2048")
D1 = "colmap-holdout sweep brighton --mode sparsity --levels 1,2,3 -o d1"
TEMPLE_D1 = ("colmap-holdout sweep temple --mode sparsity --levels 1,2,3 \\\n"
             "    --reference ../shared/data/temple_ring/ground_truth/colmap_text --capture temple_ring -o temple_d1")
D2 = "colmap-holdout sweep brighton --mode corruption -o d2"
#: The sweep tables' twelve columns need this many.
SWEEP_WIDTH = 132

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
for key in ("gcp_reference", "gcp_in_sample", "n_control", "n_checkpoints", "checkpoint_rmse_m",
            "checkpoint_reason", "control_rmse_m"):
    print(f"{key}: {summary[key]}")
EOF"""

#: The mixed batch of the ODM walkthrough: the two projects (the first with its own gcp_list.txt) and a COLMAP copy.
MIXED = """\
SAMPLE=$(python -c 'from colmap_holdout.sample import sample_workspace; print(sample_workspace())')
mkdir mixed && cp -r odm_project odm_shifted mixed/ && cp gcp_list.txt mixed/odm_project/
cp -r "$SAMPLE" mixed/colmap_flight"""

ENTRIES: tuple[Entry, ...] = (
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
                                  keep=(Span(r"^╭─ CHECK", "^$"), Span("^3D points:", "^tolerance"))))),
    Entry("batch_deliveries", (Step(DELIVERIES, prompt=False),), fast=True),
    Entry("batch_loop", (Step('for w in deliveries/*/; do\n'
                              '    colmap-holdout check "$w" -q --no-depth-profile; echo "$w exit $?"\n'
                              'done'),), fixtures=("deliveries",)),
    Entry("batch_workers", (Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv", exit=1),),
          fixtures=("deliveries",), width=132),
    Entry("batch_csv", (Step("colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv -q", exit=1),
                        Step("cat summary.csv")), fixtures=("deliveries",)),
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
    Entry("paper_degrade", (Step("colmap-holdout subsample brighton --every 2 -o brighton_k2"),
                            Step("colmap-holdout corrupt brighton --fraction 0.5 --seed 0 -o brighton_f05")),
          fixtures=("brighton",), fast=True),
    Entry("paper_remap", (Step("colmap-holdout remap brighton_f05 --no-structure-less-fallback --threads 1 \\\n"
                               "    -o brighton_f05_fast"),
                          Step("colmap-holdout score brighton_f05_fast", exit=3)),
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
    Entry("align_seneca80", (Step("colmap-holdout align seneca80 --image_path ../shared/data/seneca80/images"),),
          fixtures=("seneca80",)),
)
