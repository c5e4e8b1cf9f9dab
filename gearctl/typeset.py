r"""Equations for the report as inline SVG: vector glyph outlines sized in ``em``, never clipped.

A formula in LaTeX (the rows of :func:`gearctl.model.export.latex`) is laid out by
matplotlib's mathtext into glyph outlines (:class:`matplotlib.textpath.TextPath`) and written
as one SVG ``<path>``. Its ``viewBox`` holds every outline point (Bezier control points
too) plus a margin, so no glyph (the numerator of :math:`2\pi/\Omega`, a descender) is
cut; its width, height and
vertical offset are given in ``em`` of the font size the outlines were drawn at, so the
formula is as large as the text around it on any screen, and its baseline sits on the line's.

A row wider than a line is broken (:func:`wrap`) where a line break reads well: after a
comma of a list or before a ``+`` or ``-`` of a sum, only outside any ``{...}`` group, each
piece typeset on its own line. Delimiters sized by ``\left``/``\right`` become plain ones in
a broken row, since their pairs may fall on different lines.
"""

import functools
import html
import re

SIZE = 10.0
"""Font size of the outlines, in SVG user units: 1 em = ``SIZE`` units."""

PAD = 0.12
"""Margin around the outlines, in em."""

FILL = 0.95
"""A broken line is filled to this fraction of the widest line (the sum of its pieces' widths
estimates its width; the margin covers the spacing mathtext adds between them)."""


def _path(tex: str):
    """The glyph outlines of ``$tex$`` (baseline at y = 0, units of :data:`SIZE`)."""
    import matplotlib
    from matplotlib.textpath import TextPath

    with matplotlib.rc_context({"mathtext.fontset": "cm"}):
        return TextPath((0, 0), f"${tex}$", size=SIZE)


def width_em(tex: str) -> float:
    """The width of the typeset formula ``tex``.

    Parameters
    ----------
    tex : str
        A formula in mathtext's LaTeX subset (no ``$``).

    Returns
    -------
    float
        Its width, in em.
    """
    return _width(tex)


@functools.lru_cache(maxsize=1024)
def _width(tex):
    """The advance width of the layout (no outlines built: a parse only)."""
    import matplotlib
    from matplotlib.font_manager import FontProperties
    from matplotlib.mathtext import MathTextParser

    with matplotlib.rc_context({"mathtext.fontset": "cm"}):
        width = MathTextParser("path").parse(f"${tex}$", 72, FontProperties(size=SIZE))[0]
    return float(width) / SIZE


def _extent(path):
    """(x0, y0, x1, y1) of the outlines' vertices and control points: a box that holds every
    curve (a Bezier curve lies in the hull of its control points)."""
    from matplotlib.path import Path

    codes = path.codes
    v = path.vertices if codes is None else path.vertices[codes != Path.CLOSEPOLY]
    (x0, y0), (x1, y1) = v.min(axis=0), v.max(axis=0)
    return float(x0), float(y0), float(x1), float(y1)


def _d(path) -> str:
    """The SVG path data of a matplotlib path, y flipped (SVG's y grows downwards)."""
    from matplotlib.path import Path

    out = []
    for verts, code in path.iter_segments(curves=True, simplify=False):
        xy = " ".join(f"{x:.3f} {-y:.3f}" for x, y in verts.reshape(-1, 2))
        if code == Path.MOVETO:
            out.append(f"M{xy}")
        elif code == Path.LINETO:
            out.append(f"L{xy}")
        elif code == Path.CURVE3:
            out.append(f"Q{xy}")
        elif code == Path.CURVE4:
            out.append(f"C{xy}")
        elif code == Path.CLOSEPOLY:
            out.append("Z")
    return "".join(out)


