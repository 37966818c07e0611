"""``python -m spacerobot stiffening``: the dissertation's robot with and without the
stiffening, its free-floating frequencies at rest and a free transient
(``spacerobot.studies.stiffening``, docs/model.md §11).

The stiffened robot's kernels ship at N = 3 and 5 (``generated/s3``, ``generated/s5``);
at another N they are derived on first use: the command says so first, with an
estimate, and shows the build log.
"""

from __future__ import annotations

from spacerobot.cli.common import Parser, announce_derivations, count, run_reporting_errors

__all__ = ["main"]

#: N of the frequency table.
FREQUENCY_MODES = 5


def main(argv=None):
    """Print the frequency table (N = 5) and the transient table."""
    ap = Parser(
        prog="python -m spacerobot stiffening",
        description="The dissertation's robot with and without the stiffening.",
        expected="the options of --help",
    )
    ap.add_argument("--modes", type=count, nargs="+", default=[3, 5], help="N (default 3 5)")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug, compiles=True)


def _main(args):
    from spacerobot.model.description import Description
    from spacerobot.model.parameters import check_n_modes
    from spacerobot.studies import stiffening

    modes = tuple(check_n_modes(N, "--modes") for N in args.modes)
    announce_derivations(
        "stiffening",
        [
            Description.dissertation(n_modes=N).with_stiffening()
            for N in dict.fromkeys((FREQUENCY_MODES, *modes))
        ],
    )
    pair = stiffening.frequencies(FREQUENCY_MODES)
    rows = stiffening.transient_table(modes)
    print(stiffening.format_tables(pair, rows))
    return 0
