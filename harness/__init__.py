"""graspbench harness: assets, scenes, simulation, perception, execution, protocols, reports.

Importing this package never imports torch or mujoco. It does one thing first: it chooses
MuJoCo's GL backend (`harness.headless.configure_gl`), because mujoco reads `MUJOCO_GL` once, when
it is first imported, and every harness module that renders imports it. The choice costs nothing
where `MUJOCO_GL` is set or a display exists; on a headless machine it probes EGL (then OSMesa)
once, in a child process, and exports the result so that worker processes inherit it.
"""

__version__ = "0.1.0"

from harness.headless import configure_gl as _configure_gl

_configure_gl()