def svg(tex: str, label: str | None = None) -> str:
    """The formula ``tex`` as an inline ``<svg>`` element, sized in em.

    Parameters
    ----------
    tex : str
        A formula in mathtext's LaTeX subset (no ``$``).
    label : str, optional
        Its text alternative (default: ``tex``).

    Returns
    -------
    str
        The element: ``width``/``height`` in em, ``viewBox`` the outlines' extent plus
        :data:`PAD`, ``vertical-align`` putting its baseline on the text's.
    """
    path = _path(tex)
    ex0, ey0, ex1, ey1 = _extent(path)
    pad = PAD * SIZE
    x0, x1 = ex0 - pad, ex1 + pad
    y0, y1 = min(ey0, 0.0) - pad, ey1 + pad  # y up; the box keeps the baseline
    w, h = x1 - x0, y1 - y0
    alt = html.escape(label if label is not None else tex)
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" role="img" aria-label="{alt}" '
        f'width="{w / SIZE:.3f}em" height="{h / SIZE:.3f}em" '
        f'viewBox="{x0:.3f} {-y1:.3f} {w:.3f} {h:.3f}" '
        f'style="vertical-align:{y0 / SIZE:.3f}em"><title>{alt}</title>'
        f'<path d="{_d(path)}" fill="currentColor"/></svg>'
    )


_GROUP = re.compile(r"\\(left|right)(\\[A-Za-z]+|.)")


def plain_delimiters(tex: str) -> str:
    r"""``tex`` with ``\left(`` and ``\right)`` (any sized delimiter) as plain ones.

    Parameters
    ----------
    tex : str
        A formula.

    Returns
    -------
    str
        The formula, ``\left.`` and ``\right.`` dropped.
    """
    return _GROUP.sub(lambda m: "" if m.group(2) == "." else m.group(2), tex)


def _breaks(tex):
    """Pieces of ``tex`` between the break points outside ``{...}``: after ``", "``, before
    ``" + "`` / ``" - "``."""
    pieces, depth, start, i = [], 0, 0, 0
    while i < len(tex):
        c = tex[i]
        if c == "\\":  # a command or an escaped character: skip it whole
            i += 2
            continue
        depth += (c == "{") - (c == "}")
        if depth == 0 and tex.startswith(", ", i):
            pieces.append(tex[start : i + 2])
            start = i = i + 2
            continue
        if depth == 0 and i > start and (tex.startswith(" + ", i) or tex.startswith(" - ", i)):
            pieces.append(tex[start:i])
            start = i = i + 1
            continue
        i += 1
    pieces.append(tex[start:])
    return [p for p in pieces if p.strip()]


def wrap(tex: str, max_em: float = 40.0) -> list[str]:
    """``tex`` broken into lines of at most ``max_em`` where possible (see the module).

    Parameters
    ----------
    tex : str
        A formula in mathtext's LaTeX subset (no ``$``).
    max_em : float
        The widest line, in em.

    Returns
    -------
    list of str
        The lines (one: ``tex`` unchanged, when it fits). A piece that alone is wider than
        ``max_em`` stays one line. Each piece is measured once: the lines are filled by the
        sum of their pieces' widths, to :data:`FILL` of ``max_em``.
    """
    pieces = _breaks(plain_delimiters(tex))
    widths = [width_em(p) for p in pieces]  # short parses; a line's width is about their sum
    if len(pieces) < 2 or sum(widths) <= max_em:
        return [tex]
    lines, line, used = [], "", 0.0
    for piece, w in zip(pieces, widths):
        if line and used + w > FILL * max_em:
            lines.append(line.rstrip())
            line, used = piece.lstrip(), w
        else:
            line, used = line + piece, used + w
    lines.append(line.rstrip())
    return lines


def equation_html(tex: str, max_em: float = 40.0) -> str:
    """One displayed formula: its lines (:func:`wrap`) as inline SVG, later lines indented.

    Parameters
    ----------
    tex : str
        A formula in mathtext's LaTeX subset (no ``$``).
    max_em : float
        The widest line, in em.

    Returns
    -------
    str
        A ``<div class="eq">`` with one ``<div>`` per line.
    """
    lines = wrap(tex, max_em)
    rows = "".join(
        f'<div style="margin-left:{0 if i == 0 else 3}em">{svg(line, tex if i == 0 else line)}</div>'
        for i, line in enumerate(lines)
    )
    return f'<div class="eq">{rows}</div>'
