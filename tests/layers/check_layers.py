"""Every include of the library points down the layers (docs/architecture.md):
core <- numerics <- model <- {linear, sim} <- nonlinear <- studies <- io.
A file may include its own layer and those below; linear and sim are peers and
do not include each other. Prints each include that breaks this; exit 1 if any."""
import pathlib
import re
import sys

ORDER = {"core": 0, "numerics": 1, "model": 2, "linear": 3, "sim": 3, "nonlinear": 4, "studies": 5, "io": 6}


def layer_of(path: pathlib.Path, root: pathlib.Path):
    parts = path.relative_to(root).parts
    return parts[0] if parts and parts[0] in ORDER else None


def main(source: pathlib.Path) -> int:
    bad = []
    for root in (source / "include" / "ccfm", source / "src"):
        for f in sorted(root.rglob("*.[ch]pp")):
            own = layer_of(f, root)
            if own is None:
                continue
            for target in re.findall(r'#include "([^"]+)"', f.read_text()):
                m = re.match(r"(?:ccfm/)?(\w+)/", target)
                if not m or m.group(1) not in ORDER:
                    continue
                other = m.group(1)
                if ORDER[other] > ORDER[own] or (ORDER[other] == ORDER[own] and other != own):
                    bad.append(f"{f.relative_to(source)} ({own}) includes {target} ({other})")
    for line in bad:
        print(line)
    print(f"layers: {len(bad)} include(s) against the order")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1])))
