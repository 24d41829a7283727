"""Generate the ``drakegrasp`` Drake package (meshes, URDF, SDF and directives files) under models/.

Usage: ``python tools/generate_models.py [--check] [--out DIR]``. The output is
deterministic; ``--check`` regenerates into memory and exits with status 1 if
any committed file differs or the package holds a file the generator does not
write (other than the hand-written ones).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from drakegrasp import modelgen  # noqa: E402


def stale_files(root: Path) -> list[str]:
    """Package-relative paths under ``root`` that differ from the generator's output, or are extra."""
    generated = modelgen.generated_files()
    stale = [rel for rel, text in generated.items()
             if not (root / rel).is_file() or (root / rel).read_text() != text]
    committed = {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()}
    return stale + sorted(committed - set(generated) - set(modelgen.HAND_WRITTEN))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "models", help="package folder (default: models/)")
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    if args.check:
        stale = stale_files(args.out)
        for rel in stale:
            print(f"stale: {rel}", file=sys.stderr)
        return 1 if stale else 0
    for path in modelgen.write_models(args.out):
        print(path.relative_to(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
