"""The main job: the seed paper's section IV regenerated, with our own results beside it.

``settings`` says what runs, ``run`` runs it and writes the folder, ``report`` writes its
narrative, ``tables`` holds the paper's published Tables III-V in our layout.
"""

from shipid.jobs.reproduce.run import reproduce
from shipid.jobs.reproduce.settings import IMPROVED_METHOD, PAPER, QUICK, Settings

__all__ = ["IMPROVED_METHOD", "PAPER", "QUICK", "Settings", "reproduce"]
