"""``drakegrasp show``: a Drake cell and its plan in Meshcat, live on a port or as one HTML file.

With ``--html`` the command prints its one result line and nothing else: Drake's
INFO log lines (Meshcat's "listening for connections") are dropped while it
works; its warnings are shown once the page is written. A command that fails
prints its one error line only (:func:`drakegrasp.cli.scene.drake_log_deferred`).
"""

from __future__ import annotations

import argparse
import logging
import time

from drakegrasp.cli.common import check_outputs, write_atomically
from drakegrasp.cli.flags import REQUIRED_SCENE_HELP, SCENE_FLAGS, SCENE_USAGE, add_flags

#: Ports ``--port`` takes (TCP; below 1024 needs root).
PORT_RANGE = (1, 65535)


def port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not PORT_RANGE[0] <= value <= PORT_RANGE[1]:
        raise argparse.ArgumentTypeError(f"must be a TCP port from {PORT_RANGE[0]} to {PORT_RANGE[1]}, got {text!r}")
    return value


def add_parser(sub) -> None:
    show = sub.add_parser("show", help="draw a Drake cell and its plan in Meshcat (live, or as static HTML)",
                          usage=SCENE_USAGE.format(command="show"))
    add_flags(show, "--scene", *SCENE_FLAGS, "--html", helps={
        "--scene": REQUIRED_SCENE_HELP, "--html": "write the scene as one self-contained HTML file instead of serving"})
    show.add_argument("--port", type=port, help="Meshcat port when live (default: Drake's first free port)")
    show.add_argument("--source", choices=("camera", "outline"), default="camera",
                      help="draw the plan through the camera (default) or from the part's outline")
    show.set_defaults(run=run)


def _meshcat(port_number):
    """A live Meshcat server; a port it cannot open is one error naming it."""
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.viz.meshcat import start_meshcat

    try:
        return start_meshcat(port_number)
    except RuntimeError as error:
        text = str(error).strip().splitlines()
        where = f"--port {port_number}" if port_number is not None else "Meshcat"
        raise InvalidParameterError(f"{where}: cannot serve: {text[0] if text else 'no free port'}") from None


def run(args) -> int:
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.cli.scene import drake_log_deferred, scenario_from_args
    from drakegrasp.viz.meshcat import show_scenario

    if args.scene is None and args.scenario_name is None:
        raise InvalidParameterError("show needs --scene NAME or --scenario-name NAME")
    check_outputs({"--html": args.html}, inputs={"--scenario": args.scenario})
    if args.html is not None:
        if args.port is not None:
            raise InvalidParameterError(f"--port {args.port} applies to a live Meshcat, not to --html")
        with drake_log_deferred(min_level=logging.WARNING):  # no INFO lines ("Meshcat listening ...")
            scenario = scenario_from_args(args)
            meshcat = _meshcat(None)
            write_atomically(args.html, lambda tmp: show_scenario(scenario, html=tmp, meshcat=meshcat,
                                                                  source=args.source), "--html")
        print(f"scene written to {args.html}")
        return 0
    with drake_log_deferred():
        scenario = scenario_from_args(args)
        meshcat, _ = show_scenario(scenario, meshcat=_meshcat(args.port), source=args.source)
    print(f"Meshcat is serving the scene at {meshcat.web_url()} (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
