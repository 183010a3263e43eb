"""Runs the Blender add-on "Rhubarb Lipsync NG" against Mouthpiece's `rhubarb`, inside Blender.

Run by tools/blender-addon-test.sh as `blender -b --python tools/blender_addon_test.py -- ADDON`,
where ADDON is a writable copy of the add-on whose rhubarb_lipsync/bin/rhubarb is ours.

1. The add-on's own tests that drive the executable (tests/test_process_sound_file.py and
   tests/test_capture.py), unchanged except where they compare cue values with Rhubarb's own
   output: those (listed in COMPARED_WITH_RHUBARB) run in full, but the final comparison is
   replaced by a check that the cue list is a well-formed animation of the whole clip, and the
   difference from Rhubarb's cues is printed.
2. An end-to-end scene: a capture on one of the add-on's sounds through its capture operator,
   the cue list checked, cues mapped to actions and baked to the NLA, the .blend saved,
   reopened, and its strips checked.

Exits non-zero if anything fails.
"""

import re
import sys
import tempfile
import unittest
from pathlib import Path
from time import sleep

addon = Path(sys.argv[sys.argv.index("--") + 1])
sys.path[:0] = [str(addon), str(addon / "tests")]

import aud  # noqa: E402
import bpy  # noqa: E402

import sample_data  # noqa: E402
import sample_project  # noqa: E402
import test_capture  # noqa: E402
import test_process_sound_file  # noqa: E402
from rhubarb_lipsync.blender import rhubarb_operators  # noqa: E402
from rhubarb_lipsync.rhubarb.rhubarb_command import RhubarbCommandWrapper  # noqa: E402

# The tests that end by comparing the cues with Rhubarb 1.13's (the sample's -expected.json).
# Mouthpiece makes different (better, by the project's evaluation) mouths, so the comparison
# cannot hold; everything before it (starting the process, reading progress, cancelling,
# restarting, collecting the JSON) runs as written.
COMPARED_WITH_RHUBARB = {
    "RhubarbCommandWrapperTest.testLipsync_sync": "cue values vs Rhubarb's expected JSON",
    "RhubarbCommandWrapperTest.testLipsync_async": "cue values vs Rhubarb's expected JSON",
    "RhubarbCommandWrapperTest.testLipsync_cancel_restat": "cue values vs Rhubarb's expected JSON",
    "CaptureTest.testCaputre": "cue values vs Rhubarb's expected JSON (through the operator)",
}

# Deselected, with the reason.
DESELECTED = {
    # Asserts "1.13.0", the Rhubarb release the add-on bundles; Rhubarb 1.14.0 fails it too.
    # We answer 1.14.0's command line and say so; version_is_read_by_the_add_on checks that
    # the add-on's parser reads it.
    "RhubarbCommandWrapperTest.testVersion": "expects Rhubarb 1.13.0; we report 1.14.0",
    # Cancels by first joining its stdout reader (up to 5 s), which blocks until the process
    # ends, and only then terminates it: it assumes the executable needs more than 5 s for
    # the 6-minute clip (Rhubarb needs minutes). Mouthpiece finishes it in a few seconds, so
    # the "cancelled" run has delivered its cues by then. test_terminated_run_writes_nothing
    # checks what the cancel relies on: a process terminated mid-run writes no cues.
    "RhubarbCommandWrapperTest.testLipsync_cancel": "assumes a run longer than 5 s",
}

SHAPES = set("ABCDEFGHX")
BAKED = re.compile(r"Baked (\d+) cues to (\d+) action strips")


def check_animation(cues, sound_path: Path) -> str:
    """Why `cues` is not a well-formed animation of the whole sound, or None."""
    if not cues:
        return "no cues"
    sound = aud.Sound(str(sound_path))
    duration = sound.length / sound.specs[0]
    if abs(cues[-1].end - duration) > 0.02:
        return f"the cues end at {cues[-1].end} s, the sound at {duration:.3f} s"
    if cues[0].start != 0:
        return f"the first cue starts at {cues[0].start}"
    for a, b in zip(cues, cues[1:]):
        if abs(a.end - b.start) > 1e-6:
            return f"cues are not contiguous: {a} then {b}"
        if a.key == b.key:
            return f"two cues in a row with shape {a.key}"
    bad = {c.key for c in cues} - SHAPES
    if bad:
        return f"shapes outside Rhubarb's chart: {bad}"
    return None


differences = []


def compare_with_rhubarb(expected: sample_data.SampleData, cues) -> None:
    """Replaces the add-on's comparison: records the difference from Rhubarb, asserts form."""
    if expected.compare_cues_with_expected(cues) is None:
        differences.append(f"{expected.name}: identical to Rhubarb's")
    else:
        differences.append(f"{expected.name}: {len(cues)} cues, Rhubarb's {len(expected.expected_cues)}")
    problem = check_animation(cues, expected.snd_file_path)
    assert problem is None, problem


def wrapper_compare(self, expected, wrapper) -> None:
    compare_with_rhubarb(expected, wrapper.get_lipsync_output_cues())


def project_compare(self) -> None:
    compare_with_rhubarb(self.sample, self.mouth_cues)


test_process_sound_file.RhubarbCommandWrapperTest.compare_cues_testdata = wrapper_compare
sample_project.SampleProject.assert_cues_matches_sample = project_compare


def test_id(test) -> str:
    return f"{type(test).__name__}.{test._testMethodName}"


