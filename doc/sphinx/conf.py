"""Sphinx configuration of the CellFlow user guide.

Built by ``cmake --build build --target doc`` into ``build/doc/html``, with
``PYTHONPATH=build/python`` so that autodoc imports the built package. The
guide's chapters are the Markdown files in ``doc/`` and the README, pulled in
with MyST ``{include}`` directives: they are not copied.
"""

import cellflow

project = "CellFlow"
author = "The CellFlow developers"
copyright = "CellFlow developers"
release = cellflow.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
templates_path = []

# The docstrings use numpy-style sections (Parameters / Returns with dashes).
# The Google-style parser is off: it would read "Example::" as a section header
# and drop the literal block that follows.
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False
# One entry for "ks, kslin, kb : float" instead of the same text for each name.
napoleon_use_param = False

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # the package has no annotations; the docstrings say the types
autoclass_content = "class"

myst_heading_anchors = 3

html_theme = "sphinx_rtd_theme"
html_title = f"CellFlow {release}"
html_show_sourcelink = False
html_theme_options = {"navigation_depth": 3}


def _napoleon_except_attributes(app, what, name, obj, options, lines):
    """Napoleon, but not on attributes and properties: it would read a first
    line "Direction of the force/flow: z (axial) ..." as "type: description".
    CellFlow's attribute and property docstrings are plain sentences."""
    from sphinx.ext.napoleon import _process_docstring
    if what not in ("attribute", "data", "property"):
        _process_docstring(app, what, name, obj, options, lines)


def setup(app):
    from sphinx.ext.napoleon import _process_docstring
    listeners = app.events.listeners["autodoc-process-docstring"]
    for listener in [entry for entry in listeners if entry.handler is _process_docstring]:
        app.disconnect(listener.id)
    app.connect("autodoc-process-docstring", _napoleon_except_attributes)
