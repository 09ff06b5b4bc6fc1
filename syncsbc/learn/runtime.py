"""From a scenario's ``classifier`` section to a ready :class:`~syncsbc.learn.windows.WindowClassifier`.

torch is imported here only for a learned model (the oracle needs numpy alone), when the first one is built.
"""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..scenario.classifier import DEFAULT_STRIDE, DEFAULT_WINDOW, ClassifierConfig
from .oracle import OracleModel
from .windows import WindowClassifier

#: Relative tolerance between the checkpoint's training sample rate and the scenario's sensor rate.
RATE_TOLERANCE = 0.05


def make_window_classifier(
    config: ClassifierConfig, n_robots: int, sample_rate_hz: float, rng: np.random.Generator
) -> WindowClassifier:
    """Build the classifier a scenario asks for; ``rng`` feeds the oracle's draws.

    ``config.inference == 'streaming'`` streams a TCN checkpoint whose window covers its receptive field
    (:class:`~.streaming.StreamingClassifier`); anything else runs windowed.

    A checkpoint whose window differs from ``config.window``, or that was trained at a sample rate more
    than 5% away from ``sample_rate_hz`` (the scenario's ToF rate, Hz), is a :class:`UserError`.
    """
    if config.model == "oracle":
        window = config.window or DEFAULT_WINDOW
        stride = config.stride or DEFAULT_STRIDE
        return WindowClassifier(OracleModel(config.oracle, rng, window=window, stride=stride), n_robots)
    from .inference import load_classifier
    from .streaming import StreamingClassifier, streamable

    clf = load_classifier(config.model, max_batch=config.max_batch)
    if config.window is not None and config.window != clf.window:
        raise UserError(
            f"scenario window {config.window} samples does not match the checkpoint's {clf.window}",
            source="classifier.window",
        )
    if abs(clf.sample_rate_hz - sample_rate_hz) > RATE_TOLERANCE * clf.sample_rate_hz:
        raise UserError(
            f"the model was trained on ToF sampled at {clf.sample_rate_hz:g} Hz but the scenario samples at "
            f"{sample_rate_hz:g} Hz",
            source="sensor.rate_hz",
        )
    stride = config.stride or clf.stride
    if config.inference == "streaming" and streamable(clf):
        return StreamingClassifier(clf, n_robots, stride=stride)
    return WindowClassifier(clf, n_robots, stride=stride)
