"""Files written atomically: a temporary in the target's folder, then a rename."""
from __future__ import annotations

import os
import tempfile
from typing import Callable


def write_atomically(path: str, write: Callable[[str], None]) -> None:
    """Calls ``write(tmp)`` on a fresh temporary next to ``path``, then renames it onto ``path``.

    The temporary is created exclusively under an unpredictable name (``tempfile.mkstemp``),
    so a symlink planted in the folder is never written through; on any error it is removed
    and ``path`` is left as it was."""
    from ._ccfm import InputError
    if os.path.isdir(path):
        raise InputError(f"{path}: is a directory; cannot write the file there")
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.tmp.{os.getpid()}.")
    try:
        os.close(fd)
        write(tmp)
        # mkstemp makes the file private (0600); an output gets the usual mode.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
