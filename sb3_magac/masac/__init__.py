"""MASAC: MAGAC's SAC update with the graph replaced by MLPs on concatenated observations (the ablation)."""

from .masac import MASAC
from .policies import MASACPolicy

__all__ = ["MASAC", "MASACPolicy"]
