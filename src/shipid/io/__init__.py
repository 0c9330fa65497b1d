"""Import of measured trials: format files, the importer, and command reconstruction.

The names below are imported on first use (:mod:`shipid._lazy`): reading a trial file
(:mod:`shipid.io.files`) does not load scipy, which the importer's checks need.
"""

from typing import TYPE_CHECKING

from shipid._lazy import lazy_exports

_EXPORTS = {
    "shipid.io.command": ("reconstruct_command",),
    "shipid.io.consistency": ("TrialConsistencyWarning",),
    "shipid.io.formats": ("BUILTIN_FORMATS", "Format", "load_format", "parse_format"),
    "shipid.io.importer": ("describe_import", "import_trial", "import_trials"),
}

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:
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
