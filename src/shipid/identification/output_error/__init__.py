"""Output-error refinement."""

from shipid.identification.output_error.settings import OutputErrorSettings

__all__ = ["OutputErrorSettings"]
