"""Sphinx configuration of gearctl's documentation.

Built with ``sphinx-build -W --keep-going -b html docs docs/_build/html``: offline (no
intersphinx; MathJax typesets the equations in the reader's browser), nothing computed at build
time except the CLI reference, which is the ``--help`` text of :func:`gearctl.cli.build_parser`.
"""

import os
import sys
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout documents itself, installed or not

import gearctl  # noqa: E402

project = "gearctl"
author = "the gearctl developers"
copyright = "gearctl developers"  # noqa: A001 (Sphinx's name)
version = release = gearctl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
]

exclude_patterns = ["_build"]
templates_path = ["_templates"]
highlight_language = "text"  # "::" blocks are commands or output; code blocks name their language
html_theme = "alabaster"
html_theme_options = {
    "description": "Nonlinear dynamics and control of gear pairs",
    "fixed_sidebar": True,
    "page_width": "1100px",
    "sidebar_width": "240px",
}
html_sidebars = {"**": ["about.html", "navigation.html", "searchbox.html"]}
html_static_path = []
html_show_sourcelink = False

# API reference: one generated page per public name (docs/api/generated, not kept in git)
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections give the types
numpydoc_show_class_members = False  # autodoc lists the members; numpydoc would add stub tables
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()  # CI checks the docstrings (tests/unit/test_docstrings.py)
suppress_warnings = []


def _text_block(text):
    """A literal block shown as plain text (no syntax highlighting)."""
    block = nodes.literal_block(text=text)
    block["language"] = "text"
    return block


class CliHelp(Directive):
    """``.. gearctl-cli::``: the ``--help`` text of ``gearctl`` and of each command, as literal blocks."""

    has_content = False

    def run(self):
        from gearctl.cli import build_parser

        parser = build_parser()
        sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
        pages = [("gearctl", "gearctl", parser)]
        pages += [(f"gearctl-{name}", f"gearctl {name}", p) for name, p in sub.choices.items()]
        columns = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = "80"  # argparse wraps at the terminal's width; 80 fits the page
        try:
            out = []
            for ident, title, command in pages:
                section = nodes.section(ids=[ident])
                section += nodes.title(text=title)
                section += _text_block(command.format_help())
                out.append(section)
        finally:
            if columns is None:
                os.environ.pop("COLUMNS")
            else:
                os.environ["COLUMNS"] = columns
        return out


def _imported(name):
    """The object a dotted ``gearctl.`` name refers to (a module, or attributes of one), or None."""
    import importlib

    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _documented_alias(app, env, node, contnode):
    """Resolve ``gearctl.X`` (a top-level name) or ``gearctl.a.module.X`` to the page where the same
    object is documented (its subpackage's name), so that the docstrings' references are links."""
    target = node.get("reftarget", "")
    if node.get("refdomain") != "py" or not target.startswith("gearctl."):
        return None
    obj = _imported(target)
    if obj is None:
        return None
    domain = env.get_domain("py")
    short = target.rsplit(".", 1)[-1]
    for name in sorted(domain.objects, key=len):
        if name != target and name.rsplit(".", 1)[-1] == short and _imported(name) is obj:
            return domain.resolve_xref(
                env, node["refdoc"], app.builder, node["reftype"], name, node, contnode
            )
    return None


def setup(app):
    """Register the CLI directive and the resolver of re-exported names."""
    app.add_directive("gearctl-cli", CliHelp)
    app.connect("missing-reference", _documented_alias)
