#!/usr/bin/env python3
"""Write the static files of the bad-input corpus (run once; the files are committed).

    python tests/bad_inputs/make_corpus.py

Binary damage to models and databases is applied at test time to a fresh synthetic
workspace (see ``cases.py``); what is here are the user-supplied text and image files.
"""

from __future__ import annotations

import io
from pathlib import Path

from PIL import Image

HERE = Path(__file__).resolve().parent
FILES = HERE / "files"
A, B, C = "camera000001_frame000000.png", "camera000001_frame000001.png", "camera000001_frame000002.png"
XMP_HEADER = b"http://ns.adobe.com/xap/1.0/\x00"


def jpeg_with_app1(payload: bytes | None) -> bytes:
    """A tiny JPEG without EXIF, with ``payload`` as an APP1 XMP segment after SOI."""
    buffer = io.BytesIO()
    Image.new("RGB", (8, 8), (90, 120, 60)).save(buffer, format="JPEG")
    data = buffer.getvalue()
    if payload is None:
        return data
    segment = XMP_HEADER + payload
    return data[:2] + b"\xff\xe1" + (len(segment) + 2).to_bytes(2, "big") + segment + data[2:]


TEXT_FILES = {
    "gnss_malformed_row.txt": f"{A} 47.0 8.0 400.0\n{B} 47.0 eight 400.0\n{C} 47.1 8.1 401.0\n",
    "gnss_unknown_name.txt": f"{A} 47.0 8.0 400.0\nnot_in_the_model.jpg 47.0 8.0 400.0\n{C} 47.1 8.1 401.0\n",
    "gnss_nan.txt": f"{A} 47.0 8.0 400.0\n{B} nan 8.0 400.0\n{C} 47.1 8.1 401.0\n",
    "gnss_out_of_range.txt": f"{A} 47.0 8.0 400.0\n{B} 95.0 8.0 400.0\n{C} 47.1 8.1 401.0\n",
    "gnss_duplicate_name.txt": f"{A} 47.0 8.0 400.0\n{A} 47.0 8.0 400.0\n{C} 47.1 8.1 401.0\n",
    "gnss_too_few.txt": f"{A} 47.0 8.0 400.0\n{B} 47.00001 8.00001 400.0\n",
    "gnss_projected.txt": f"{A} 500000 5200000 400\n{B} 500010 5200000 400\n{C} 500000 5200010 401\n",
    "gnss_empty.txt": "# nothing here\n\n",
    "gnss_three.txt": f"{A} 47.0 8.0 400.0\n{B} 47.00002 8.00001 400.5\n{C} 47.00001 8.00003 399.0\n",
    "gcp_malformed.txt": f"EPSG:32632\n500000 5200000 400 10 20 {A}\n500000 five 400 10 20 {B}\n",
    "gcp_unknown_crs.txt": f"EPSG:999999\n500000 5200000 400 10 20 {A} gcp1\n",
    "gcp_nan.txt": f"EPSG:32632\n500000 nan 400 10 20 {A} gcp1\n",
    "gcp_empty.txt": "",
    "gcp_latitude_first.txt": f"EPSG:4326\n46.842683024 -91.99390646 200 10 20 {A} gcp1\n",
    "stats_missing_column.csv": "level,confidence\n1,1.0\n2,1.0\n3,1.0\n4,0.9\n",
    "stats_non_numeric.csv": "level,confidence,median_rot_err_deg,error_m\n1,1.0,0.01,oops\n2,1.0,0.02,1.5\n",
    "stats_empty.csv": "",
    "holdout_list_empty.txt": "# no names\n\n",
}
IMAGE_FILES = {
    "no_exif.jpg": jpeg_with_app1(None),
    "xmp_malformed.jpg": jpeg_with_app1(b'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF><unclosed></x:xmpmeta>'),
    "xmp_xxe.jpg": jpeg_with_app1(b'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>'
                                  b'<x:xmpmeta xmlns:x="adobe:ns:meta/">&xxe;</x:xmpmeta>'),
    "xmp_billion_laughs.jpg": jpeg_with_app1(
        b'<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">'
        b'<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">]>'
        b'<x:xmpmeta xmlns:x="adobe:ns:meta/">&d;</x:xmpmeta>'),
}


def main() -> None:
    FILES.mkdir(exist_ok=True)
    for name, text in TEXT_FILES.items():
        (FILES / name).write_text(text)
    for name, data in IMAGE_FILES.items():
        (FILES / name).write_bytes(data)
    (FILES / "not_sqlite.db").write_bytes(b"SQLite format 2, honest\n" * 40)
    print(f"wrote {len(TEXT_FILES) + len(IMAGE_FILES) + 1} files to {FILES}")


if __name__ == "__main__":
    main()
