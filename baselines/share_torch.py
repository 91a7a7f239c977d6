"""Give the baselines environment the main environment's torch instead of a second copy.

    python baselines/share_torch.py --from .venv --to .venv-baselines

torch with its CUDA libraries is about 3 GB on PyPI; ``.venv`` has it already. For every
distribution of that family in ``FROM`` (``torch``, ``triton``, ``nvidia-*``, ``cuda-*``)
this links its top-level packages into ``TO``'s site-packages and copies its ``.dist-info``
without ``RECORD``, so pip in ``TO`` sees torch installed (and will not download it), and
cannot uninstall it: an uninstall through a link would delete ``FROM``'s files, and pip
refuses to uninstall a distribution without ``RECORD``. Nothing in ``FROM`` is changed.

Exit 0 when linked, 3 when ``FROM`` has no torch for ``TO``'s Python version (the caller
then lets pip install torch itself); any other error exits 1 with a message.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
from pathlib import Path

#: Distributions shared with the main environment (normalised names).
SHARED = re.compile(r"^(torch|triton|nvidia-.*|cuda-.*)$")
EXIT_NO_TORCH = 3


def normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def site_packages(venv: Path) -> Path:
    """``VENV/lib/pythonX.Y/site-packages`` for this interpreter's X.Y."""
    return venv / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"


def shared_dists(src: Path) -> dict[str, Path]:
    """Normalised name -> .dist-info folder of every shared distribution in ``src``."""
    out = {}
    for info in src.glob("*.dist-info"):
        name = normalise(info.name[: -len(".dist-info")].rsplit("-", 1)[0])
        if SHARED.match(name):
            out[name] = info
    return out


def top_levels(info: Path) -> set[str]:
    """Top-level entries of site-packages a distribution installed (from its RECORD)."""
    record = info / "RECORD"
    if not record.is_file():
        raise SystemExit(f"share_torch: {info} has no RECORD: cannot tell what it installed")
    tops = set()
    for line in record.read_text().splitlines():
        first = line.split(",", 1)[0].split("/", 1)[0]
        if first and first != ".." and not first.endswith(".dist-info"):
            tops.add(first)
    return tops


def link(src: Path, dst: Path) -> list[str]:
    """Link the shared distributions of ``src`` into ``dst``; the names linked."""
    dists = shared_dists(src)
    if "torch" not in dists:
        return []
    dst.mkdir(parents=True, exist_ok=True)
    for _name, info in sorted(dists.items()):
        for top in sorted(top_levels(info)):
            target, here = src / top, dst / top
            if here.is_symlink() or here.exists():
                if here.is_symlink() and here.resolve() == target.resolve():
                    continue
                raise SystemExit(f"share_torch: {here} exists and is not a link to {target}; "
                                 "remove the baselines environment and run make baselines again")  # fmt: skip
            here.symlink_to(target.resolve())
        copy = dst / info.name
        if copy.exists():
            shutil.rmtree(copy)
        shutil.copytree(info, copy, ignore=shutil.ignore_patterns("RECORD"))
    return sorted(dists)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])  # fmt: skip
    p.add_argument("--from", dest="src", required=True, help="the main venv (.venv)")
    p.add_argument("--to", dest="dst", required=True, help="the baselines venv")
    args = p.parse_args(argv)
    src, dst = site_packages(Path(args.src)), site_packages(Path(args.dst))
    if not src.is_dir():
        print(f"share_torch: {src} does not exist (no Python "
              f"{sys.version_info[0]}.{sys.version_info[1]} venv at {args.src})", file=sys.stderr)  # fmt: skip
        return EXIT_NO_TORCH
    names = link(src, dst)
    if not names:
        print(f"share_torch: no torch in {src}", file=sys.stderr)
        return EXIT_NO_TORCH
    print(f"share_torch: {len(names)} distributions from {src} linked into {dst}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
