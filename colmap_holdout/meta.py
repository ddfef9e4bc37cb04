"""The package's version, the caveat every verdict carries, and how to install an extra (the bottom layer)."""

from __future__ import annotations

from pathlib import Path

__version__ = "0.1.0"

CAVEAT = (
    "A passing self-consistency score does not certify accuracy: it flags fragmentation, "
    "but it cannot see a coherent global distortion. Only an external reference "
    "(GNSS, GCPs, a scale bar) can."
)


def install_hint(extra: str) -> str:
    """The command that adds an optional extra, as fits how this copy of the package was installed.

    From a source checkout (an editable install, or the checkout on the path) or an install
    from a local folder (``pip install .``): ``pip install '.[extra]'`` in that folder (``-e``
    for an editable install). Otherwise, an install by name: ``pip install 'colmap-holdout[extra]'``.
    """
    checkout, editable = installed_from()
    package_root = Path(__file__).resolve().parent.parent
    if (package_root / "pyproject.toml").is_file():  # running from a checkout, installed or not
        return extra_hint(extra, package_root, editable and checkout == package_root)
    return extra_hint(extra, checkout, editable)


def extra_hint(extra: str, checkout: Path | None, editable: bool) -> str:
    """``pip install [-e] '.[extra]' (in CHECKOUT)`` for a source folder, else the install by name."""
    if checkout is None:
        return f"pip install 'colmap-holdout[{extra}]'"
    return f"pip install {'-e ' if editable else ''}'.[{extra}]' (in {checkout})"


def installed_from() -> tuple[Path | None, bool]:
    """The local folder the installed distribution came from, and whether it is editable (``(None, False)``: not)."""
    from importlib import metadata

    try:
        return direct_url_source(metadata.distribution("colmap-holdout").read_text("direct_url.json"))
    except metadata.PackageNotFoundError:  # not installed: run from a checkout on the path
        return None, False


def direct_url_source(text: str | None) -> tuple[Path | None, bool]:
    """A PEP 610 ``direct_url.json``: the local folder it names (``file://`` with ``dir_info``) and its editable flag.

    ``(None, False)`` for an install from an index (no record), an archive or a VCS URL, or an unreadable record.
    """
    import json
    from urllib.parse import unquote, urlparse

    try:
        record = json.loads(text) if text else {}
    except ValueError:
        return None, False
    url = urlparse(str(record.get("url", ""))) if isinstance(record, dict) else urlparse("")
    if url.scheme != "file" or not isinstance(record.get("dir_info"), dict):
        return None, False
    return Path(unquote(url.path)).resolve(), bool(record["dir_info"].get("editable"))
