"""Every public name has a place in the documentation's API pages, and every study figure a caption.

The public names are enumerated as in ``test_public_api.py``: ``gearctl.__all__`` and the
``__all__`` of each subpackage. A name is documented when an ``autosummary`` table or an
``automodule ... :members:`` list of ``docs/api/*.rst`` names it under its module, or (for the
top-level names) when ``docs/api/gearctl.rst`` points it to such a documented object. A new public
name without docs fails here, before the site silently lacks it.
"""

import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import gearctl

DOCS = Path(__file__).resolve().parents[2] / "docs"
API = DOCS / "api"
RESULTS = DOCS.parent / "studies" / "results"


def _subpackages():
    """``(name, module)`` of every subpackage of ``gearctl`` that declares ``__all__``."""
    for info in pkgutil.walk_packages(gearctl.__path__, "gearctl."):
        if info.ispkg:
            module = importlib.import_module(info.name)
            if hasattr(module, "__all__"):
                yield info.name, module


def _documented():
    """Full names listed in the API pages, and the modules documented with all their members."""
    names, whole_modules = set(), set()
    for page in API.glob("*.rst"):
        module, in_table = None, False
        for line in page.read_text().splitlines():
            if m := re.match(r"\.\. (?:automodule|currentmodule):: (\S+)", line):
                module, in_table = m.group(1), False
            elif line.startswith(".. autosummary::"):
                in_table = True
            elif m := re.match(r"\.\. (?:data|function|class):: (\S+)", line):
                names.add(m.group(1))
            elif m := re.match(r"\s+:members:(.*)$", line):
                listed = [n.strip() for n in m.group(1).split(",") if n.strip()]
                names.update(f"{module}.{n}" for n in listed)
                if not listed:
                    whole_modules.add(module)
            elif in_table and (m := re.match(r"   ~?([A-Za-z_][\w.]*)\s*$", line)):
                entry = m.group(1)
                names.add(entry if entry.startswith("gearctl.") else f"{module}.{entry}")
            elif in_table and line and not line.startswith(" "):
                in_table = False
    return names, whole_modules


DOCUMENTED, WHOLE_MODULES = _documented()


@pytest.mark.parametrize("package", [name for name, _ in _subpackages()])
def test_every_subpackage_name_is_in_the_api_pages(package):
    module = importlib.import_module(package)
    missing = [n for n in module.__all__ if f"{package}.{n}" not in DOCUMENTED]
    assert not missing, (
        f"add these to docs/api/*.rst (an autosummary table of {package}): {missing}"
    )


def test_every_top_level_name_points_to_documented_object():
    text = (API / "gearctl.rst").read_text()
    rows = dict(
        re.findall(r"\* - ``gearctl\.(\w+)``\n\s+- .*?:(?:py:obj|mod|data):`([\w.]+)`", text)
    )
    problems = []
    for name in gearctl.__all__:
        if name not in rows:
            problems.append(f"gearctl.{name}: no row in docs/api/gearctl.rst")
            continue
        target = rows[name]
        if name == "waveforms":
            ok = target == "gearctl.model.waveforms" and target in WHOLE_MODULES
        elif name == "__version__":
            ok = target in DOCUMENTED
        else:
            module, _, attr = target.rpartition(".")
            obj = getattr(importlib.import_module(module), attr)
            ok = obj is getattr(gearctl, name) and (
                target in DOCUMENTED or (module in WHOLE_MODULES and obj.__module__ == module)
            )
        if not ok:
            problems.append(f"gearctl.{name} -> {target}: not documented there")
    assert not problems, "\n".join(problems)


def test_the_enumeration_sees_the_api():
    assert "gearctl.orbits.find_orbit" in DOCUMENTED  # the parser reads the tables
    assert len(DOCUMENTED) > 100


def test_every_study_figure_is_in_the_gallery_with_a_caption():
    text = (DOCS / "gallery.rst").read_text()
    figures = re.findall(
        r"^\.\. figure:: \.\./studies/results/(\S+\.png)\n((?:\n|   .*\n)*)", text, re.M
    )
    shown = {name: body for name, body in figures}
    pngs = sorted(p.name for p in RESULTS.glob("*.png"))
    missing = [p for p in pngs if p not in shown]
    assert not missing, f"add these to docs/gallery.rst with a caption: {missing}"
    gone = [name for name in shown if not (RESULTS / name).exists()]
    assert not gone, f"docs/gallery.rst shows figures that no study writes: {gone}"
    bare = [name for name, body in shown.items() if len(body.split()) < 8]
    assert not bare, f"give these figures a caption (what it shows, which study): {bare}"
