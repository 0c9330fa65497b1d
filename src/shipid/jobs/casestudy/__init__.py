"""Case studies on measured trials: a case file (``case``) run, written as a report (``report``)."""

from shipid.jobs.casestudy.case import CaseResult, load_case, run_case
from shipid.jobs.casestudy.report import write_case

__all__ = ["CaseResult", "load_case", "run_case", "write_case"]
