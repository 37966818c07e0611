"""The command-line programs: ``python -m spacerobot.sim`` (``sim``), ``python -m
spacerobot.sweep`` (``sweep``) and ``python -m spacerobot`` (``summary``), with what they share
(``common``: the parser and one-line errors; ``progress``: progress reports).

Only this layer parses arguments and prints.
"""
