from .magac import MAGAC
from .policies import GraphPolicy

__all__ = ["MAGAC", "GraphPolicy"]
