"""Writing figures to files: :func:`save_figure` writes one ``Figure`` as a PNG and a PDF
cropped to the drawing (what ``bench plot`` and ``benchmark.reporting.save_plots`` write), and
:func:`slug` turns a label into a file-name stem."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl
import matplotlib.image
import numpy as np
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from .. import atomic

#: Resolution of the saved PNG (dots per inch) and the border kept around the drawing (in).
PNG_DPI = 130
PAD_INCHES = 0.1


def save_figure(fig: Figure, folder: Path, stem: str) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.pdf`` in ``folder`` (atomically), both cropped
    to the drawing plus a 0.1 in border, and return the paths.

    ``savefig(bbox_inches="tight")`` lays the figure out twice per format (once to measure,
    once to draw), four passes per figure and most of ``bench plot``'s time. Here one Agg
    pass at the PNG's resolution both measures the tight box and is the PNG (cropped from its
    pixel buffer, the border outside the canvas filled with the figure's colour), and the PDF
    is drawn once with that box (measured with Agg's text metrics, which the 0.1 in border
    absorbs): two passes, the same pictures. Only a drawing that itself reaches past the
    canvas (e.g. rotated tick labels below it) costs a second PNG pass.
    """
    png, pdf = folder / f"{stem}.png", folder / f"{stem}.pdf"
    with atomic.atomic_path(png) as tmp_png, atomic.atomic_path(pdf) as tmp_pdf:
        _draw_cropped(fig, tmp_png, tmp_pdf)
    return [png, pdf]


#: a figure to draw and save: file stem, a function returning the ``Figure``, its positional
#: and keyword arguments (plain data, so that the figure can be drawn in another process)
FigureSpec = tuple[str, Callable[..., Figure], tuple[Any, ...], Mapping[str, Any]]

#: fewer figures than this are drawn in the calling process (starting workers costs more)
PARALLEL_MIN_FIGURES = 3


def save_figures(
    specs: Sequence[FigureSpec], folder: Path, workers: int | None = None
) -> list[Path]:
    """Draw each figure of ``specs`` and :func:`save_figure` it in ``folder``; the paths, in
    the order of ``specs``. Several figures are drawn in ``workers`` processes (default: the
    CPUs this process may use; the same files as drawn here)."""
    import os

    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    if workers <= 1 or len(specs) < PARALLEL_MIN_FIGURES:
        return [p for spec in specs for p in _draw_and_save(spec, folder)]
    from loky import get_reusable_executor

    executor = get_reusable_executor(max_workers=workers)
    parts = executor.map(_draw_and_save, specs, [folder] * len(specs))
    return [p for part in parts for p in part]


def _draw_and_save(spec: FigureSpec, folder: Path) -> list[Path]:
    stem, draw, args, kwargs = spec
    return save_figure(draw(*args, **kwargs), folder, stem)


def _draw_cropped(fig: Figure, png: Path, pdf: Path) -> None:
    """The two passes of :func:`save_figure`: ``png`` from Agg's buffer, ``pdf`` with its box."""
    saved_dpi = fig.dpi
    try:
        fig.dpi = PNG_DPI
        width, height = (int(v) for v in fig.bbox.size)  # as FigureCanvasAgg does
        renderer = RendererAgg(width, height, PNG_DPI)
        fig.draw(renderer)
        tight = fig.get_tightbbox(renderer)
        box = tight.padded(PAD_INCHES)
        w_in, h_in = fig.get_size_inches()
        if tight.x0 >= 0 and tight.y0 >= 0 and tight.x1 <= w_in and tight.y1 <= h_in:
            pixels = _crop(np.asarray(renderer.buffer_rgba()), box, fig.get_facecolor())
            matplotlib.image.imsave(png, pixels, format="png", dpi=PNG_DPI)
        else:  # part of the drawing lies off the canvas: let savefig enlarge it
            fig.savefig(png, dpi=PNG_DPI, bbox_inches=box)
    finally:
        fig.dpi = saved_dpi
    fig.savefig(pdf, dpi=PNG_DPI, bbox_inches=Bbox(box.get_points()))


def _crop(buffer: np.ndarray, box: Bbox, facecolor: Any) -> np.ndarray:
    """The pixels (rows, cols, 4) uint8 of ``box`` (in, origin bottom left) cut from the
    canvas ``buffer`` (rows from the top) at :data:`PNG_DPI`, with the size savefig gives a
    canvas of that box; what lies outside the canvas (border only) is ``facecolor``."""
    height, width = buffer.shape[:2]
    c0, r1 = round(box.x0 * PNG_DPI), height - round(box.y0 * PNG_DPI)
    c1, r0 = c0 + int(box.width * PNG_DPI), r1 - int(box.height * PNG_DPI)
    fill = np.round(np.asarray(mpl.colors.to_rgba(facecolor)) * 255).astype(np.uint8)
    out = np.empty((r1 - r0, c1 - c0, 4), dtype=np.uint8)
    out[:] = fill
    src_r, src_c = slice(max(r0, 0), min(r1, height)), slice(max(c0, 0), min(c1, width))
    dst_r = slice(src_r.start - r0, src_r.stop - r0)
    dst_c = slice(src_c.start - c0, src_c.stop - c0)
    out[dst_r, dst_c] = buffer[src_r, src_c]
    return out


def slug(text: str) -> str:
    """``text`` as a file-name stem (at most 80 characters)."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)[:80]
