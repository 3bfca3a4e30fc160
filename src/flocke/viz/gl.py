"""Which OpenGL backend renders offscreen: EGL or OSMesa (headless, software) or GLFW (a display).

MuJoCo chooses its default context class when it is first imported, and PyOpenGL fixes its
platform on first use, so a backend cannot be tried and abandoned inside one process. The
choice is therefore probed in short child processes and then used in this one.
"""

from __future__ import annotations

import os
import subprocess
import sys

HEADLESS = ("egl", "osmesa")  # tried in this order when there is no display
KNOWN = (*HEADLESS, "glfw")
PROBE_TIMEOUT_S = 60.0

_PROBE = """
from mujoco.{backend} import GLContext
c = GLContext(16, 16)
c.make_current()
c.free()
"""


class GLBackendError(RuntimeError):
    """No OpenGL backend can create an offscreen context here."""


def probe(backend: str) -> bool:
    """True if a fresh process can create and bind a 16×16 context with ``backend``.

    Args:
        backend: ``egl``, ``osmesa`` or ``glfw``.
    """
    env = {**os.environ, "MUJOCO_GL": backend}
    if backend in HEADLESS:
        env["PYOPENGL_PLATFORM"] = backend
    try:
        r = subprocess.run(
            [sys.executable, "-c", _PROBE.format(backend=backend)],
            env=env,
            capture_output=True,
            timeout=PROBE_TIMEOUT_S,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


def choose_backend(environ: dict | None = None) -> str:
    """The backend to render with.

    An explicit ``MUJOCO_GL`` of egl/osmesa/glfw wins; with a ``DISPLAY`` (or Wayland) it is
    glfw; otherwise the first of EGL, OSMesa whose probe succeeds.

    Args:
        environ: environment to consult (default ``os.environ``).

    Raises:
        GLBackendError: an unknown ``MUJOCO_GL`` value or no working headless backend.
    """
    env = os.environ if environ is None else environ
    explicit = env.get("MUJOCO_GL", "").strip().lower()
    if explicit:
        if explicit not in KNOWN:
            raise GLBackendError(f"MUJOCO_GL={explicit!r} is not one of {', '.join(KNOWN)}")
        return explicit
    if env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"):
        return "glfw"
    for backend in HEADLESS:
        if probe(backend):
            return backend
    raise GLBackendError(
        "no headless OpenGL: install Debian's libegl-mesa0 (EGL) or libosmesa6 (OSMesa), "
        "e.g. with scripts/install-system-deps.sh"
    )


def context_class(backend: str) -> type:
    """MuJoCo's GL context class of ``backend`` (imports it, fixing PyOpenGL's platform).

    Raises:
        GLBackendError: the backend cannot be loaded in this process.
    """
    if backend not in KNOWN:
        raise GLBackendError(f"unknown OpenGL backend {backend!r}")
    if backend in HEADLESS:
        current = os.environ.get("PYOPENGL_PLATFORM")
        if current and current.lower() != backend:
            raise GLBackendError(f"PYOPENGL_PLATFORM is {current!r}; cannot render with {backend}")
        os.environ["PYOPENGL_PLATFORM"] = backend
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
    except (ImportError, OSError, RuntimeError) as e:
        raise GLBackendError(f"cannot load the {backend} OpenGL backend: {e}") from None
    return GLContext
