"""Trained classifiers for inference: :class:`Classifier` (normalise, forward, softmax) and :func:`load_classifier`.

The per-robot sliding windows the simulation feeds them live in :mod:`.windows` (numpy only) and, for the
TCN, :mod:`.streaming`; both are re-exported here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ..errors import UserError
from .checkpoint import Checkpoint, load_checkpoint
from .streaming import StreamingClassifier, streamable
from .windows import Predictions, WindowClassifier, WindowModel

__all__ = ["BUILTIN_PATH", "Classifier", "Predictions", "StreamingClassifier", "WindowClassifier", "WindowModel",
           "load_classifier", "streamable"]

#: The bundled default model; ``model: builtin`` in a scenario names it.
BUILTIN_PATH = Path(__file__).parent / "weights" / "tcn-default.safetensors"


class Classifier:
    """A trained model ready for inference: normalises ToF windows and returns softmax probabilities."""

    def __init__(self, checkpoint: Checkpoint, max_batch: int = 64):
        self.checkpoint = checkpoint
        self.model = checkpoint.model.eval()
        self.classes = checkpoint.classes
        self.window = checkpoint.window
        self.stride = checkpoint.stride
        self.sample_rate_hz = checkpoint.sample_rate_hz
        self.max_batch = int(max_batch)
        self._mean = checkpoint.mean_m
        self._std = checkpoint.std_m

    def predict_proba(self, windows_m: np.ndarray, truth: np.ndarray | None = None) -> np.ndarray:
        """Class probabilities ``(B, M)`` float32 for ToF windows ``(B, T)`` in metres; ``truth`` is ignored."""
        x = np.asarray(windows_m, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != self.window:
            raise ValueError(f"expected windows of shape (B, {self.window}), got {x.shape}")
        out = np.empty((len(x), len(self.classes)), dtype=np.float32)
        with torch.inference_mode():
            for a in range(0, len(x), self.max_batch):
                t = (torch.from_numpy(x[a:a + self.max_batch]) - self._mean) / self._std
                out[a:a + len(t)] = torch.softmax(self.model(t), dim=1).numpy()
        return out


#: Checkpoints read in this process: (resolved path, mtime_ns, size) -> Checkpoint (at most 8 kept).
_LOADED: dict[tuple[str, int, int], Checkpoint] = {}


def _checkpoint(path: Path) -> Checkpoint:
    """The checkpoint at ``path``, read once per process while the file stays the same (mtime, size)."""
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    except OSError:
        return load_checkpoint(path)  # the loader words the error
    if key not in _LOADED:
        if len(_LOADED) >= 8:
            _LOADED.pop(next(iter(_LOADED)))
        _LOADED[key] = load_checkpoint(path)
    return _LOADED[key]


def load_classifier(model: str | Path = "builtin", max_batch: int = 64) -> Classifier:
    """A :class:`Classifier` from a checkpoint path, or the bundled model for ``"builtin"``.

    The file is read once per process (the runs of a sweep in one worker share the loaded model, which
    inference never changes); a file rewritten since is read again.
    """
    if str(model) == "builtin":
        if not BUILTIN_PATH.is_file():
            raise UserError("the bundled classifier is not installed; give a model path", source="classifier.model")
        model = BUILTIN_PATH
    return Classifier(_checkpoint(Path(model)), max_batch)
