"""The hint for a missing extra fits how the package was installed (``colmap_holdout.meta.install_hint``).

From a checkout (or an install from a local folder) it is ``pip install '.[extra]'`` in that
folder; only an install by name gets ``pip install 'colmap-holdout[extra]'``. Every extra's
message (surface, stats, plot, dask) goes through the one helper.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from colmap_holdout.errors import BadInputError
from colmap_holdout.meta import direct_url_source, extra_hint, install_hint

REPO = Path(__file__).resolve().parent.parent


def test_the_hint_of_each_installation() -> None:
    assert extra_hint("surface", None, False) == "pip install 'colmap-holdout[surface]'"
    assert extra_hint("surface", Path("/src/colmap-holdout"), False) == (
        "pip install '.[surface]' (in /src/colmap-holdout)")
    assert extra_hint("stats", Path("/src/colmap-holdout"), True) == (
        "pip install -e '.[stats]' (in /src/colmap-holdout)")


def test_direct_url_records() -> None:
    """PEP 610: ``pip install .`` and ``pip install -e .`` name their folder; an index or an archive does not."""
    assert direct_url_source('{"url": "file:///src/my%20clone", "dir_info": {}}') == (Path("/src/my clone"), False)
    assert direct_url_source('{"url": "file:///src/clone", "dir_info": {"editable": true}}') == (
        Path("/src/clone"), True)
    assert direct_url_source('{"url": "file:///tmp/colmap_holdout-0.1.0-py3-none-any.whl", "archive_info": {}}') == (
        None, False)
    assert direct_url_source('{"url": "https://example.org/x.git", "vcs_info": {"vcs": "git"}}') == (None, False)
    assert direct_url_source(None) == (None, False)  # installed from an index: no record
    assert direct_url_source("not json") == (None, False)


def test_this_checkout_gets_the_source_hint() -> None:
    """The tests run from a checkout (editable, or on the path): never the name no index has."""
    assert install_hint("surface") in (f"pip install '.[surface]' (in {REPO})",
                                       f"pip install -e '.[surface]' (in {REPO})")


@pytest.mark.parametrize("extra", ["surface", "stats", "plot", "dask"])
def test_every_extra_message_uses_the_helper(extra: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """With the extra's module unimportable (``sys.modules[name] = None``), the message carries the helper's hint."""
    if extra == "surface":
        from colmap_holdout.io.products import import_extra

        monkeypatch.setitem(sys.modules, "laspy", None)
        call = lambda: import_extra("laspy")  # noqa: E731
    elif extra == "stats":
        from colmap_holdout.experiments.stats.meta import require_statsmodels

        monkeypatch.setitem(sys.modules, "statsmodels", None)
        call = lambda: require_statsmodels("stats")  # noqa: E731
    elif extra == "plot":
        from colmap_holdout.experiments.plot import new_figure

        monkeypatch.setitem(sys.modules, "matplotlib.backends.backend_agg", None)
        call = lambda: new_figure((1.0, 1.0))  # noqa: E731
    else:
        from colmap_holdout.io.parallel import DaskExecutor

        monkeypatch.setitem(sys.modules, "distributed", None)
        call = lambda: DaskExecutor("tcp://127.0.0.1:1").run(str, [])  # noqa: E731
    with pytest.raises(BadInputError) as raised:
        call()
    message = str(raised.value)
    assert message.endswith(f"(the '{extra}' extra): {install_hint(extra)}"), message
    assert "colmap-holdout[" not in message
