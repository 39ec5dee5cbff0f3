"""Sphinx configuration of sailcore's documentation site (``sphinx-build -W docs docs/_build``).

The site is the docs/*.md chapters (MyST Markdown, with their figures) and an API
reference built by autodoc from the installed package: the docstrings ``help()`` shows,
the Rust handles' included (autodoc imports ``sailcore._core``).  napoleon reads the
"Parameters" sections; the doctest builder runs every ``>>>`` example of the reference
(``sphinx-build -b doctest``).  Warnings are errors in CI (``-W``).
"""

project = "sailcore"
author = "the sailcore authors"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.doctest", "myst_parser"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "figures/*.py", "README.md"]
html_theme = "alabaster"
html_static_path: list = []
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the signatures carry the defaults; the stubs' types stay in _core.pyi
autodoc_inherit_docstrings = False
napoleon_numpy_docstring = True
napoleon_google_docstring = False
# the "types" of these docstrings are prose ("a ModalBody, or a Model to share"): not cross-referenced
napoleon_use_param = False
napoleon_use_rtype = False
myst_heading_anchors = 3
# The chapters link to files outside the site (ARCHITECTURE.md, examples/*.py, the sources):
# those links cannot resolve inside it and are not errors.
suppress_warnings = ["myst.xref_missing"]
doctest_global_setup = "import numpy as np\nimport sailcore"


def _plain_bars(app, what, name, obj, options, lines):
    """Docstrings are written for ``help()``: formulas use |x| for a norm, which reST would
    read as a substitution; escape the bars (reST tables are not used in docstrings)."""
    for i, line in enumerate(lines):
        if "|" in line and not line.lstrip().startswith("+-"):
            lines[i] = line.replace("|", r"\|")


def setup(app):
    app.connect("autodoc-process-docstring", _plain_bars)
