"""The ``ccfm-run`` directive: a command's real output, run when the docs are built.

    ```{ccfm-run} analyze --set vehicle.3.tau=0.45
    :exit: 0          (the exit code it must end with; another one fails the build)
    :stderr:          (show standard error too, after standard output)
    :max-lines: 40    (keep the first lines only, saying how many were left out)
    ```

Each command runs in one scratch folder per build, in which ``examples/`` is the
repository's, so ``--out DIR`` writes there and never into the sources. A page
therefore shows what the binary it documents prints, and a change to the
output that the page does not expect (a failure, a different exit code) fails
the build instead of leaving the page wrong.
"""
from __future__ import annotations

import os
import shlex
import subprocess
import tempfile

from docutils import nodes
from docutils.parsers.rst import Directive, directives
from sphinx.errors import ExtensionError

_scratch: str | None = None


def _scratch_dir() -> str:
    global _scratch
    if _scratch is None:
        _scratch = tempfile.mkdtemp(prefix="ccfm-docs-")
        os.symlink(os.path.join(os.environ["CCFM_SOURCE_DIR"], "examples"), os.path.join(_scratch, "examples"))
    return _scratch


class CcfmRun(Directive):
    has_content = False
    required_arguments = 1
    final_argument_whitespace = True
    option_spec = {"exit": directives.nonnegative_int, "stderr": directives.flag,
                   "max-lines": directives.positive_int}

    def run(self):
        args = shlex.split(self.arguments[0])
        binary = os.environ.get("CCFM_BINARY")
        if not binary:
            raise self.error("ccfm-run: CCFM_BINARY is not set "
                             "(build the docs with `cmake --build build --target docs`)")
        # argv[0] "ccfm", so that usage lines read as a user types them.
        done = subprocess.run(["ccfm", *args], executable=binary, cwd=_scratch_dir(), capture_output=True,
                              text=True, timeout=300, env={**os.environ, "COLUMNS": "100"})
        want = self.options.get("exit", 0)
        if done.returncode != want:
            raise ExtensionError(f"ccfm-run: `ccfm {self.arguments[0]}` exited {done.returncode}, the page expects "
                                 f"{want}:\n{done.stderr}")
        text = done.stdout
        if "stderr" in self.options and done.stderr:
            text = (text + ("\n" if text and not text.endswith("\n") else "") + done.stderr)
        lines = text.rstrip("\n").split("\n")
        keep = self.options.get("max-lines")
        if keep and len(lines) > keep:
            lines = lines[:keep] + [f"... ({len(lines) - keep} more lines)"]
        shown = "$ ccfm " + self.arguments[0] + "\n" + "\n".join(lines)
        block = nodes.literal_block(shown, shown)
        block["language"] = "text"
        return [block]


def setup(app):
    app.add_directive("ccfm-run", CcfmRun)
    return {"parallel_read_safe": True, "version": "1"}
