"""The Python package against the CLI, and its behaviour on bad input."""

import ast
import pathlib
import subprocess
import sys
import threading
import warnings

import numpy as np
import pytest

import mouthpiece
from conftest import CLIP, ROOT

BINDINGS = pathlib.Path(__file__).resolve().parents[1]


def starts(cues):
    return [(round(c.start, 6), c.shape) for c in cues]


def cues_of_events(events, viseme_set="ch12"):
    """Cue starts from frame events, a cue wherever the shape changes (as the CLI makes them)."""
    out = []
    for e in events:
        shape = e.shape(viseme_set)
        if not out or out[-1][1] != shape:
            out.append((round(e.time, 6), shape))
    return out


def test_sync_prints_the_clis_first_cues():
    cues = mouthpiece.sync(str(CLIP))[:3]
    assert [c.shape for c in cues] == ["Neutral", "Ah", "D"]
    assert repr(cues[0]) == "Cue(start=0.0, end=0.20833333333333334, shape='Neutral')"


def test_sync_writes_every_format_as_the_cli_does(cli):
    cues = mouthpiece.sync(CLIP)
    assert mouthpiece.to_tsv(cues) == cli("sync", "--live-model", "-q", str(CLIP))
    assert mouthpiece.to_json(cues, sound_file=CLIP.name) == cli("sync", "--live-model", "-q", "-f", "json", str(CLIP))
    assert mouthpiece.to_xml(cues, sound_file=CLIP.name) == cli("sync", "--live-model", "-q", "-f", "xml", str(CLIP))
    letters = mouthpiece.sync(CLIP, fps=30, viseme_set="rhubarb")
    expected = cli("sync", "--live-model", "-q", "-f", "dat", "--fps", "30", "--set", "rhubarb", "--dat-preston-blair", str(CLIP))
    assert mouthpiece.to_dat(letters, fps=30, preston_blair=True) == expected
    assert mouthpiece.to_tsv(letters) == cli("sync", "--live-model", "-q", "--fps", "30", "--set", "rhubarb", str(CLIP))


