"""CITATION.cff: the fields a citation needs, and the version the build has."""
import os
import re

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_citation_names_the_software_its_version_and_the_paper():
    text = open(os.path.join(ROOT, "CITATION.cff")).read()
    for key in ("cff-version", "message", "title", "authors", "version", "references"):
        assert re.search(rf"^{key}:", text, re.M), key
    cmake = open(os.path.join(ROOT, "CMakeLists.txt")).read()
    version = re.search(r"project\(ccfm VERSION (\S+)", cmake).group(1)
    assert re.search(rf"^version: {re.escape(version)}$", text, re.M), f"CITATION.cff's version is not {version}"
    assert "Stability, convergence and Hopf bifurcation analyses of the classical car-following model" in text
