"""Deterministic procedural objects: families of parametric mesh generators and the object sets.

Modules: `meshing` (closed-surface helpers), `family` (the Family dataclass), `household` and
`adversarial` (the generators), `families` (the registry), `sets` (object sets and manifests).
Nothing is imported here so that importing the package stays free.
"""
