"""The drakegrasp command line: parse, call the API, print; one module per subcommand.

``drakegrasp plan`` runs the core only (no pydrake import) unless it plans a
scene; ``bench`` measures the planners side by side; ``show`` loads the Drake
layer. Bad input exits with status 2 and one line on stderr.
"""

from __future__ import annotations

import os
import sys
from typing import Optional

from drakegrasp.cli import bench, execute, plan, show, suite, verify
from drakegrasp.cli.common import EXIT_BAD_INPUT, Parser, UsageError
from drakegrasp.errors import DrakeGraspError

#: The subcommands, each a module with ``add_parser(subparsers)`` that sets ``run``.
SUBCOMMANDS = (plan, bench, show, execute, suite, verify)


def build_parser() -> Parser:
    parser = Parser(prog="drakegrasp", description="Optimal immobilizing grasps of 2.5D parts, verified in Drake.")
    sub = parser.add_subparsers(dest="command", parser_class=Parser, required=True)
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Optional[list[str]] = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "default_heap", False):
            from drakegrasp.heap import keep_freed_memory

            args.freed_memory_kept = keep_freed_memory()
        return int(args.run(args) or 0)
    except UsageError as error:
        print(str(error), file=sys.stderr)
        return EXIT_BAD_INPUT
    except DrakeGraspError as error:
        print(f"drakegrasp: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
