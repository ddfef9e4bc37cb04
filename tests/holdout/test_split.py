"""The seeded hash split (SPEC "Hold-out split")."""

import hashlib
from pathlib import Path

import pytest

from colmap_holdout.errors import BadInputError
from colmap_holdout.holdout.split import choose_holdout, hashed_holdout, holdout_count, read_holdout_list


@pytest.mark.parametrize(("n", "expected"), [(176, 18), (105, 10), (18, 2), (5, 1), (1000, 100), (25, 2), (35, 4)])
def test_holdout_count_matches_spec(n: int, expected: int) -> None:
    assert holdout_count(n, 0.10) == expected


def test_paper_examples_through_the_split() -> None:
    assert len(hashed_holdout([f"img_{i:04d}.jpg" for i in range(176)])) == 18
    assert len(hashed_holdout([f"img_{i:04d}.jpg" for i in range(105)])) == 10


def test_order_is_sha256_of_seed_and_name() -> None:
    names = [f"DJI_{i:04d}.JPG" for i in range(40)]
    expected = sorted(names, key=lambda n: hashlib.sha256(f"7:{n}".encode()).hexdigest())[:4]
    assert hashed_holdout(names, 0.1, 7) == expected
    assert hashed_holdout(names, 0.1, 8) != expected


def test_input_order_does_not_matter() -> None:
    names = [f"a{i}.png" for i in range(30)]
    assert hashed_holdout(names) == hashed_holdout(list(reversed(names)))


def test_explicit_set_replaces_hash() -> None:
    names = ["a.png", "b.png", "c.png"]
    assert choose_holdout(names, 0.1, 42, ["c.png"]) == ["c.png"]
    with pytest.raises(BadInputError, match="not registered"):
        choose_holdout(names, 0.1, 42, ["zzz.png"])
    with pytest.raises(BadInputError, match="no retained"):
        choose_holdout(names, 0.1, 42, names)


def test_bad_fraction_and_tiny_models() -> None:
    with pytest.raises(BadInputError):
        hashed_holdout(["a", "b"], 1.5)
    with pytest.raises(BadInputError):
        hashed_holdout(["a"], 0.1)


def test_holdout_list_file(tmp_path: Path) -> None:
    listing = tmp_path / "held.txt"
    listing.write_text("# held out\nb.png\n\n  c.png \n")
    assert read_holdout_list(listing) == ["b.png", "c.png"]
    with pytest.raises(BadInputError):
        read_holdout_list(tmp_path / "missing.txt")
