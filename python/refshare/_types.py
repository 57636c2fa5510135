"""The shapes of the dictionaries refshare returns, for type checkers and IDEs.

They are plain ``dict``s at run time (the JSON the command line writes with ``--json``, and the
model file's metadata, docs/model-format.md); these ``TypedDict``s name their keys.
"""

from __future__ import annotations

from typing import Any, List, Optional, TypedDict


class ImageScore(TypedDict):
    """One image of :class:`EvalReport`: its error against the photograph."""

    index: int
    name: str
    pixels: int
    saturated: int
    relative_rms: float
    psnr: float
    relative_rms_with_saturated: float


class EvalReport(TypedDict):
    """What :func:`refshare.evaluate` returns: the pooled error and one row per image.

    ``relative_rms`` is ``sqrt(Σ (pred − photo)² / Σ photo²)`` over masked, unsaturated pixels of
    every image (docs/protocol.md); the ``*_with_saturated`` values score saturated pixels
    censored (a prediction above the clip counts as right).
    """

    images: List[ImageScore]
    relative_rms: float
    psnr: float
    peak: float
    pixels: int
    saturated: int
    relative_rms_with_saturated: float
    psnr_with_saturated: float


class SampleCounts(TypedDict):
    """The samples a fit considered, kept, and left out by reason."""

    considered: int
    kept: int
    masked: int
    dark: int
    shadowed: int
    cast_shadowed: int
    saturated: int
    non_finite: int
    outliers: int


class FitReport(TypedDict):
    """``Model.report``: what a fit did."""

    samples: SampleCounts
    centres: int
    rounds: int
    seconds: float
    weighted_rms: float
    final_cost: Optional[float]
    notes: List[str]
    auto: Optional[dict[str, Any]]


class Provenance(TypedDict):
    """``Model.provenance``: where a model came from (docs/model-format.md)."""

    capture: str
    inputs: List[str]
    capture_size: List[int]
    settings: dict[str, Any]
    seed: int
    refshare_version: str
    command: str
    date: str


class ProgressEvent(TypedDict, total=False):
    """One call of ``fit(progress=...)``: a stage, a greedy round, or an optimizer iteration."""

    stage: str
    part: str
    round: int
    centres: int
    weighted_rms: float
    max_abs: float
    iteration: int
    cost: float
