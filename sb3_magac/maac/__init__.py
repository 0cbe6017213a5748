from .maac import MAAC
from .policies import MAACPolicy

__all__ = ["MAAC", "MAACPolicy"]
