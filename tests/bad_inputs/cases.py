"""The bad-input corpus: each case names a command line and the damage applied to a fresh workspace.

``{ws}`` is a synthetic workspace (database.db + sparse/0, 20 images), ``{files}`` this
folder's ``files/``, ``{out}`` a path for outputs that does not exist yet. Every case
must exit 2 with one line on stderr, leave no output, and leave every input byte-identical.
"""

from __future__ import annotations

import shutil
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pycolmap

FILES = Path(__file__).resolve().parent / "files"
Setup = Callable[[Path], None]


def nothing(ws: Path) -> None:
    """No damage: the arguments alone are bad."""


def truncate_images_bin(ws: Path) -> None:
    path = ws / "sparse" / "0" / "images.bin"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 3])


def garbage_points_bin(ws: Path) -> None:
    (ws / "sparse" / "0" / "points3D.bin").write_bytes(bytes(range(256)) * 3)


def garbage_cameras_bin(ws: Path) -> None:
    (ws / "sparse" / "0" / "cameras.bin").write_bytes(b"\x01" + b"\x00" * 7 + b"\xff" * 30)


def garbage_text_model(ws: Path) -> None:
    model = ws / "sparse" / "0"
    for path in model.iterdir():
        path.unlink()
    for stem in ("cameras", "images", "points3D"):
        (model / f"{stem}.txt").write_text("# COLMAP-ish\n1 PINHOLE not numbers at all\n")


def empty_model(ws: Path) -> None:
    model = pycolmap.Reconstruction(ws / "sparse" / "0")
    for frame_id in list(model.reg_frame_ids()):
        model.deregister_frame(frame_id)
    model.write_binary(str(ws / "sparse" / "0"))


def duplicate_image_names(ws: Path) -> None:
    model = pycolmap.Reconstruction(ws / "sparse" / "0")
    text = ws / "sparse" / "0"
    for path in text.iterdir():
        path.unlink()
    model.write_text(str(text))
    images = (text / "images.txt").read_text().replace("camera000001_frame000001.png", "camera000001_frame000000.png")
    (text / "images.txt").write_text(images)


def empty_sparse(ws: Path) -> None:
    shutil.rmtree(ws / "sparse" / "0")


def foreign_database(ws: Path) -> None:
    (ws / "database.db").unlink()
    connection = sqlite3.connect(ws / "database.db")
    connection.execute("CREATE TABLE invoices (id INTEGER PRIMARY KEY, total REAL)")
    connection.commit()
    connection.close()


def not_sqlite_database(ws: Path) -> None:
    shutil.copyfile(FILES / "not_sqlite.db", ws / "database.db")


def wrong_schema_version(ws: Path) -> None:
    """COLMAP's table names, but an images table of another layout (no ``name`` column)."""
    (ws / "database.db").unlink()
    connection = sqlite3.connect(ws / "database.db")
    for table in ("cameras", "keypoints", "descriptors", "matches", "two_view_geometries"):
        connection.execute(f"CREATE TABLE {table} (id INTEGER)")
    connection.execute("CREATE TABLE images (image_id INTEGER, file_name TEXT, version INTEGER)")
    connection.execute("INSERT INTO images VALUES (1, 'x.png', 99)")
    connection.commit()
    connection.close()


def no_two_view_geometries(ws: Path) -> None:
    connection = sqlite3.connect(ws / "database.db")
    connection.execute("DELETE FROM two_view_geometries")
    connection.commit()
    connection.close()


def truncated_inlier_blobs(ws: Path) -> None:
    """Every verified pair's inlier blob loses its last match, so blobs no longer fit their row counts."""
    connection = sqlite3.connect(ws / "database.db")
    connection.execute("UPDATE two_view_geometries SET data = substr(data, 1, length(data) - 8) WHERE rows > 0")
    connection.commit()
    connection.close()


def images_from(source: str) -> Setup:
    def setup(ws: Path) -> None:
        (ws / "images").mkdir()
        for image_id in pycolmap.Reconstruction(ws / "sparse" / "0").reg_image_ids():
            name = pycolmap.Reconstruction(ws / "sparse" / "0").image(image_id).name
            shutil.copyfile(FILES / source, ws / "images" / name)
    setup.__name__ = f"images_from_{source}"
    return setup


def existing_output(ws: Path) -> None:
    (ws.parent / "out").mkdir()
    (ws.parent / "out" / "keep.txt").write_text("do not touch")


def empty_folder(ws: Path) -> None:
    shutil.rmtree(ws)
    ws.mkdir()


@dataclass(frozen=True)
class Case:
    name: str
    args: tuple[str, ...]
    setup: Setup = nothing


def gnss(name: str) -> tuple[str, ...]:
    """``--gnss-source file --gnss FILES/name``."""
    return ("--gnss-source", "file", "--gnss", f"{{files}}/{name}")


GNSS_OK = gnss("gnss_three.txt")

