"""``drakegrasp show``: a Drake cell and its plan in Meshcat, live on a port or as one HTML file."""

from __future__ import annotations

import time

from drakegrasp.cli.common import add_scene_flags, check_output_path, write_atomically



def add_parser(sub) -> None:
    show = sub.add_parser("show", help="draw a Drake cell and its plan in Meshcat (live, or as static HTML)")
    show.add_argument("--scene", metavar="NAME", help="part or built-in example on the table")
    add_scene_flags(show)
    show.add_argument("--html", metavar="FILE", help="write one self-contained HTML file instead of serving")
    show.add_argument("--port", type=int, help="Meshcat port when live (default: Drake's first free port)")
    show.add_argument("--source", choices=("camera", "outline"), default="camera",
                      help="draw the plan through the camera (default) or from the part's outline")
    show.set_defaults(run=run)


def run(args) -> int:
    from drakegrasp.errors import InvalidParameterError
    from drakegrasp.cli.scene import scenario_from_args
    from drakegrasp.viz.meshcat import show_scenario, start_meshcat

    if args.scene is None and args.scenario_name is None:
        raise InvalidParameterError("show needs --scene NAME or --scenario-name NAME")
    check_output_path(args.html, "--html")
    scenario = scenario_from_args(args)
    if args.html is not None:
        write_atomically(args.html, lambda tmp: show_scenario(scenario, html=tmp, source=args.source))
        print(f"scene written to {args.html}")
        return 0
    meshcat, _ = show_scenario(scenario, meshcat=start_meshcat(args.port), source=args.source)
    print(f"Meshcat is serving the scene at {meshcat.web_url()} (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
