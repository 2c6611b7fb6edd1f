"""Headless rendering: MuJoCo picks its GL backend from ``MUJOCO_GL`` when it is first imported.

Called by the command line and by plugin loading, before anything imports MuJoCo; importing
``skillforge`` itself changes no environment variable.
"""

from __future__ import annotations

import os


def prefer_egl_without_display() -> None:
    """Choose EGL when there is no display and the user chose nothing (GLFW needs a window system).

    llvmpipe's render threads cost more than they save on 48x48 frames (2.0 -> 1.2 ms measured) and
    compete with torch for the cores, so they are off unless ``LP_NUM_THREADS`` says otherwise.
    """
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
    os.environ.setdefault("LP_NUM_THREADS", "0")
