import os
import sys

# Importable from the build tree (ctest sets PYTHONPATH; this covers a bare `pytest`).
here = os.path.dirname(__file__)
build = os.path.join(here, "..", "..", "build", "python")
if os.path.isdir(build) and build not in sys.path:
    sys.path.insert(0, os.path.abspath(build))
