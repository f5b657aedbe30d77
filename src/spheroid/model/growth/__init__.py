"""Growth laws: the paper's (the default) and plug-ins, behind one interface
(:class:`GrowthLaw`, see :mod:`spheroid.model.growth.base`)."""

from .araujo import ARAUJO2004
from .base import (
    ENTRY_POINT_GROUP,
    TUMOUR_FIELDS,
    GrowthLaw,
    LawParameter,
    growth_law,
    growth_laws,
    import_growth_law,
    register_growth_law,
    tumour_array,
)
from .budday import BUDDAY2015
from .garcia import GARCIA2017
from .greenspan import GREENSPAN
from .paper import PAPER
from .yan import YAN2021

#: the laws shipped with the package, by name
SHIPPED_LAWS: tuple[str, ...] = ("paper", "budday2015", "garcia2017", "araujo2004",
                                 "yan2021", "greenspan")

__all__ = [
    "ARAUJO2004",
    "BUDDAY2015",
    "GARCIA2017",
    "GREENSPAN",
    "SHIPPED_LAWS",
    "YAN2021",
    "import_growth_law",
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
