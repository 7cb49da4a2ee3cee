"""Unit tests of exporters/blender/relexport_blender that need no Blender scene (run with the
bpy venv's Python by scripts/test.sh; the import itself is tested in tests/blender.rs)."""
import argparse
import json
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "exporters", "blender"))
from relexport_blender import importer  # noqa: E402
from relexport_blender.__main__ import _range, _size, main  # noqa: E402


def write_manifest(d, **fields):
    m = {"format": "relexport-sequence", "version": 1, "fps": 24, "frames": [{"index": 0}]}
    m.update(fields)
    with open(os.path.join(d, "sequence.json"), "w") as f:
        json.dump(m, f)


class BlenderFps(unittest.TestCase):
    def test_whole_rates_have_base_one(self):
        for fps in (24, 25, 30, 60):
            self.assertEqual(importer.blender_fps(fps), (fps, 1.0))

    def test_ntsc_rate_plays_at_29_97(self):
        fps, base = importer.blender_fps(30000 / 1001)
        self.assertEqual(fps, 30)
        self.assertAlmostEqual(fps / base, 30000 / 1001, places=12)


class Manifest(unittest.TestCase):
    def test_missing_folder_names_the_file(self):
        with tempfile.TemporaryDirectory() as d:
            with self.assertRaises(ValueError) as e:
                importer.read_manifest(d)
            self.assertIn(os.path.join(d, "sequence.json"), str(e.exception))

    def test_wrong_format_version_and_fps_are_named(self):
        for fields, word in [({"format": "x"}, "format"), ({"version": 9}, "version"),
                             ({"fps": 0}, "fps"), ({"frames": []}, "no frames")]:
            with tempfile.TemporaryDirectory() as d:
                write_manifest(d, **fields)
                with self.assertRaises(ValueError) as e:
                    importer.read_manifest(d)
                self.assertIn(word, str(e.exception))

    def test_not_json(self):
        with tempfile.TemporaryDirectory() as d:
            with open(os.path.join(d, "sequence.json"), "w") as f:
                f.write("{")
            with self.assertRaises(ValueError) as e:
                importer.read_manifest(d)
            self.assertIn("not JSON", str(e.exception))


class IdProps(unittest.TestCase):
    def test_none_is_dropped_everywhere(self):
        self.assertEqual(importer._idprop({"a": None, "b": {"c": None, "d": 1}, "e": [{"f": None}]}),
                         {"b": {"d": 1}, "e": [{}]})


class Arguments(unittest.TestCase):
    def test_ranges(self):
        self.assertEqual(_range("3"), (3, 3))
        self.assertEqual(_range("2..5"), (2, 5))
        self.assertEqual(_range("2..=5"), (2, 5))
        for bad in ("5..2", "x", "-1"):
            with self.assertRaises(argparse.ArgumentTypeError):
                _range(bad)

    def test_sizes(self):
        self.assertEqual(_size("320x180"), (320, 180))
        for bad in ("320", "0x10", "axb"):
            with self.assertRaises(argparse.ArgumentTypeError):
                _size(bad)

    def test_render_refuses_zero_samples(self):
        with tempfile.TemporaryDirectory() as d:
            write_manifest(d)
            self.assertEqual(main(["render", d, "-o", os.path.join(d, "x.png"), "--samples", "0"]), 1)


if __name__ == "__main__":
    unittest.main()


class ExportProgress(unittest.TestCase):
    def test_only_frames_written_since_the_export_began_count(self):
        from relexport_blender.author import _frames_done

        with tempfile.TemporaryDirectory() as d:
            for k in range(4):
                path = os.path.join(d, f"frame_{k:05}.glb")
                with open(path, "wb") as f:
                    f.write(b"x")
                # Frames 0 and 1 are left from an export an hour ago.
                if k < 2:
                    os.utime(path, (os.path.getmtime(path) - 3600,) * 2)
            with open(os.path.join(d, "sequence.json"), "w") as f:
                f.write("{}")
            self.assertEqual(_frames_done(d, os.path.getmtime(os.path.join(d, "frame_00003.glb"))), 2)
            self.assertEqual(_frames_done(d, 0.0), 4)
            self.assertEqual(_frames_done(os.path.join(d, "missing"), 0.0), 0)


class SceneSchema(unittest.TestCase):
    """The scene schema the add-on ships (``relexport schema``; tests/schema.rs keeps the file in
    step) read by an independent validator: every bundled example is valid, and what relexport
    refuses for its range or an unknown key is not."""

    def setUp(self):
        import jsonschema
        from relexport_blender import author

        self.schema = author.schema()
        self.validator = jsonschema.Draft202012Validator(self.schema)
        jsonschema.Draft202012Validator.check_schema(self.schema)

    def examples(self):
        import tomllib

        folder = os.path.join(os.path.dirname(__file__), "..", "..", "examples")
        for name in sorted(os.listdir(folder)):
            if name.endswith(".toml"):
                with open(os.path.join(folder, name), "rb") as f:
                    yield name, tomllib.load(f)

    def test_every_bundled_example_is_valid(self):
        names = []
        for name, scene in self.examples():
            errors = [e.message for e in self.validator.iter_errors(scene)]
            self.assertEqual(errors, [], name)
            names.append(name)
        self.assertGreaterEqual(len(names), 20)

    def test_out_of_range_and_unknown_keys_are_invalid(self):
        name, scene = next(self.examples())
        for table, key, value in [("accuracy", "max_depth", 25), ("observer", "fov_deg", 180.0),
                                  ("time", "frames", 0), ("accuracy", "tolerence_px", 0.5),
                                  ("colour", "model", "rgb")]:
            bad = json.loads(json.dumps(scene))
            bad.setdefault(table, {})[key] = value
            self.assertFalse(self.validator.is_valid(bad), f"{name}: {table}.{key} = {value!r}")
        bad = json.loads(json.dumps(scene))
        bad["object"][0]["velocity"] = [0.5, 0.5]
        self.assertFalse(self.validator.is_valid(bad))
