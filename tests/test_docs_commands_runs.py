"""The simulations among the commands of README.md and docs/*.md (test_docs_commands.py has
the rule that finds them, the others, and the table of what is shortened and why)."""

import pytest
from test_docs_commands import COMMANDS, check, is_run


@pytest.mark.parametrize("command", [c for c in COMMANDS if is_run(c)], ids=lambda c: c.id)
def test_run_as_the_text_says(command):
    check(command)
