"""The ``reproduce`` command: a thesis result, published against computed.

``reproduce list`` names every reproduction, ``reproduce ID`` (or ``all``) runs it with
the published numbers beside the computed ones and, with ``--out``, writes the report.
It parses, calls :mod:`resvib.thesis` and prints.
"""

from __future__ import annotations

from ..errors import ResvibError
from .common import executor, parallel_options, print_json

__all__ = ["add_commands"]


def _cmd_reproduce(args) -> int:
    from ..thesis import report, reproduce

    if args.id == "list":
        if args.out is not None:
            raise ResvibError("--out: 'list' writes no report")
        if args.json:
            print_json([{"id": i, "title": t} for i, t in reproduce.ids()], args)
            return 0
        for identifier, title in reproduce.ids():
            print(f"{identifier:<18} {title}")
        return 0
    targets = [i for i, _ in reproduce.ids()] if args.id == "all" else [args.id]
    if args.id != "all":
        reproduce.check_id(args.id)
    with executor(args) as pool:
        results = reproduce.run_many(targets, pool, figures=args.out is not None)
    if args.out is not None:
        report.write_report(results, args.out)
    if args.json:
        data = [r.to_dict() for r in results]
        print_json(data if args.id == "all" else data[0], args)
        return 0
    for rep in results:
        print(rep)
        print()
    print(report.summary(results))
    if args.out is not None:
        print(f"report written to {args.out}/")
    return 0


def add_commands(sub) -> None:
    """Add ``reproduce`` to the subcommands.

    Parameters
    ----------
    sub : argparse subparsers
        The ``resvib`` command's subcommands.
    """
    rep = sub.add_parser("reproduce", help="a thesis result: published vs computed",
                         description="Reproduce a thesis table, figure or equation. "
                         "ID is one of `resvib reproduce list`, or all.")
    rep.add_argument("id", metavar="ID", help="reproduction ID, 'list' or 'all'")
    parallel_options(rep, "reproductions")
    rep.add_argument("--json", action="store_true", help="print JSON")
    rep.add_argument("--out", metavar="DIR", help="write Markdown, CSV and PNG files here "
                     "(all or nothing; results already in DIR are kept)")
    rep.set_defaults(run=_cmd_reproduce)
