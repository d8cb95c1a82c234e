"""MIT Lincoln Laboratory encounter models: the model-file reader and the seeded track sampler.

The bundled model files (``data/``) are MIT's, BSD-2-Clause with a distribution statement
(``data/LICENSE``, ``data/DISTRIBUTION.md``); the code is losca's own.
"""

from .model import BUILTIN_MODELS, EncounterModel, ModelFileError, builtin_model_names, load_model, parse_model
from .tracks import TRACK_COLUMNS, Tracks, sample_tracks

__all__ = ["BUILTIN_MODELS", "TRACK_COLUMNS", "EncounterModel", "ModelFileError", "Tracks", "builtin_model_names", "load_model", "parse_model", "sample_tracks"]
