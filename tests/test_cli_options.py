"""Options every command shares by name: ``-o, --output`` wherever a command writes a file."""

from __future__ import annotations

import re

import click
import pytest

from colmap_holdout.commands import COMMANDS, cli

#: Every command writes a file: its JSON record, a page, a table, a figure or a workspace.
WRITERS = sorted(COMMANDS)


def command(name: str) -> click.Command:
    found = cli.get_command(click.Context(cli), name)
    assert found is not None, name
    return found


@pytest.mark.parametrize("name", WRITERS)
def test_every_command_that_writes_takes_o_and_output(name: str) -> None:
    options = [p for p in command(name).params if isinstance(p, click.Option) and "--output" in p.opts]
    assert len(options) == 1, f"{name}: no --output option"
    assert "-o" in options[0].opts, f"{name}: --output has no short form -o ({options[0].opts})"


def test_the_group_lists_every_command() -> None:
    assert set(cli.list_commands(click.Context(cli))) == set(WRITERS)


def test_check_help_names_all_five_findings_once() -> None:
    text = command("check").get_help(click.Context(command("check"), info_name="check"))
    table = text[text.index("Completeness"):text.index("Overall")]
    for finding in ("Completeness", "Internal", "External accuracy", "3D points", "Products"):
        assert len(re.findall(rf"^\s*{finding}\s", table, flags=re.MULTILINE)) == 1, finding
    assert table.count("With --model-frame") == 1  # said once, not twice
