"""sha256 of every input file a check read (the delivery's models, database, GNSS and GCP files, its products)."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

#: The folders of an Entwine Point Tiles cloud beside its ept.json that its reader opens.
EPT_FOLDERS = ("ept-hierarchy", "ept-data")


def sha256_file(path: Path) -> str:
    """The hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def input_hashes(model_folders: Iterable[Path], database_path: Path | None,
                 extra: Iterable[Path | None] = ()) -> dict[str, str]:
    """sha256 of every file of every model, the database (and its WAL) and the GNSS/GCP files."""
    paths: list[Path] = []
    for folder in model_folders:
        paths += sorted(p for p in folder.iterdir() if p.is_file())
    if database_path is not None:
        paths.append(database_path)
        wal = database_path.with_name(database_path.name + "-wal")
        if wal.is_file():
            paths.append(wal)
    paths += [p for p in extra if p is not None and p.is_file()]
    return {str(path.resolve()): sha256_file(path) for path in paths}


def product_files(products: Iterable[Path]) -> list[Path]:
    """The files of these products: each file as it is; an Entwine cloud (its folder or ept.json) with every tile."""
    from colmap_holdout.io.products.find import EPT_FILE

    files: list[Path] = []
    for path in products:
        ept = path / EPT_FILE if path.is_dir() else path
        files.append(ept)
        if ept.name.lower() == EPT_FILE:
            files += sorted(p for name in EPT_FOLDERS if (ept.parent / name).is_dir()
                            for p in (ept.parent / name).rglob("*") if p.is_file())
    return files


def delivery_product_files(root: Path, project: bool, given: Iterable[Path], no_products: bool) -> list[Path]:
    """Every file of the products a check reads: the delivery's own (unless ``no_products``), then ``given``.

    An ODM/OpenSfM project's are those :func:`~colmap_holdout.io.products.find_products`
    finds; a COLMAP workspace's are ``dense/fused.ply`` and, beside it, the ``dense/sparse``
    model that says which model it was fused from.
    """
    from colmap_holdout.accuracy.elevation_step import DENSE_SPARSE, FUSED
    from colmap_holdout.io.products import find_products

    found: list[Path] = []
    if project and not no_products:
        found = find_products(root)
    elif not no_products and (root / FUSED).is_file():
        sparse = root / DENSE_SPARSE
        found = [root / FUSED, *(sorted(p for p in sparse.iterdir() if p.is_file()) if sparse.is_dir() else [])]
    return product_files([*found, *given])
