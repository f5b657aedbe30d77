"""Experimental growth curves: bundled, cited datasets and a reader for users' CSVs.

Examples
--------
>>> from spheroid.io.data import load_dataset, list_datasets
>>> [c.condition for c in load_dataset("helmlinger1997-fig1a")][:3]
['free', 'gel-0.3%', 'gel-0.5%']
"""

from __future__ import annotations

from .curves import Curve, Dataset, load_csv
from .registry import dataset_info, list_datasets, load_dataset

__all__ = ["Curve", "Dataset", "load_csv", "load_dataset", "list_datasets", "dataset_info"]
