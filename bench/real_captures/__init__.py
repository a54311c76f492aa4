"""The real-captures experiment: the public measured captures against f-k and LCT."""

from .check import check
from .report import report
from .run import run

__all__ = ["run", "report", "check"]
