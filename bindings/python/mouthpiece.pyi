"""Mouthpiece: real-time lip sync for live 2D animation. Audio in, visemes out.

Type stubs of the extension module (its docstrings say the same at run time).
"""

import os
from typing import Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

VisemeSetName = Literal["ch12", "rhubarb", "toonboom"]
Samples = Union[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.int16], Sequence[float]]
FrameRate = Union[int, float]

VISEMES: list[str]
"""The 12 visemes by id: 'Neutral' (0, the rest shape), 'Ah', 'D', 'Ee', 'F', 'L', 'M', 'Oh', 'R', 'S', 'Uh', 'W-Oo'."""
VISEME_SETS: list[str]
"""The mouth charts: 'ch12', 'rhubarb' (A-H, X), 'toonboom' (A-G, X)."""
SUPPORTED_FPS: list[float]
"""The output frame rates the engine animates at."""

class MouthpieceError(Exception):
    """A file, model or argument Mouthpiece cannot use; the message says which and why."""

class MouthpieceWarning(UserWarning):
    """Audio that lip-syncs but may not be what was meant (near-silence, clipping, a DC offset), and what transcript mode could not use of a script (guessed words, stretches that did not fit)."""

class Model:
    """A model the engine runs."""

    @staticmethod
    def load(path: Union[str, os.PathLike[str]]) -> Model:
        """Loads a model file (.safetensors, as `mouthpiece train` writes)."""
    @staticmethod
    def builtin() -> Model:
        """The model built into the package."""
    @property
    def latency_ms(self) -> float:
        """Algorithmic latency in milliseconds at 16 kHz input (122.5 for the built-in model)."""
    @property
    def shift(self) -> int:
        """The temporal shift d: how many 10 ms steps the model looks ahead."""
    @property
    def closed_lips_bias(self) -> float:
        """Added to closed lips' (M's) log-probability in the decision (1 for the recipes' models,
        0: the network's plain decision); the probabilities reported stay the network's."""
    def with_closed_lips(self, bias: float) -> Model:
        """The same model deciding with closed lips raised e^bias-fold (within ±5): more closures
        above the model's own bias, fewer below it (`mouthpiece sync --closed-lips BIAS`).
        Raises ValueError outside ±5."""

class Cue:
    """One mouth shape held from `start` to `end` seconds."""

    def __init__(self, start: float, end: float, shape: str) -> None: ...
    @property
    def start(self) -> float: ...
    @property
    def end(self) -> float: ...
    @property
    def shape(self) -> str: ...

class Event:
    """One output frame of a stream."""

    @property
    def frame(self) -> int:
        """Frame index at the output rate, from the start of the stream."""
    @property
    def time(self) -> float:
        """Start of the frame in seconds of stream time (frame / fps)."""
    @property
    def viseme(self) -> str:
        """The viseme shown, by its 12-set name ('Neutral' is the rest shape)."""
    @property
    def viseme_id(self) -> int:
        """The viseme's id, 0-11: the index into VISEMES and probabilities."""
    @property
    def probabilities(self) -> npt.NDArray[np.float32]:
        """The model's probability of each viseme for this frame's 10 ms step, before the filter."""
    def shape(self, viseme_set: VisemeSetName) -> str:
        """The shape shown in chart `viseme_set`."""

class LipSync:
    """A real-time lip-sync stream of mono audio at `sample_rate` Hz, `fps` frames per second.

    One stream is used by one thread at a time; many streams may run in parallel threads (the
    GIL is released while they run).
    """

    def __init__(self, sample_rate: int = 16000, model: Optional[Model] = None, fps: Optional[FrameRate] = None) -> None: ...
    def push(self, samples: Samples) -> list[Event]:
        """Pushes mono samples; returns the events of the frames they complete."""
    def finish(self) -> list[Event]:
        """Ends the stream: returns the remaining frames; the next push starts at time 0."""
    def reset(self) -> None:
        """Forgets the stream so far."""
    @property
    def latency_ms(self) -> float: ...
    @property
    def fps(self) -> float: ...
    @property
    def sample_rate(self) -> int: ...

def sync(
    path_or_array: Union[str, os.PathLike[str], npt.ArrayLike],
    sample_rate: Optional[int] = None,
    fps: Optional[FrameRate] = None,
    viseme_set: VisemeSetName = "ch12",
    model: Optional[Model] = None,
    allow_incomplete: bool = False,
    dialog: Optional[Union[str, bytes]] = None,
    recognition: bool = False,
) -> list[Cue]:
    """Lip-syncs an audio file, or an array of samples at `sample_rate`; returns its cues as `mouthpiece sync` writes them.

    `dialog` is the text of the clip's script (str, or UTF-8 bytes): transcript mode, as
    `mouthpiece sync --dialog` runs it with the built-in phone models. Its warnings (guessed
    words, stretches that did not fit the script) are MouthpieceWarnings.

    `recognition=True` runs phone recognition (the command line's default for files: the
    built-in phone models hear the phones, which the rule animator animates) instead of a
    lip-sync model; `model` must then be None.
    """

def load_audio(path: Union[str, os.PathLike[str]], allow_incomplete: bool = False) -> Tuple[npt.NDArray[np.float32], int]:
    """Decodes an audio file as `sync` does: (mono float32 samples at 16 kHz, 16000)."""

def shape(viseme: Union[str, int], viseme_set: VisemeSetName = "rhubarb") -> str:
    """The name of a 12-set viseme in chart `viseme_set` (Rhubarb Lip Sync's mapping for 'rhubarb')."""

def shapes(viseme_set: VisemeSetName) -> list[str]:
    """The shapes of a chart."""

def mouth_class(viseme: Union[str, int]) -> str:
    """The mouth class of a 12-set viseme: 'rest', 'closed', 'teeth', 'open', 'round' or 'lipteeth'."""

def to_tsv(cues: Sequence[Cue], viseme_set: Optional[VisemeSetName] = None) -> str:
    """Rhubarb's TSV, byte for byte as `mouthpiece sync -f tsv` writes it."""

def to_json(cues: Sequence[Cue], sound_file: str = "", viseme_set: Optional[VisemeSetName] = None) -> str:
    """Rhubarb's JSON; `sound_file` goes into its metadata."""

def to_xml(cues: Sequence[Cue], sound_file: str = "", viseme_set: Optional[VisemeSetName] = None) -> str:
    """Rhubarb's XML; `sound_file` goes into its metadata."""

def to_dat(
    cues: Sequence[Cue],
    fps: Optional[FrameRate] = None,
    viseme_set: Optional[VisemeSetName] = None,
    preston_blair: bool = False,
) -> str:
    """A Moho / OpenToonz switch file at `fps`."""
