"""Growth laws: the paper's (the default) and plug-ins, behind one interface
(:class:`GrowthLaw`, see :mod:`spheroid.growth.base`)."""

from .base import (
    ENTRY_POINT_GROUP,
    TUMOUR_FIELDS,
    GrowthLaw,
    LawParameter,
    growth_law,
    growth_laws,
    register_growth_law,
    tumour_array,
)
from .paper import PAPER

__all__ = [
    "ENTRY_POINT_GROUP",
    "TUMOUR_FIELDS",
    "GrowthLaw",
    "LawParameter",
    "PAPER",
    "growth_law",
    "growth_laws",
    "register_growth_law",
    "tumour_array",
]
