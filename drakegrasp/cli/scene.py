"""The scenario that the scene flags (:func:`~drakegrasp.cli.common.add_scene_flags`) make (Drake layer)."""

from __future__ import annotations

from drakegrasp.errors import InvalidParameterError


def scenario_from_args(args):
    """The Drake scenario of --scene NAME (or --scenario-name) and the placement flags."""
    from drakegrasp.catalog import get_example
    from drakegrasp.cell.scenario import PlanarPose, load_scenario, validate_scenario

    if getattr(args, "scale", None) is not None:
        raise InvalidParameterError(f"--scale {args.scale} applies to --example and images; a scene's part "
                                    "comes from models/ at its own size")
    if args.scene is not None:
        get_example(args.scene)  # unknown names fail here, before Drake loads anything heavy
    scenario = load_scenario(filename=args.scenario, scenario_name=args.scenario_name)
    if args.scene is not None:
        scenario.part = args.scene
    if args.pose is not None:
        scenario.pose = PlanarPose(*args.pose)
    if args.seed is not None:
        scenario.seed, scenario.pose = args.seed, (scenario.pose if args.pose is not None else None)
    if args.fingertip is not None:
        scenario.fingertip = args.fingertip
    validate_scenario(scenario)
    return scenario
