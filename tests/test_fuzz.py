"""Fuzzing the decoders of untrusted files with hypothesis.

Each decoder either returns or raises :class:`BadInputError` (a clear one-line error);
any other exception is a bug. CI runs 1,000 examples per decoder, except the two text
decoders whose examples cost tens of milliseconds each (pyproj CRS look-ups, float parsing
of whole files): 200 each, derandomised in CI so every run sees the same ones. Set
``COLMAP_HOLDOUT_FUZZ_EXAMPLES=10000`` for the documented longer run (the text decoders
then get a fifth of it).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from colmap_holdout.accuracy.control.gcps import parse_gcp_list
from colmap_holdout.accuracy.gnss.exif import UnreadableExifError, exif_gps, image_dji_fields, read_exif_tags
from colmap_holdout.accuracy.gnss.textfile import parse_rows
from colmap_holdout.accuracy.gnss.xmp import END_TAG, XMP_HEADER, dji_fields, find_packet
from colmap_holdout.errors import BadInputError

EXAMPLES = int(os.environ.get("COLMAP_HOLDOUT_FUZZ_EXAMPLES", "1000"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                derandomize=os.environ.get("CI") == "true")
#: The slow text decoders: a fifth of the examples (60 ms each for a GCP list, most of it pyproj).
FUZZ_TEXT = settings(FUZZ, max_examples=max(1, EXAMPLES // 5))

XMP_TEMPLATE = (
    '<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">'
    '<rdf:Description xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/" {attrs}/></rdf:RDF></x:xmpmeta>'
)
JPEG_HEAD = b"\xff\xd8\xff\xe1\x00\x10Exif\x00\x00MM\x00*\x00\x00\x00\x08"


def scratch_file(data: bytes, suffix: str) -> Path:
    handle = tempfile.NamedTemporaryFile(suffix=suffix, delete=False)
    handle.write(data)
    handle.close()
    return Path(handle.name)


def decode_or_bad_input(function: object, *args: object) -> None:
    try:
        function(*args)  # type: ignore[operator]
    except BadInputError as exc:
        assert str(exc) and "\n" not in str(exc).strip()


text_lines = st.lists(
    st.one_of(
        st.text(max_size=60),
        st.builds(lambda parts: " ".join(parts),
                  st.lists(st.one_of(st.from_regex(r"-?[0-9]{1,3}(\.[0-9]{0,9})?", fullmatch=True),
                                     st.sampled_from(["nan", "inf", "1e999", "DJI_0018.JPG", "#", "EPSG:4326"]),
                                     st.text(max_size=8)), max_size=8)),
    ),
    max_size=12,
)


@FUZZ_TEXT
@given(text_lines)
def test_gnss_text_file(lines: list[str]) -> None:
    path = scratch_file("\n".join(lines).encode("utf-8", "surrogatepass"), ".txt")
    try:
        decode_or_bad_input(parse_rows, path)
    finally:
        path.unlink()


#: pyproj spends ~0.4 s looking up a free-text name that is not a CRS, so headers are drawn
#: from the forms ODM writes (valid and broken) and short single tokens.
KNOWN_HEADERS = st.sampled_from(["WGS84 UTM 32N", "WGS84 UTM 61S", "WGS84 UTM 0N", "EPSG:32632", "EPSG:0",
                                 "+proj=utm +zone=32 +datum=WGS84", "", "EPSG:4326", "garbage header"])
gcp_headers = st.one_of(
    KNOWN_HEADERS, KNOWN_HEADERS, KNOWN_HEADERS,
    st.from_regex(r"(WGS84 UTM [0-9]{1,2}[NSX]|EPSG:[0-9]{0,6})", fullmatch=True),
    st.text(alphabet=st.characters(blacklist_categories=("Zs", "Cc")), max_size=6),
)


@FUZZ_TEXT
@given(gcp_headers, text_lines)
def test_gcp_list(header: str, lines: list[str]) -> None:
    path = scratch_file("\n".join([header, *lines]).encode("utf-8", "surrogatepass"), ".txt")
    try:
        decode_or_bad_input(parse_gcp_list, path)
    finally:
        path.unlink()


xmp_attrs = st.lists(
    st.tuples(st.sampled_from(["RtkFlag", "RtkStdLon", "RtkStdLat", "RtkStdHgt", "AbsoluteAltitude", "Other"]),
              st.text(max_size=12)), max_size=6)


def xml_safe(text: str) -> bool:
    """Every character is allowed in XML 1.0 (tab, newline, return, and from U+0020 on, bar U+FFFE/U+FFFF)."""
    return all(c in "\t\n\r" or ("\x20" <= c and c not in "\ufffe\uffff") for c in text)


@FUZZ
@given(xmp_attrs, st.binary(max_size=64), st.booleans())
def test_xmp_packets(attrs: list[tuple[str, str]], noise: bytes, with_header: bool) -> None:
    """The packet is always found, exactly; a well-formed one gives back every attribute, a broken one bad input."""
    from xml.sax.saxutils import quoteattr

    body = XMP_TEMPLATE.format(attrs=" ".join(f"drone-dji:{k}={quoteattr(v)}" for k, v in attrs)).encode()
    assume(all(mark not in noise for mark in (END_TAG, b"<x:xmpmeta", XMP_HEADER)))
    data = JPEG_HEAD + (XMP_HEADER if with_header else b"") + noise + body + noise
    packet = find_packet(data)
    assert packet == (noise + body if with_header else body)  # after the APP1 header: all of it, noise too
    decode_or_bad_input(dji_fields, packet, "fuzz.jpg")
    keys = [key for key, _ in attrs]
    if len(set(keys)) == len(keys) and all(xml_safe(value) for _, value in attrs):
        assert dji_fields(body, "fuzz.jpg") == {key: value.strip() for key, value in attrs}
    else:  # a repeated attribute or a character XML forbids: malformed, one line of bad input
        with pytest.raises(BadInputError, match="malformed XMP"):
            dji_fields(body, "fuzz.jpg")


@FUZZ
@given(st.binary(max_size=2048))
def test_xmp_random_bytes(data: bytes) -> None:
    packet = find_packet(XMP_HEADER + data + END_TAG)
    assert packet is not None and packet.endswith(END_TAG)  # from the header to the first end tag, always
    first_end = data.find(END_TAG)
    assert packet == (data[:first_end] if first_end >= 0 else data) + END_TAG
    decode_or_bad_input(dji_fields, packet, "fuzz.jpg")


@FUZZ
@given(st.integers(0, 64), st.binary(max_size=4096))
def test_exif_and_dji_of_random_images(entries: int, data: bytes) -> None:
    # A TIFF IFD with a small entry count: exifread walks up to 65,535 garbage entries
    # (0.3 s) for a random count, which says nothing about our decoding.
    path = scratch_file(JPEG_HEAD + entries.to_bytes(2, "big") + data, ".jpg")
    try:
        try:
            exif_gps(read_exif_tags(path))
        except (BadInputError, UnreadableExifError):
            pass
        decode_or_bad_input(image_dji_fields, path, "fuzz.jpg")
    finally:
        path.unlink()


@pytest.mark.parametrize("payload", [
    b'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>'
    b'<x:xmpmeta xmlns:x="adobe:ns:meta/">&xxe;</x:xmpmeta>',
    b'<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;">'
    b'<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;">]><x:xmpmeta xmlns:x="adobe:ns:meta/">&lol3;</x:xmpmeta>',
])
def test_xxe_and_billion_laughs_are_refused(payload: bytes) -> None:
    packet = find_packet(XMP_HEADER + payload)
    assert packet is not None
    with pytest.raises(BadInputError, match="refused"):
        dji_fields(packet, "evil.jpg")
