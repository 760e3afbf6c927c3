"""The README as a new user reads it (issue 27): its command summary names every option of every
command, and its Quick start is the two commands, then files that those commands write."""
import re
from pathlib import Path

import click
import pytest

from cosim.cli import main

README = (Path(__file__).resolve().parents[2] / "README.md").read_text()


def section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start:end if end > 0 else None]


@pytest.mark.parametrize("command", sorted(main.commands))
def test_the_command_summary_names_every_option_of_every_command(command):
    summary = section("Command line")
    assert f"`cosim {command}" in summary
    missing = [option.opts for option in main.commands[command].params
               if isinstance(option, click.Option) and not any(
                   re.search(re.escape(name) + r"(?![\w-])", summary) for name in option.opts + option.secondary_opts
                   if name.startswith("--"))]
    assert missing == [], f"cosim {command}: the README's command summary lacks {missing}"


def test_the_quick_start_is_two_commands_then_what_to_open(paper_study):
    quick = section("Quick start")
    commands = re.findall(r"```sh\n(.*?)```", quick, flags=re.S)
    assert [c.splitlines() for c in commands] == [["python -m pip install .", "cosim run scenarios/paper.yaml"]]
    named = re.findall(r"`(results/[^`\s]+)`", quick)
    assert "results/paper/report.md" in named and len(named) >= 5
    root = paper_study.parent  # the study's scratch copy of the project
    assert [name for name in named if not (root / name).is_file()] == []
