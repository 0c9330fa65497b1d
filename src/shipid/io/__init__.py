"""Import of measured trials: format files, the importer, and command reconstruction."""

from shipid.io.command import reconstruct_command
from shipid.io.consistency import TrialConsistencyWarning
from shipid.io.formats import BUILTIN_FORMATS, Format, load_format, parse_format
from shipid.io.importer import describe_import, import_trial, import_trials

__all__ = [
    "BUILTIN_FORMATS",
    "Format",
    "TrialConsistencyWarning",
    "describe_import",
    "import_trial",
    "import_trials",
    "load_format",
    "parse_format",
    "reconstruct_command",
]
