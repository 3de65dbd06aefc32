"""basesense.plants: the physics that exists in the world.

The arm models (our own URDFs in ``models/``, generated from ``arm_specs.py``), the compliant,
instrumented base mounts (three load cells, a four-spoke strain-gauge plate, a six-axis plate, or an
ideal weld), joint friction, drives, elastic joints, the tool, the toolholder, a table to press on,
known test loads, and the station that assembles them (``station.MakeStation``). Every station
exports the ground truth next to what a controller may see.

Conventions (the whole list, with the reasons, is ``CONVENTIONS.md`` in the repository):

- SI units in code, angles in radians; degrees only in reports and in ``_deg`` fields.
- Drake's monogram notation: W world, B the base sensor frame (origin Bo on the mounting plate),
  E the TCP, ``X_WE`` a pose, ``p_BoEo_W`` a position, ``F_E_W`` a spatial force on E at Eo in W.
- Wrenches on ports in Drake's order [τx τy τz fx fy fz]; the reduced base wrench keeps the
  paper's order h_B,red = (f_Bz, M_Bx, M_By).
- The base wrench is the wrench the arm exerts on the sensor, at Bo, in B (at rest f_Bz = −m g).
- Citations in docstrings are short (author, year, equation); the references are in
  ``CONVENTIONS.md``: Gattringer et al. 2021 (Sensors 21:2895, doi:10.3390/s21092895), Morel and
  Dubowsky 1996 (ICRA), Morel, Iagnemma and Dubowsky 2000 (the BSC journal paper), Lange, Bertleff
  and Suppa (stiff contact), the iCub arm paper (joint torques from a proximal F/T sensor).
"""
