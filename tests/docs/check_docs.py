"""What the Sphinx build cannot see: the README (the repository's landing page,
outside the site) is at most 200 lines and its links resolve, anchors included;
every subcommand the binary lists has its page. (CITATION.cff: python/tests/test_citation.py.)

Usage: check_docs.py SOURCE_DIR CCFM_BINARY
"""
import os
import re
import subprocess
import sys


def slug(heading: str) -> str:
    """GitHub's and MyST's anchor for a heading: lower case, punctuation dropped, spaces as dashes."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: str) -> set[str]:
    with open(path) as f:
        return {slug(m.group(1)) for m in re.finditer(r"^#+ (.+)$", f.read(), re.M)}


def main(root: str, binary: str) -> int:
    errors = []
    readme = os.path.join(root, "README.md")
    text = open(readme).read()
    lines = text.count("\n")
    if lines > 200:
        errors.append(f"README.md: {lines} lines; the landing page keeps to 200 (the rest belongs in docs/)")
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        full = os.path.join(root, path) if path else readme
        if not os.path.exists(full):
            errors.append(f"README.md: link {target}: {path} does not exist")
        elif anchor and full.endswith(".md") and anchor not in anchors(full):
            errors.append(f"README.md: link {target}: {path} has no heading #{anchor}")
    usage = subprocess.run([binary, "--help"], capture_output=True, text=True, check=True).stdout
    commands = re.findall(r"^  (\w+)\s{2,}", usage.split("Subcommands:")[1], re.M)
    if len(commands) < 10:
        errors.append(f"ccfm --help lists {len(commands)} subcommands: the parse of its help is wrong")
    for c in commands:
        if not os.path.exists(os.path.join(root, "docs", "commands", f"{c}.md")):
            errors.append(f"ccfm {c}: no page docs/commands/{c}.md")
    for e in errors:
        print(e)
    print(f"docs checks: {len(errors)} problem(s); README {lines} lines, {len(commands)} command pages")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
