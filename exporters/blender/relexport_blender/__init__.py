"""relexport sequence importer for Blender.

Reads a folder written by ``relexport export`` (``sequence.json`` beside per-frame ``.glb``
files and, with ``--bundle``, ``sequence.glb``) and builds an animation that plays the
apparent, light-delayed frames at the scene's fps: one empty per frame whose scale is keyed
1 while its frame shows and 0 otherwise, the ``observer`` camera active, the frame range and
render size from the manifest, every mesh emissive from its float ``_RGB_HDR`` attribute (HDR
survives; ``COLOR_0`` is only 8-bit in Blender), the "Standard" view transform (AgX would change
the colours relexport computed) and the manifest's numbers as custom properties.

Two ways in:

* As a Blender 4.2+ extension: build the zip with ``scripts/blender_addon.sh``, install it from
  disk in Preferences ▸ Get Extensions, then File ▸ Import ▸ relexport sequence (.json).
* Headless, with the PyPI ``bpy`` module (CPython 3.11)::

      PYTHONPATH=exporters/blender python -m relexport_blender import DIR --save out.blend
      PYTHONPATH=exporters/blender python -m relexport_blender render DIR -o OUT

The import and render logic lives in :mod:`.importer`; this file only registers the operator.
"""

from .importer import ImportResult, import_sequence, read_manifest, render_frames  # noqa: F401

try:
    import bpy
    from bpy.props import EnumProperty, StringProperty
    from bpy_extras.io_utils import ImportHelper
except ImportError:  # outside Blender: only the functions above are offered
    bpy = None


if bpy is not None:

    class IMPORT_SCENE_OT_relexport_sequence(bpy.types.Operator, ImportHelper):
        """Import a relexport frame sequence (sequence.json and its glTF frames)"""

        bl_idname = "import_scene.relexport_sequence"
        bl_label = "Import relexport sequence"
        bl_options = {"REGISTER", "UNDO"}

        filename_ext = ".json"
        filter_glob: StringProperty(default="sequence.json", options={"HIDDEN"})
        source: EnumProperty(
            name="Frames from",
            description="Which files to read the frames from",
            items=[
                ("AUTO", "Automatic", "The bundle (sequence.glb) when present, else the per-frame files"),
                ("BUNDLE", "Bundle", "sequence.glb (export --bundle)"),
                ("FRAMES", "Per-frame files", "frame_NNNNN.glb"),
            ],
            default="AUTO",
        )
        keep_hue: bpy.props.BoolProperty(
            name="Keep hue",
            description="Scale colours brighter than 1 down as a whole, as relexport's preview does, "
            "instead of letting the view transform clip each channel",
            default=False,
        )
        blink_period: bpy.props.FloatProperty(
            name="Blink period",
            description="If above 0: switch each point's emission on and off with its own clock "
            "reading (_RELATIVITY.y), on for the first half of every period of proper time",
            default=0.0,
            min=0.0,
        )

        def execute(self, context):
            import os

            try:
                result = import_sequence(
                    os.path.dirname(self.filepath),
                    source=self.source.lower(),
                    keep_hue=self.keep_hue,
                    blink_period=self.blink_period if self.blink_period > 0 else None,
                )
            except (OSError, ValueError) as e:
                self.report({"ERROR"}, str(e))
                return {"CANCELLED"}
            self.report(
                {"INFO"},
                f"relexport: {len(result.frames)} frame(s) of \"{result.scene_name}\" "
                f"from {result.source}",
            )
            return {"FINISHED"}

    def _menu(self, context):
        self.layout.operator(
            IMPORT_SCENE_OT_relexport_sequence.bl_idname, text="relexport sequence (.json)"
        )

    def register():
        bpy.utils.register_class(IMPORT_SCENE_OT_relexport_sequence)
        bpy.types.TOPBAR_MT_file_import.append(_menu)

    def unregister():
        bpy.types.TOPBAR_MT_file_import.remove(_menu)
        bpy.utils.unregister_class(IMPORT_SCENE_OT_relexport_sequence)
