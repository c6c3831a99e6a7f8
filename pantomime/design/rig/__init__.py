"""Rig advice: the tubing, cords and spools per muscle that make given gestures spread least.

- :mod:`.colours`: the Thera-Band range (theraband.md) as the project's toe law;
- :mod:`.candidate`: a rig (per muscle colour, rest length, cord length, spool radius), its
  builder's bounds, and the arm it makes;
- :mod:`.fixed_plan`: a plan's quasi-static spread split so another tubing re-scores it in
  milliseconds (equal to :func:`pantomime.design.robust.static_spread` on the plan's rig);
- :mod:`.limits`: the spool radius and cord that keep a muscle's plans inside its servo's
  travel, slew and torque;
- :mod:`.search`: rounds of design and coordinate descent;
- :mod:`.writer`, :mod:`.report`: the muscle file and the report (``pantomime rig-design``).
"""

from __future__ import annotations
