"""Generate the ``drakegrasp`` Drake package (meshes, URDF, SDF files) under drakegrasp/models/.

Usage: ``python tools/generate_models.py [--check] [--out DIR]``. The output is
deterministic; ``--check`` regenerates into memory and exits with status 1 if
any committed file differs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from drakegrasp.scene import model_files  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "drakegrasp" / "models",
                        help="package directory to write (default: drakegrasp/models)")
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    if args.check:
        stale = [rel for rel, text in model_files.generated_files().items()
                 if not (args.out / rel).is_file() or (args.out / rel).read_text() != text]
        for rel in stale:
            print(f"stale: {rel}", file=sys.stderr)
        return 1 if stale else 0
    for path in model_files.write_models(args.out):
        print(path.relative_to(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
