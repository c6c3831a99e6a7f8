"""Reference derivations for teaching and checking; the runtime never imports them.

- :mod:`.appendix_a`: the seed's Appendix A/B equations of motion in the Euler angles,
  written without Pinocchio, with the printed mistakes corrected
  (``docs/appendix-a-errata.md``).
"""
