"""GNSS readers: pose priors vs EXIF on real images, DJI XMP (safely parsed), text files, pyproj frames."""

from __future__ import annotations

import math
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA

from colmap_holdout.accuracy.gnss import GnssRequest, LocalFrame, collect_gnss, parse_crs
from colmap_holdout.accuracy.gnss.exif import read_exif_fixes, read_image_fix
from colmap_holdout.accuracy.gnss.frames import to_wgs84, wgs84_to_ecef
from colmap_holdout.accuracy.gnss.priors import read_prior_fixes
from colmap_holdout.accuracy.gnss.textfile import parse_rows, read_file_fixes
from colmap_holdout.accuracy.gnss.xmp import dji_fields
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.workspace import read_model, registered_names

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("gnss")

BRIGHTON_IMAGES = DATA / "brighton_beach" / "images"

RTK_XMP = b"""<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
<rdf:Description xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/" drone-dji:AbsoluteAltitude="+201.25"
 drone-dji:RtkFlag="50" drone-dji:RtkStdLon="0.01234" drone-dji:RtkStdLat="0.01456">
<drone-dji:RtkStdHgt>0.02345</drone-dji:RtkStdHgt></rdf:Description></rdf:RDF></x:xmpmeta>"""

ENTITY_XMP = b"""<!DOCTYPE x [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>
<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
<rdf:Description xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/" drone-dji:RtkFlag="&b;"/>
</rdf:RDF></x:xmpmeta>"""

EXTERNAL_XMP = b"""<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]><x:xmpmeta xmlns:x="adobe:ns:meta/">
<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"><rdf:Description>&e;</rdf:Description>
</rdf:RDF></x:xmpmeta>"""


def with_xmp_segment(source: Path, target: Path, packet: bytes) -> Path:
    """A copy of a JPEG with an extra XMP APP1 segment right after SOI (the EXIF APP1 stays intact)."""
    data = source.read_bytes()
    assert data[:2] == b"\xff\xd8"
    payload = b"http://ns.adobe.com/xap/1.0/\x00" + packet
    segment = b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload
    target.write_bytes(data[:2] + segment + data[2:])
    return target


@pytest.fixture(scope="module")
def brighton_names(brighton_workspace: Path) -> list[str]:
    return registered_names(read_model(brighton_workspace / "sparse" / "0"))


def test_pose_priors_and_exif_agree_to_1e6_degrees(brighton_workspace: Path, brighton_names: list[str]) -> None:
    priors = read_prior_fixes(brighton_workspace / "database.db", brighton_names).fixes
    exif = read_exif_fixes(BRIGHTON_IMAGES, brighton_names)
    assert sorted(priors) == sorted(exif.fixes) == brighton_names
    assert not exif.missing_files and not exif.without_gps
    for name in brighton_names:
        p, e = priors[name], exif.fixes[name]
        assert abs(p.lat - e.lat) < 1e-6 and abs(p.lon - e.lon) < 1e-6, name
        assert abs(p.h - e.h) < 1e-3, name  # COLMAP keeps the altitude at float32 precision
        assert p.source == "pose_priors" and e.source == "exif"
    first = exif.fixes["DJI_0018.JPG"]
    assert first.lat == pytest.approx(46.842607, abs=1e-6) and first.lon == pytest.approx(-91.994560, abs=1e-6)
    assert first.h == pytest.approx(198.309) and first.rtk_flag is None  # consumer GPS: no RTK flag


def test_database_is_not_touched(brighton_workspace: Path, brighton_names: list[str]) -> None:
    before = sorted(p.name for p in brighton_workspace.iterdir())
    read_prior_fixes(brighton_workspace / "database.db", brighton_names)
    assert sorted(p.name for p in brighton_workspace.iterdir()) == before  # no -wal / -shm created


def test_dji_rtk_xmp_is_read(tmp_path: Path) -> None:
    image = with_xmp_segment(BRIGHTON_IMAGES / "DJI_0018.JPG", tmp_path / "DJI_0018.JPG", RTK_XMP)
    fix = read_image_fix(image, "DJI_0018.JPG")
    assert fix is not None
    assert fix.rtk_flag == 50 and fix.rtk_fixed is True
    assert fix.std_m == (0.01234, 0.01456, 0.02345)
    assert fix.lat == pytest.approx(46.842607, abs=1e-6) and fix.h == pytest.approx(198.309)  # EXIF first


@pytest.mark.parametrize("packet", [ENTITY_XMP, EXTERNAL_XMP])
def test_xmp_entities_are_refused(tmp_path: Path, packet: bytes) -> None:
    with pytest.raises(BadInputError, match="XMP refused"):
        dji_fields(packet, "test")
    image = with_xmp_segment(BRIGHTON_IMAGES / "DJI_0018.JPG", tmp_path / "evil.JPG", packet)
    with pytest.raises(BadInputError, match="XMP refused"):
        read_image_fix(image, "evil.JPG")


