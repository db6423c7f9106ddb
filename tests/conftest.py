"""Suite-wide settings.

Hypothesis: no per-example deadline (CI machines are shared and their timing is noise, and
tests never assert on wall time); a module may load a profile of its own on top.
"""

from hypothesis import settings

settings.register_profile("pkm_ked", deadline=None)
settings.load_profile("pkm_ked")
