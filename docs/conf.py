"""Sphinx configuration of ccfm's documentation site (built by `cmake --build build --target docs`)."""
import os
import sys

from sphinx_gallery.sorting import FileNameSortKey

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "_ext"))

project = "ccfm"
author = "The ccfm developers"
copyright = "2026, the ccfm developers"
version = release = os.environ.get("CCFM_VERSION", "0.1.0")

extensions = [
    "myst_parser",
    "breathe",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
    "ccfm_run",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "Doxyfile.in", "gallery/README.md"]
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = f"ccfm {release}"
html_static_path = []

# The C++ API from Doxygen's XML of include/ccfm (cmake/docs.cmake sets the path).
breathe_projects = {"ccfm": os.environ.get("CCFM_DOXYGEN_XML", "doxygen/xml")}
breathe_default_project = "ccfm"
breathe_default_members = ("members",)

# The Python API from the package's numpydoc-style docstrings.
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_numpy_docstring = True
napoleon_google_docstring = False

# The tutorials: sphinx-gallery executes every script when the site is built, and
# a script that raises (its asserted numbers included) fails the build.
sphinx_gallery_conf = {
    "examples_dirs": ["tutorial_scripts"],
    "gallery_dirs": ["tutorials"],
    "filename_pattern": r"/tutorial_",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": FileNameSortKey,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "plot_gallery": "True",
}
