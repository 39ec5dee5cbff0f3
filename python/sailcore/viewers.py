"""VTK files of a body, its modes and a run, for ParaView (through meshio).

:func:`write_vtk` (written by :mod:`sailcore.io`, the one module that writes files; the
geometry comes from :mod:`sailcore.kinematics`) writes, into one folder:

- ``body.vtu``: the undeformed mesh (nodes r_f in the body frame, m), with the lumped
  ``mass`` (kg), the nodal ``area`` (m²), the unit ``normal`` and every mode shape
  ``mode_<k>`` (m kg^-0.5, per unit modal coordinate) as point data, so that ParaView's
  *Warp By Vector* can draw any mode at any scale;
- ``mode_<k>.vtu`` for each mode: the mesh deformed by the mode shape, scaled so that its
  largest nodal displacement is ``mode_scale`` m (default 10 % of the body size), with the
  point data ``mode_shape`` (the unscaled Φ_k), ``displacement`` (the drawn one, m) and
  ``normal_deflection`` (its component along the nodal normal, m); and ``modes.pvd``, a
  collection whose "time" is the mode number (ParaView's time slider steps through them);
- with a ``Result``: ``<name>_<i>.vtu`` for each (``stride``-th) sample, the deformed body
  in the inertial frame, each node at R_O + A (r_f + u_f), with u_f = Φ q − ½ qᵀ H q the
  elastic displacement of the run's formulation (Eq. 10; the probes' own field, from
  ``Model.nodal_displacements``), and the point data ``elastic_displacement`` (u_f, body
  frame, m) and ``normal_deflection`` (u_f · n, m); and ``<name>.pvd``, the time series
  (timesteps in s) that ParaView animates; the positions are relative to the first
  sample's R_O unless ``shift_origin=False`` (a viewer renders in single precision: the
  long-term maneuver runs 1.5e11 m from the inertial origin).  ``frame="body"`` draws
  r_f + u_f instead (the elastic motion alone, without the rigid motion).

A full FE run (``SquareSail.transient``) carries its own mesh and the displacement of every
node (``Result.mesh``, ``Result.nodal_displacements``): its time series is written on that
mesh, from those displacements (``body`` may then be None, and only the run is written).

The cells are the body's ``connectivity`` (film triangles, beams and cables, with a cell
datum ``part``: 1 film, 2 beam, 3 cable); a body without one is written as points
(vertex cells).  Every file is written atomically (a temporary file moved over the
target).
"""

from .io import PART_IDS, mode_display_scale, require_meshio, write_vtk
from .kinematics import deformed_positions, elastic_displacements

__all__ = ["write_vtk", "deformed_positions", "elastic_displacements", "mode_display_scale", "require_meshio",
           "PART_IDS"]