CASES = [
    # score
    Case("score_missing_path", ("score", "{ws}/does-not-exist")),
    Case("score_empty_folder", ("score", "{ws}"), empty_folder),
    Case("score_no_model_in_sparse", ("score", "{ws}"), empty_sparse),
    Case("score_truncated_images_bin", ("score", "{ws}"), truncate_images_bin),
    Case("score_garbage_points_bin", ("score", "{ws}"), garbage_points_bin),
    Case("score_garbage_cameras_bin", ("score", "{ws}"), garbage_cameras_bin),
    Case("score_garbage_text_model", ("score", "{ws}"), garbage_text_model),
    Case("score_empty_model", ("score", "{ws}"), empty_model),
    Case("score_duplicate_image_names", ("score", "{ws}"), duplicate_image_names),
    Case("score_foreign_sqlite", ("score", "{ws}"), foreign_database),
    Case("score_not_sqlite", ("score", "{ws}"), not_sqlite_database),
    Case("score_wrong_schema_version", ("score", "{ws}"), wrong_schema_version),
    Case("score_unknown_holdout", ("score", "{ws}", "--holdout", "nope.png")),
    Case("score_empty_holdout_list", ("score", "{ws}", "--holdout-list", "{files}/holdout_list_empty.txt")),
    Case("score_fraction_out_of_range", ("score", "{ws}", "--fraction", "1.5")),
    Case("score_bad_thresholds", ("score", "{ws}", "--thresholds", "1,three")),
    Case("score_existing_output", ("score", "{ws}", "--output", "{ws}/sparse/0/cameras.bin")),
    # align
    Case("align_gnss_malformed_row", ("align", "{ws}", *gnss("gnss_malformed_row.txt"))),
    Case("align_gnss_unknown_name", ("align", "{ws}", *gnss("gnss_unknown_name.txt"))),
    Case("align_gnss_nan", ("align", "{ws}", *gnss("gnss_nan.txt"))),
    Case("align_gnss_out_of_range", ("align", "{ws}", *gnss("gnss_out_of_range.txt"))),
    Case("align_gnss_duplicate_name", ("align", "{ws}", *gnss("gnss_duplicate_name.txt"))),
    Case("align_gnss_too_few_common", ("align", "{ws}", *gnss("gnss_too_few.txt"))),
    Case("align_gnss_empty", ("align", "{ws}", *gnss("gnss_empty.txt"))),
    Case("align_unknown_epsg", ("align", "{ws}", *gnss("gnss_projected.txt"),
                                "--crs", "EPSG:999999")),
    Case("align_images_without_exif", ("align", "{ws}", "--gnss-source", "exif"), images_from("no_exif.jpg")),
    Case("align_malformed_xmp", ("align", "{ws}", "--gnss-source", "exif"), images_from("xmp_malformed.jpg")),
    Case("align_xmp_xxe", ("align", "{ws}", "--gnss-source", "exif"), images_from("xmp_xxe.jpg")),
    Case("align_xmp_billion_laughs", ("align", "{ws}", "--gnss-source", "exif"), images_from("xmp_billion_laughs.jpg")),
    Case("align_gcp_malformed", ("align", "{ws}", *GNSS_OK, "--gcps", "{files}/gcp_malformed.txt")),
    Case("align_gcp_unknown_crs", ("align", "{ws}", *GNSS_OK, "--gcps", "{files}/gcp_unknown_crs.txt")),
    Case("align_gcp_nan", ("align", "{ws}", *GNSS_OK, "--gcps", "{files}/gcp_nan.txt")),
    Case("align_gcp_empty", ("align", "{ws}", *GNSS_OK, "--gcps", "{files}/gcp_empty.txt")),
    Case("align_gcp_latitude_first", ("align", "{ws}", *GNSS_OK, "--gcps", "{files}/gcp_latitude_first.txt")),
    # degradation harness and remap
    Case("subsample_every_zero", ("subsample", "{ws}", "--every", "0", "-o", "{out}")),
    Case("subsample_offset_too_big", ("subsample", "{ws}", "--every", "2", "--offset", "5", "-o", "{out}")),
    Case("subsample_empty_folder", ("subsample", "{ws}", "--every", "2", "-o", "{out}"), empty_folder),
    Case("subsample_not_sqlite", ("subsample", "{ws}", "--every", "2", "-o", "{out}"), not_sqlite_database),
    Case("corrupt_fraction_too_big", ("corrupt", "{ws}", "--fraction", "1.5", "--seed", "1", "-o", "{out}")),
    Case("corrupt_foreign_sqlite", ("corrupt", "{ws}", "--fraction", "0.5", "--seed", "1", "-o", "{out}"),
         foreign_database),
    Case("corrupt_existing_output", ("corrupt", "{ws}", "--fraction", "0.5", "--seed", "1", "-o", "{out}"),
         existing_output),
    Case("corrupt_no_two_view_geometries", ("corrupt", "{ws}", "--fraction", "0.5", "--seed", "1", "-o", "{out}"),
         no_two_view_geometries),
    Case("corrupt_truncated_inlier_blobs", ("corrupt", "{ws}", "--fraction", "1", "--seed", "1", "-o", "{out}"),
         truncated_inlier_blobs),
    Case("remap_no_two_view_geometries", ("remap", "{ws}", "-o", "{out}"), no_two_view_geometries),
    Case("remap_wrong_schema_version", ("remap", "{ws}", "-o", "{out}"), wrong_schema_version),
    # statistics and the match graph
    Case("stats_missing_column", ("stats", "{files}/stats_missing_column.csv", "--json", "-")),
    Case("stats_non_numeric", ("stats", "{files}/stats_non_numeric.csv", "--json", "-")),
    Case("stats_empty_table", ("stats", "{files}/stats_empty.csv", "--json", "-")),
    Case("graph_not_sqlite", ("graph", "{ws}"), not_sqlite_database),
    Case("graph_foreign_sqlite", ("graph", "{ws}"), foreign_database),
]
