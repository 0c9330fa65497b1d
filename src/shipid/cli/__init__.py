"""Command-line interface: ``shipid simulate``, ``shipid metrics`` and the commands below.

The CLI is thin: it parses options (angles in degrees), calls the library and prints.  Bad
input ends with a message on stderr and exit code 2, and no output file is written.
"""

from shipid.cli import casestudy as _casestudy  # noqa: F401
from shipid.cli import identify as _identify  # noqa: F401
from shipid.cli import import_ as _import  # noqa: F401
from shipid.cli import reproduce as _reproduce  # noqa: F401  (registers its commands)
from shipid.cli import resample as _resample  # noqa: F401
from shipid.cli import simulate as _simulate  # noqa: F401
from shipid.cli import study as _study  # noqa: F401
from shipid.cli import validate as _validate  # noqa: F401
from shipid.cli._app import app

__all__ = ["app"]
