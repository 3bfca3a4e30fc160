"""The optional dependencies of the ``[viz]`` extra, imported only when needed."""

from __future__ import annotations

INSTALL = "pip install 'flocke[viz]'"


class MissingExtra(RuntimeError):
    """An optional dependency is not installed (the message says how to get it)."""


def require_matplotlib() -> tuple[type, type]:
    """matplotlib's Figure class and its Agg canvas class (no pyplot, no global backend).

    Raises:
        MissingExtra: matplotlib is not installed.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise MissingExtra(f"plotting needs matplotlib: {INSTALL}") from None
    return Figure, FigureCanvasAgg


def require_imageio():
    """``imageio.v2`` with the imageio-ffmpeg encoder available.

    Raises:
        MissingExtra: imageio or imageio-ffmpeg is not installed.
    """
    try:
        import imageio.v2 as iio
        import imageio_ffmpeg
    except ImportError:
        raise MissingExtra(f"video needs imageio and imageio-ffmpeg: {INSTALL}") from None
    imageio_ffmpeg.get_ffmpeg_exe()
    return iio
