"""The scenario that the scene flags (:func:`~drakegrasp.cli.common.add_scene_flags`) make (Drake layer),
and Drake's log messages while a scene is built."""

from __future__ import annotations

import contextlib
import logging

from drakegrasp.errors import InvalidParameterError

#: Name of pydrake's Python logger (its C++ spdlog messages go through it).
DRAKE_LOGGER = "drake"


def scenario_from_args(args):
    """The Drake scenario of --scene NAME (or --scenario-name) and the placement flags."""
    import os
    import stat

    from drakegrasp.catalog import get_example

    if args.scenario is not None:  # a pipe or device would be waited on or read without end
        try:
            mode = os.stat(args.scenario).st_mode
        except OSError as error:
            raise InvalidParameterError(f"--scenario {args.scenario!r}: {error.strerror or error}") from None
        if not stat.S_ISREG(mode):
            raise InvalidParameterError(f"--scenario {args.scenario!r} is not a regular file (a folder, pipe or "
                                        "device)")
    from drakegrasp.cell.scenario import PlanarPose
    from drakegrasp.cell.scenario_loading import load_scenario, validate_scenario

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


class _Kept(logging.Handler):
    """Keeps the records it is given."""

    def __init__(self):
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@contextlib.contextmanager
def drake_log_deferred(min_level: int = logging.NOTSET):
    """Hold Drake's log messages while a scene is built and planned.

    When the block ends normally they are logged as usual (those at ``min_level`` or above);
    when it raises (a broken model file, a bad scenario) they are dropped: the error, one line,
    says what went wrong, and Drake's parser warnings about the same file would only add lines.
    """
    logger = logging.getLogger(DRAKE_LOGGER)
    kept = _Kept()
    handlers, propagate = logger.handlers[:], logger.propagate
    logger.handlers, logger.propagate = [kept], False
    try:
        yield
    finally:
        logger.handlers, logger.propagate = handlers, propagate
    for record in kept.records:  # reached only when the block did not raise
        if record.levelno >= min_level:
            logger.handle(record)