def addon_tests() -> unittest.TestSuite:
    loader = unittest.TestLoader()
    suite = unittest.TestSuite()
    for module in (test_process_sound_file, test_capture):
        for test in iter_tests(loader.loadTestsFromModule(module)):
            if test_id(test) not in DESELECTED:
                suite.addTest(test)
    return suite


def iter_tests(suite):
    for item in suite:
        if isinstance(item, unittest.TestSuite):
            yield from iter_tests(item)
        else:
            yield item


class OurChecks(unittest.TestCase):
    def test_version_is_read_by_the_add_on(self) -> None:
        cmd = RhubarbCommandWrapper(addon / "rhubarb_lipsync" / "bin" / "rhubarb")
        self.assertEqual(cmd.get_version(), "1.14.0")

    def test_terminated_run_writes_nothing(self) -> None:
        # The add-on reads progress through a pipe and may lag behind a fast run (a busy
        # machine): a run that finished before the signal came proves nothing, so try again.
        for _ in range(5):
            cmd = RhubarbCommandWrapper(addon / "rhubarb_lipsync" / "bin" / "rhubarb")
            cmd.lipsync_start(str(sample_data.snd_en_femal_3kittens.snd_file_path))
            while cmd.lipsync_check_progress() is None and cmd.process.poll() is None:
                pass
            cmd.process.terminate()  # what RhubarbCommandWrapper.close_process does
            stdout, _ = cmd.process.communicate(timeout=10)
            if cmd.process.returncode == 0:
                continue
            self.assertEqual(stdout, "")
            return
        self.fail("every run finished before it could be cancelled")

    def test_end_to_end_scene(self) -> None:
        project = sample_project.SampleProject()
        project.sample = sample_data.snd_en_male_watchingtv
        project.create_capture()
        project.set_capture_sound()
        project.trigger_capture()
        progress = wait_with_progress(project)
        self.assertGreaterEqual(len(progress), 3, f"progress seen: {progress}")
        self.assertEqual(project.jprops.status, "Done", project.jprops.error)
        cues = project.mouth_cues
        problem = check_animation(cues, project.sample.snd_file_path)
        self.assertIsNone(problem, problem)
        self.assertGreater(len(cues), 10)
        print(f"end-to-end: {len(cues)} cues, progress seen {progress}")

        project.initialize_mapping(project.armature1)
        project.create_mapping([project.action_single, project.action_10])
        bc = project.create_baking_context()
        project.add_track1()
        project.add_track2()
        for _ in bc.object_iter():
            errors = bc.validate_current_object()
            self.assertFalse(errors, errors)
        self.assertIn("FINISHED", bpy.ops.rhubarb.bake_to_nla())
        self.assertFalse(list(project.last_result.errors), list(project.last_result.items))
        # SampleProject.parse_last_bake_result_details's greedy pattern reads "16 cues" as 6.
        summary = [m for m in (BAKED.search(i.msg) for i in project.last_result.infos) if m]
        self.assertEqual(len(summary), 1, [i.msg for i in project.last_result.infos])
        baked_cues, strips = (int(n) for n in summary[0].groups())
        self.assertEqual(baked_cues, len(cues))
        armature = bpy.data.objects["Armature"]
        before = strip_list(armature)
        self.assertEqual(len(before), strips)
        self.assertGreater(strips, 10)

        blend = Path(tempfile.mkdtemp()) / "lipsync.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.assertNotIn("Armature", bpy.data.objects)
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        after = strip_list(bpy.data.objects["Armature"])
        self.assertEqual(after, before)
        print(f"end-to-end: {strips} NLA strips baked, saved and read back from {blend}")


def wait_with_progress(project) -> list:
    """The add-on's own wait loop (SampleProject.wait_for_capture_finish), recording the
    progress values the capture showed."""
    seen = []
    for _ in range(600):
        if project.jprops.status != "Running":
            break
        sleep(0.1)
        op = rhubarb_operators.ProcessSoundFile.last_op
        if not op:
            break
        op.modal(bpy.context, None)
        value = project.jprops.progress
        if 0 < value < 100 and value not in seen:
            seen.append(value)
    return seen


def strip_list(obj) -> list:
    return [
        (track.name, strip.name, strip.action.name, round(strip.frame_start, 3), round(strip.frame_end, 3))
        for track in obj.animation_data.nla_tracks
        for strip in track.strips
    ]


def main() -> None:
    for name, reason in DESELECTED.items():
        print(f"deselected: {name}: {reason}")
    suite = addon_tests()
    suite.addTests(unittest.TestLoader().loadTestsFromTestCase(OurChecks))
    tests = [test_id(t) for t in iter_tests(suite)]
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    for name, reason in COMPARED_WITH_RHUBARB.items():
        print(f"compared with Rhubarb ({reason}): {name}")
    for difference in differences:
        print(f"cue values differ from Rhubarb's, as expected: {difference}")
    not_passed = {test_id(t) for t, _ in result.failures + result.errors + result.skipped}
    passed = [t for t in tests if t not in not_passed]
    for name in passed:
        print(f"passed: {name}")
    for test, reason in result.skipped:
        print(f"skipped by the add-on: {test_id(test)}: {reason}")
    if not result.wasSuccessful() or not passed:
        sys.exit(1)
    print(f"blender add-on test: {len(passed)} tests passed")


main()
