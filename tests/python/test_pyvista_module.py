"""Unit tests of exporters/pyvista/relexport_pyvista.py's colour handling and arguments (run with
the pyvista venv's Python by scripts/test.sh; rendering is tested in tests/pyvista.rs)."""
import json
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "exporters", "pyvista"))
import relexport_pyvista as rp  # noqa: E402


class Srgb(unittest.TestCase):
    def test_published_points_of_the_srgb_curve(self):
        # IEC 61966-2-1: 0.0031308 is the joint of the two pieces; 0.5 linear encodes to 0.7354,
        # 8-bit 128 decodes to 0.2158605 linear (188 and 128 in 8 bits).
        got = rp.srgb8(np.array([[0.0, 1.0, 0.5], [0.2158605, 0.0031308, 2.0]]))
        self.assertEqual(got.tolist(), [[0, 255, 188], [128, 10, 255]])

    def test_hue_kept_when_brighter_than_white(self):
        out = rp.display(np.array([[2.0, 1.0, 0.5], [-0.2, 0.5, 0.25]]))
        np.testing.assert_allclose(out, [[1.0, 0.5, 0.25], [0.0, 0.5, 0.25]])


class Arguments(unittest.TestCase):
    def test_sizes(self):
        self.assertEqual(rp.parse_size("640x360"), (640, 360))
        for bad in ("640", "0x10", "99999x10"):
            with self.assertRaises(SystemExit):
                rp.parse_size(bad)

    def test_animation_format_is_checked(self):
        with self.assertRaises(SystemExit) as e:
            rp.write_animation([np.zeros((4, 4, 3), np.uint8)], "out.avi", 24)
        self.assertIn("out.avi", str(e.exception))


class Manifest(unittest.TestCase):
    def write(self, folder, manifest):
        path = os.path.join(folder, "sequence.json")
        with open(path, "w", encoding="utf-8") as f:
            json.dump(manifest, f)
        return path

    def test_this_format_and_version_are_read(self):
        with tempfile.TemporaryDirectory() as d:
            path = self.write(d, {"format": "relexport-sequence", "version": 1, "frames": []})
            self.assertEqual(rp.read_manifest(path)["version"], 1)

    def test_another_format_or_version_is_refused_naming_the_file(self):
        cases = [
            ({"format": "relexport-sequence", "version": 2}, "version 2 is not supported"),
            ({"format": "something-else", "version": 1}, "format is 'something-else'"),
            ([1, 2, 3], "format is None"),
        ]
        for manifest, needle in cases:
            with tempfile.TemporaryDirectory() as d:
                path = self.write(d, manifest)
                with self.assertRaises(SystemExit) as e:
                    rp.read_manifest(path)
                self.assertIn(needle, str(e.exception))
                self.assertIn(path, str(e.exception))
                # A single frame in that folder is refused too.
                frame = os.path.join(d, "frame_00000.glb")
                with self.assertRaises(SystemExit):
                    rp.check_beside(frame)

    def test_a_frame_without_a_manifest_beside_it_is_accepted(self):
        with tempfile.TemporaryDirectory() as d:
            self.assertIsNone(rp.check_beside(os.path.join(d, "frame_00000.glb")))


if __name__ == "__main__":
    unittest.main()
