"""DJI XMP metadata, parsed with defusedxml: DTDs, entity expansion and external entities are refused."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from xml.etree.ElementTree import Element

DJI_NAMESPACE = "http://www.dji.com/drone-dji/1.0/"
#: The JPEG APP1 header that precedes an XMP packet.
XMP_HEADER = b"http://ns.adobe.com/xap/1.0/\x00"
END_TAG = b"</x:xmpmeta>"
#: Without the header: the ``x:xmpmeta`` element, found by its bytes in the file.
PACKET = re.compile(rb"<x:xmpmeta[\s>].*?</x:xmpmeta>", re.DOTALL)
#: Only this many leading bytes are searched (XMP sits in the JPEG's APP1 segment, near the start).
SEARCH_BYTES = 1 << 20


def find_packet(data: bytes) -> bytes | None:
    """The raw XMP packet in a file's leading bytes, if any.

    After the APP1 header the whole packet is taken (with any DOCTYPE in it, so that
    defusedxml sees and refuses it); otherwise the bare ``x:xmpmeta`` element.
    """
    head = data[:SEARCH_BYTES]
    start = head.find(XMP_HEADER)
    if start >= 0:
        end = head.find(END_TAG, start)
        if end >= 0:
            return head[start + len(XMP_HEADER): end + len(END_TAG)]
    match = PACKET.search(head)
    return match.group(0) if match else None


def dji_fields(packet: bytes, where: str) -> dict[str, str]:
    """Every ``drone-dji:`` attribute or element of an XMP packet, by local name.

    A packet that declares a DTD or entities is refused as bad input, never expanded.
    Malformed XML is bad input too.
    """
    import defusedxml.ElementTree as SafeElementTree  # imported here, with the first image that has XMP
    from defusedxml import DefusedXmlException

    try:
        root = SafeElementTree.fromstring(packet, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise BadInputError(f"{where}: XMP refused ({type(exc).__name__}: DTDs and entities are not allowed)") from exc
    except SafeElementTree.ParseError as exc:
        raise BadInputError(f"{where}: malformed XMP ({exc})") from exc
    return collect_dji(root)


def collect_dji(root: Element) -> dict[str, str]:
    """DJI values written as attributes (``drone-dji:RtkFlag="50"``) or as elements."""
    prefix = "{" + DJI_NAMESPACE + "}"
    fields: dict[str, str] = {}
    for element in root.iter():
        for key, value in element.attrib.items():
            if key.startswith(prefix):
                fields[key[len(prefix):]] = value.strip()
        if element.tag.startswith(prefix) and element.text and element.text.strip():
            fields[element.tag[len(prefix):]] = element.text.strip()
    return fields


def dji_float(fields: dict[str, str], *keys: str) -> float | None:
    """The first of ``keys`` present as a number (``"+198.31"`` is 198.31), or None."""
    for key in keys:
        if key in fields:
            try:
                return float(fields[key])
            except ValueError:
                return None
    return None
