"""graspbench harness: assets, scenes, simulation, perception, execution, protocols, reports.

Importing this package does no work and never imports torch; every heavy import happens
inside the module that needs it.
"""

__version__ = "0.1.0"