def test_streaming_in_10_ms_blocks_gives_the_files_cues():
    samples, rate = mouthpiece.load_audio(CLIP)
    assert samples.dtype == np.float32 and rate == 16000
    stream = mouthpiece.LipSync(sample_rate=rate)
    events = []
    for start in range(0, len(samples), rate // 100):
        events += stream.push(samples[start : start + rate // 100])
    events += stream.finish()
    assert [e.frame for e in events] == list(range(len(samples) * 24 // 16000))
    assert cues_of_events(events) == starts(mouthpiece.sync(CLIP))
    assert events[0].probabilities.shape == (12,)
    assert abs(float(events[0].probabilities.sum()) - 1.0) < 1e-4
    assert mouthpiece.VISEMES[events[5].viseme_id] == events[5].viseme


def test_arrays_sync_as_files_do_at_any_rate_and_dtype():
    samples, rate = mouthpiece.load_audio(CLIP)
    from_file = starts(mouthpiece.sync(CLIP))
    assert starts(mouthpiece.sync(samples, sample_rate=rate)) == from_file
    assert starts(mouthpiece.sync(samples.astype(np.float64), sample_rate=rate)) == from_file
    stereo = np.stack([samples, samples], axis=1)
    assert starts(mouthpiece.sync(stereo, sample_rate=rate)) == from_file
    # int16 blocks are float blocks at full scale 32768.
    pcm = (samples * 32767).astype(np.int16)
    a, b = mouthpiece.LipSync(), mouthpiece.LipSync()
    ea = a.push(pcm) + a.finish()
    eb = b.push(pcm.astype(np.float32) / 32768) + b.finish()
    assert [(e.frame, e.viseme) for e in ea] == [(e.frame, e.viseme) for e in eb]


def test_a_48k_stream_matches_the_48k_array():
    samples, _ = mouthpiece.load_audio(CLIP)
    up = np.repeat(samples, 3)  # crude 48 kHz; both paths resample it the same way
    stream = mouthpiece.LipSync(sample_rate=48000)
    events = []
    for start in range(0, len(up), 480):
        events += stream.push(up[start : start + 480])
    events += stream.finish()
    assert cues_of_events(events) == starts(mouthpiece.sync(up, sample_rate=48000))
    assert stream.latency_ms > mouthpiece.Model.builtin().latency_ms


def test_an_offline_model_file_syncs_files_as_the_cli_does(cli):
    path = ROOT / "models" / "offline.safetensors"
    offline = mouthpiece.Model.load(path)
    expected = cli("sync", "-q", "-m", str(path), str(CLIP))
    assert mouthpiece.to_tsv(mouthpiece.sync(CLIP, model=offline)) == expected
    with pytest.raises(mouthpiece.MouthpieceError, match="offline"):
        mouthpiece.LipSync(model=offline)


def test_models_load_from_files_and_the_builtin_one():
    model = mouthpiece.Model.load(ROOT / "models" / "default.safetensors")
    assert model.latency_ms == 122.5 and model.shift == 6
    assert starts(mouthpiece.sync(CLIP, model=model)) == starts(mouthpiece.sync(CLIP))
    with pytest.raises(mouthpiece.MouthpieceError, match="cannot read model file .*nope.safetensors"):
        mouthpiece.Model.load("nope.safetensors")
    with pytest.raises(mouthpiece.MouthpieceError, match="is not a usable model file"):
        mouthpiece.Model.load(CLIP)


def test_closed_lips_decide_as_the_clis_closed_lips(cli):
    builtin = mouthpiece.Model.builtin()
    raised = builtin.with_closed_lips(3.0)
    assert raised.closed_lips_bias == 3.0 and builtin.closed_lips_bias != 3.0
    cues = mouthpiece.sync(CLIP, model=raised)
    assert mouthpiece.to_tsv(cues) == cli("sync", "--live-model", "--closed-lips", "3", "-q", str(CLIP))
    closures = lambda cues: sum(c.shape == "M" for c in cues)
    assert closures(cues) > closures(mouthpiece.sync(CLIP))
    with pytest.raises(ValueError, match="closed_lips_bias"):
        builtin.with_closed_lips(9.0)


def test_bad_input_is_an_exception_naming_the_problem(tmp_path):
    with pytest.raises(mouthpiece.MouthpieceError, match="missing.wav: file not found"):
        mouthpiece.sync(tmp_path / "missing.wav")
    (tmp_path / "text.wav").write_text("not audio")
    with pytest.raises(mouthpiece.MouthpieceError, match="text.wav"):
        mouthpiece.sync(tmp_path / "text.wav")
    with pytest.raises(ValueError, match="fps 23 is not a supported frame rate; accepted: 12, 23.976"):
        mouthpiece.sync(CLIP, fps=23)
    with pytest.raises(ValueError, match="fps 23.5 is not a supported frame rate"):
        mouthpiece.LipSync(fps=23.5)
    assert mouthpiece.LipSync(fps=29.97).fps == pytest.approx(30000 / 1001)
    with pytest.raises(mouthpiece.MouthpieceError, match="unknown viseme set"):
        mouthpiece.sync(CLIP, viseme_set="papagayo")
    with pytest.raises(ValueError, match="needs its sample_rate"):
        mouthpiece.sync(np.zeros(1600, dtype=np.float32))
    with pytest.raises(ValueError, match="sample_rate is for arrays"):
        mouthpiece.sync(CLIP, sample_rate=16000)
    with pytest.raises(ValueError, match="1-D .* or 2-D"):
        mouthpiece.sync(np.zeros((2, 2, 2)), sample_rate=16000)
    with pytest.raises(mouthpiece.MouthpieceError, match="array: .*NaN"):
        mouthpiece.sync(np.array([0.0, np.nan, 0.0]), sample_rate=16000)
    with pytest.raises(mouthpiece.MouthpieceError, match="sample rate"):
        mouthpiece.sync(np.zeros(100), sample_rate=10)
    stream = mouthpiece.LipSync()
    with pytest.raises(ValueError, match="sample 2 of the block is inf"):
        stream.push(np.array([0.0, 0.0, np.inf], dtype=np.float32))
    with pytest.raises(TypeError, match="sequence of numbers"):
        stream.push(["a", "b"])
    with pytest.raises(ValueError, match="no cues to write"):
        mouthpiece.to_tsv([])
    with pytest.raises(mouthpiece.MouthpieceError):
        mouthpiece.to_tsv([mouthpiece.Cue(0.0, 1.0, "Ah"), mouthpiece.Cue(0.5, 2.0, "M")])
    with pytest.raises(ValueError, match="not one of the 12 visemes"):
        mouthpiece.shape("Q")


SCRIPT = CLIP.with_suffix(".txt")
# The clip's script with a word its reader does not say: a stretch that falls back, whatever
# the phone models.
AD_LIB = CLIP.parent.parent / "dialog" / "austen-0870-ad-lib.txt"


def test_recognition_gives_the_clis_default_cues(cli):
    cues = mouthpiece.sync(CLIP, recognition=True)
    assert mouthpiece.to_tsv(cues) == cli("sync", "-q", str(CLIP))
    assert starts(cues) != starts(mouthpiece.sync(CLIP))
    samples, rate = mouthpiece.load_audio(CLIP)
    assert starts(mouthpiece.sync(samples, sample_rate=rate, recognition=True)) == starts(cues)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        scripted = mouthpiece.sync(CLIP, recognition=True, dialog=AD_LIB.read_text(encoding="utf-8"))
    assert mouthpiece.to_tsv(scripted) == cli("sync", "-q", "--dialog", str(AD_LIB), str(CLIP))
    with pytest.raises(ValueError, match="one or the other"):
        mouthpiece.sync(CLIP, recognition=True, model=mouthpiece.Model.builtin())


def test_a_dialog_gives_the_clis_transcript_cues_and_warnings(cli):
    script = SCRIPT.read_text(encoding="utf-8")
    samples, rate = mouthpiece.load_audio(CLIP)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cues = mouthpiece.sync(CLIP, dialog=script)
        # UTF-8 bytes are the same script; an array is the same audio.
        from_bytes = mouthpiece.sync(CLIP, dialog=SCRIPT.read_bytes())
        from_array = mouthpiece.sync(samples, sample_rate=rate, dialog=script)
    assert mouthpiece.to_tsv(cues) == cli("sync", "--live-model", "-q", "--dialog", str(SCRIPT), str(CLIP))
    assert starts(cues) != starts(mouthpiece.sync(CLIP))
    assert starts(from_bytes) == starts(cues) and starts(from_array) == starts(cues)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ad_lib = AD_LIB.read_text(encoding="utf-8")
        mouthpiece.sync(CLIP, dialog=ad_lib)
        mouthpiece.sync(samples, sample_rate=rate, dialog=ad_lib)
    fell_back = [str(w.message) for w in caught if issubclass(w.category, mouthpiece.MouthpieceWarning)]
    assert any(m.startswith(f"{CLIP.name}: ") and "does not fit the script" in m and "banana" in m for m in fell_back), fell_back
    assert any(m.startswith("array: ") for m in fell_back), fell_back
    # Another language's script is refused whole: the audio-only cues, with a warning.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        wrong = mouthpiece.sync(CLIP, dialog="Guten Morgen, wie geht es dir heute? Ich bin müde.")
    assert starts(wrong) == starts(mouthpiece.sync(CLIP))
    assert any("does not match this audio" in str(w.message) for w in caught)


def test_a_bad_dialog_is_an_exception_naming_the_problem():
    with pytest.raises(mouthpiece.MouthpieceError, match=r"dialog: the script is not UTF-8 text \(byte 3 is not\)"):
        mouthpiece.sync(CLIP, dialog=b"caf\xe9")
    with pytest.raises(mouthpiece.MouthpieceError, match="dialog: the script is not UTF-8 text"):
        mouthpiece.sync(CLIP, dialog="caf\udce9")
    with pytest.raises(TypeError, match="dialog is the text of the script"):
        mouthpiece.sync(CLIP, dialog=42)
    with pytest.raises(mouthpiece.MouthpieceError, match="whole frame rates only"):
        mouthpiece.sync(CLIP, fps=29.97, dialog="hello")


def test_silence_warns_and_rests():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cues = mouthpiece.sync(np.zeros(16000, dtype=np.float32), sample_rate=16000, viseme_set="rhubarb")
    assert [c.shape for c in cues] == ["X"] and cues[0].end == 1.0
    assert any(issubclass(w.category, mouthpiece.MouthpieceWarning) and "silent" in str(w.message) for w in caught)


def test_rhubarb_mappings():
    assert mouthpiece.shape("M", "rhubarb") == "A"
    assert mouthpiece.shape(0, "rhubarb") == "X"
    assert mouthpiece.shape("Ah", "ch12") == "Ah"
    assert mouthpiece.shapes("rhubarb") == ["A", "B", "C", "D", "E", "F", "G", "H", "X"]
    assert mouthpiece.mouth_class("F") == "lipteeth"
    assert mouthpiece.VISEME_SETS == ["ch12", "rhubarb", "toonboom"]
    assert 24 in mouthpiece.SUPPORTED_FPS


def test_streams_in_threads_agree_with_one_thread():
    samples, _ = mouthpiece.load_audio(CLIP)

    def run():
        stream = mouthpiece.LipSync()
        events = []
        for start in range(0, len(samples), 1600):
            events += stream.push(samples[start : start + 1600])
        return [(e.frame, e.viseme) for e in events + stream.finish()]

    expected = run()
    results = [None] * 4

    def worker(i):
        results[i] = run()

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == [expected] * 4


def test_the_stub_names_what_the_module_has():
    stub = ast.parse((BINDINGS / "mouthpiece.pyi").read_text())
    declared = set()
    for node in stub.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            declared.add(node.target.id)
    # maturin packages the extension as mouthpiece/mouthpiece.abi3.so beside the stub.
    public = {n for n in dir(mouthpiece) if not n.startswith("_")} - {"mouthpiece"} | {"__version__"}
    assert public == declared - {"VisemeSetName", "Samples", "FrameRate"} | {"__version__"}
    for cls in (mouthpiece.LipSync, mouthpiece.Cue, mouthpiece.Event, mouthpiece.Model):
        methods = next(n for n in stub.body if isinstance(n, ast.ClassDef) and n.name == cls.__name__)
        names = {f.name for f in methods.body if isinstance(f, ast.FunctionDef)} - {"__init__"}
        assert names <= set(dir(cls)), cls
    assert mouthpiece.sync.__doc__ and mouthpiece.LipSync.push.__doc__


@pytest.mark.parametrize("example", ["sync_file.py", "stream_numpy.py"])
def test_examples_run(example, cli):
    out = subprocess.run(
        [sys.executable, str(BINDINGS / "examples" / example), str(CLIP)],
        check=True, capture_output=True, text=True,
    ).stdout
    if example == "sync_file.py":
        assert out == cli("sync", "--live-model", "-q", "--set", "rhubarb", str(CLIP))
    else:
        assert out.splitlines()[1].split()[:3] == ["0.208", "s", "Ah"]