def test_image_without_gps_and_missing_image(tmp_path: Path) -> None:
    shutil.copy(DATA / "temple_ring" / "images" / "templeR0013.png", tmp_path / "a.png")
    reading = read_exif_fixes(tmp_path, ["a.png", "b.png"])
    assert reading.fixes == {} and reading.without_gps == ["a.png"] and reading.missing_files == ["b.png"]


def test_text_file_wgs84_and_projected(tmp_path: Path) -> None:
    path = tmp_path / "gnss.txt"
    path.write_text("# name lat lon alt\nname,lat,lon,alt\na.jpg, 46.5, 7.25, 500.5  # trailing comment\n"
                    "b.jpg 46.6 7.3 501\n")
    fixes = read_file_fixes(path, {"a.jpg", "b.jpg"}, None)
    assert (fixes["a.jpg"].lat, fixes["a.jpg"].lon, fixes["a.jpg"].h) == (46.5, 7.25, 500.5)
    utm = parse_crs("EPSG:32632")
    lat, lon, h = to_wgs84(utm, np.array([400000.0]), np.array([5150000.0]), np.array([500.0]))
    projected = tmp_path / "utm.txt"
    projected.write_text("a.jpg 400000.0 5150000.0 500.0\n")
    fix = read_file_fixes(projected, {"a.jpg"}, utm)["a.jpg"]
    assert fix.lat == pytest.approx(float(lat[0]), abs=1e-12) and fix.h == pytest.approx(500.0)
    assert 46.0 < fix.lat < 47.0 and 7.0 < fix.lon < 8.0


@pytest.mark.parametrize(("text", "message"), [
    ("a.jpg 46.5 7.25\n", "line 1: expected 4 fields"),
    ("a.jpg 46.5 7.25 500\nb.jpg 46.5 x 500\n", "line 2: not a number"),
    ("a.jpg nan 7.25 500\n", "non-finite"),
    ("a.jpg 46.5 7.25 500\na.jpg 46.5 7.25 500\n", "already given on line 1"),
    ("zzz.jpg 46.5 7.25 500\n", "unknown image 'zzz.jpg'"),
    ("a.jpg 4650000 725000 500\n", "out of range"),
    ("# nothing\n", "holds no position"),
])
def test_text_file_bad_rows(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "gnss.txt"
    path.write_text(text)
    with pytest.raises(BadInputError, match=message):
        read_file_fixes(path, {"a.jpg"}, None)


def test_unknown_epsg_is_bad_input() -> None:
    with pytest.raises(BadInputError, match="unknown coordinate reference system"):
        parse_crs("EPSG:999999")


def test_enu_frame_round_trip_and_ecef_distance() -> None:
    frame = LocalFrame(46.8426, -91.9945, 198.3)
    enu = np.array([[0.0, 0.0, 0.0], [100.0, -50.0, 10.0], [-3.0, 4.0, 0.0]])
    lat, lon, h = frame.geodetic(enu)
    assert np.allclose(frame.enu(lat, lon, h), enu, atol=1e-8)
    ecef = wgs84_to_ecef(lat, lon, h)
    # ENU is a rigid frame of ECEF: distances agree
    assert math.dist(ecef[0], ecef[1]) == pytest.approx(float(np.linalg.norm(enu[1])), abs=1e-8)
    assert lat[2] > frame.lat0 and lon[2] < frame.lon0  # north and west of the origin


def test_header_only_rows_are_rejected(tmp_path: Path) -> None:
    path = tmp_path / "gnss.txt"
    path.write_text("name lat lon alt\n")
    with pytest.raises(BadInputError, match="holds no position"):
        parse_rows(path)


def test_pose_priors_take_rtk_status_from_the_images(brighton_workspace: Path, tmp_path: Path) -> None:
    images = tmp_path / "images"
    images.mkdir()
    with_xmp_segment(BRIGHTON_IMAGES / "DJI_0018.JPG", images / "DJI_0018.JPG", RTK_XMP)
    collection = collect_gnss(GnssRequest(database_path=brighton_workspace / "database.db", image_path=images),
                              ["DJI_0018.JPG", "DJI_0019.JPG"], {"DJI_0018.JPG", "DJI_0019.JPG"})
    assert collection.tried == ["pose_priors"]
    first, second = collection.fixes["DJI_0018.JPG"], collection.fixes["DJI_0019.JPG"]
    assert first.source == second.source == "pose_priors"
    assert first.rtk_flag == 50 and first.std_m == (0.01234, 0.01456, 0.02345)
    assert second.rtk_flag is None  # its image is not in the folder


def test_corrupt_exif_is_reported_not_fatal(tmp_path: Path) -> None:
    data = (BRIGHTON_IMAGES / "DJI_0018.JPG").read_bytes()
    start = data.index(b"Exif\x00\x00")
    corrupt = bytearray(data)
    corrupt[start + 6: start + 6 + 64] = b"\xff" * 64  # break the TIFF header and first IFD
    (tmp_path / "bad.JPG").write_bytes(bytes(corrupt))
    reading = read_exif_fixes(tmp_path, ["bad.JPG"])
    assert reading.fixes == {}
    assert reading.without_gps == ["bad.JPG"]  # exifread reads no GPS from the broken IFD; no exception escapes
