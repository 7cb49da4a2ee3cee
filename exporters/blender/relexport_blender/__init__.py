"""relexport for Blender: author relativistic scenes, import relexport sequences.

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

Authoring (:mod:`.author`): relativity settings in the object and scene properties
("Relativity" panels), and File ▸ Export ▸ Relativistic sequence, which writes the scene file
and meshes, runs ``relexport`` (path in the scene's settings, else on PATH) in the background with
progress in the status bar (Esc cancels it) and imports the frames into a new collection;
relexport's own message when it refuses the scene. Headless: ``python -m relexport_blender author scene.blend -o DIR``.

The import, render and authoring logic lives in :mod:`.importer` and :mod:`.author`; this file
only registers the operators and panels.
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

    class EXPORT_SCENE_OT_relexport_author(bpy.types.Operator):
        """Write the scene for relexport, run it and import the relativistic frames"""

        bl_idname = "export_scene.relexport_author"
        bl_label = "Export relativistic sequence"
        bl_options = {"REGISTER", "UNDO"}

        directory: StringProperty(name="Folder", subtype="DIR_PATH",
                                  description="Folder for the frames (and its scene/ subfolder)")

        def invoke(self, context, event):
            context.window_manager.fileselect_add(self)
            return {"RUNNING_MODAL"}

        def execute(self, context):
            from .author import AuthorError, ExportJob

            try:
                self._job = ExportJob(context.scene, bpy.path.abspath(self.directory))
            except (AuthorError, OSError, ValueError) as e:
                self.report({"ERROR"}, str(e))
                return {"CANCELLED"}
            if bpy.app.background or context.window is None:
                # No event loop (headless Blender, the bpy module): wait for the export here.
                import time

                while True:
                    try:
                        if self._job.poll():
                            break
                    except AuthorError as e:
                        self.report({"ERROR"}, str(e))
                        return {"CANCELLED"}
                    time.sleep(0.1)
                return self._finish(context)
            wm = context.window_manager
            wm.progress_begin(0, self._job.total)
            self._timer = wm.event_timer_add(0.2, window=context.window)
            wm.modal_handler_add(self)
            return {"RUNNING_MODAL"}

        def modal(self, context, event):
            from .author import AuthorError

            if event.type == "ESC":
                self._job.cancel()
                self._stop(context)
                self.report({"WARNING"}, f"relexport: {self._job.message()}")
                return {"CANCELLED"}
            if event.type != "TIMER":
                return {"PASS_THROUGH"}
            try:
                finished = self._job.poll()
            except AuthorError as e:
                self._stop(context)
                self.report({"ERROR"}, str(e))
                return {"CANCELLED"}
            done = self._job.done()
            context.window_manager.progress_update(done)
            context.workspace.status_text_set(
                f"relexport: {done}/{self._job.total} frames (Esc cancels)")
            if not finished:
                return {"RUNNING_MODAL"}
            self._stop(context)
            return self._finish(context)

        def _stop(self, context):
            wm = context.window_manager
            wm.event_timer_remove(self._timer)
            wm.progress_end()
            context.workspace.status_text_set(None)

        def _finish(self, context):
            from .author import import_authored, unused_animation

            try:
                result = import_authored(context.scene, self._job.directory)
            except (OSError, ValueError) as e:
                self.report({"ERROR"}, str(e))
                return {"CANCELLED"}
            for note in unused_animation(context.scene):
                self.report({"WARNING"}, note)
            self.report({"INFO"}, f"relexport: {len(result.frames)} frame(s) imported")
            return {"FINISHED"}

    class OBJECT_OT_relexport_pattern(bpy.types.Operator):
        """Add a clock hand of lit cells to the object, or remove one"""

        bl_idname = "object.relexport_pattern"
        bl_label = "Clock hand"
        bl_options = {"REGISTER", "UNDO"}

        remove: bpy.props.IntProperty(default=-1)

        def execute(self, context):
            hands = context.object.relativity.patterns
            if self.remove >= 0:
                hands.remove(self.remove)
            else:
                hands.add()
            return {"FINISHED"}

    class OBJECT_PT_relexport(bpy.types.Panel):
        bl_label = "Relativity"
        bl_space_type = "PROPERTIES"
        bl_region_type = "WINDOW"
        bl_context = "object"

        @classmethod
        def poll(cls, context):
            return context.object is not None and context.object.type in ("MESH", "CAMERA", "LIGHT")

        def draw(self, context):
            s = context.object.relativity
            col = self.layout.column()
            if context.object.type == "LIGHT":
                col.prop(s, "include")
                col.prop(s, "spectrum")
                if s.spectrum == "BLACKBODY":
                    col.prop(s, "blackbody_k")
                # A point lamp moves as an object does, unless it rides its parent.
                if context.object.data.type != "POINT" or context.object.parent is not None:
                    return
            if context.object.type == "MESH":
                col.prop(s, "include")
            col.prop(s, "motion")
            if s.motion == "INERTIAL":
                col.prop(s, "velocity")
            elif s.motion == "ACCELERATED":
                col.prop(s, "acceleration")
                col.prop(s, "start_velocity")
            if context.object.type == "MESH":
                col.prop(s, "colour")
                if s.colour == "BANDS":
                    col.prop(s, "bands")
                col.prop(s, "emission_k")
                col.prop(s, "radiance")
                col.prop(s, "spin")
                if s.spin:
                    for name in ("spin_axis", "spin_period", "spin_phase_deg"):
                        col.prop(s, name)
                for i, hand in enumerate(s.patterns):
                    box = col.box()
                    row = box.row()
                    row.label(text=f"Clock hand {i + 1}")
                    row.operator(OBJECT_OT_relexport_pattern.bl_idname, text="", icon="X").remove = i
                    for name in ("length", "width", "period", "phase_deg", "axis", "emission_k", "radiance"):
                        box.prop(hand, name)
                col.operator(OBJECT_OT_relexport_pattern.bl_idname, text="Add clock hand", icon="ADD")
            if "warning" in s:
                col.label(text=s["warning"], icon="ERROR")

    class SCENE_PT_relexport(bpy.types.Panel):
        bl_label = "Relativity"
        bl_space_type = "PROPERTIES"
        bl_region_type = "WINDOW"
        bl_context = "scene"

        def draw(self, context):
            s = context.scene.relativity
            col = self.layout.column()
            for name in ("c", "time_scale", "time_offset", "contraction", "light_delay", "doppler", "searchlight",
                         "illumination_aberration", "shadows", "subdivide", "tolerance_unit", "tolerance_px",
                         "tolerance_arcmin", "max_depth", "max_triangles", "doppler_tolerance",
                         "topology", "colour_model", "exposure", "shift_compress", "white_balance",
                         "use_ambient", "ambient"):
                col.prop(s, name)
            col.operator(EXPORT_SCENE_OT_relexport_author.bl_idname)
            from .author import AuthorError, binary_version

            try:
                col.label(text=f"Exports with {binary_version()}")
            except AuthorError as e:
                col.label(text=str(e), icon="ERROR")
            imported = context.scene.get("relexport")
            if imported is not None and imported.get("generator"):
                col.label(text=f"Imported sequence written by {imported['generator']}")

    class RelexportPreferences(bpy.types.AddonPreferences):
        """Where the relexport program is: kept with Blender's preferences, not in each .blend."""

        bl_idname = __package__

        binary: StringProperty(name="relexport binary", subtype="FILE_PATH", default="",
                               description="Path to the relexport program (empty: found on PATH)")

        def draw(self, context):
            from .author import AuthorError, binary_version

            col = self.layout.column()
            col.prop(self, "binary")
            try:
                col.label(text=binary_version(), icon="CHECKMARK")
            except AuthorError as e:
                col.label(text=str(e), icon="ERROR")

    _classes = (RelexportPreferences, IMPORT_SCENE_OT_relexport_sequence,
                EXPORT_SCENE_OT_relexport_author, OBJECT_OT_relexport_pattern,
                OBJECT_PT_relexport, SCENE_PT_relexport)

    def _menu(self, context):
        self.layout.operator(
            IMPORT_SCENE_OT_relexport_sequence.bl_idname, text="relexport sequence (.json)"
        )

    def _export_menu(self, context):
        self.layout.operator(EXPORT_SCENE_OT_relexport_author.bl_idname,
                             text="Relativistic sequence (relexport)")

    def register():
        from .author import register_properties

        register_properties()
        for cls in _classes:
            bpy.utils.register_class(cls)
        bpy.types.TOPBAR_MT_file_import.append(_menu)
        bpy.types.TOPBAR_MT_file_export.append(_export_menu)

    def unregister():
        from .author import unregister_properties

        bpy.types.TOPBAR_MT_file_export.remove(_export_menu)
        bpy.types.TOPBAR_MT_file_import.remove(_menu)
        for cls in reversed(_classes):
            bpy.utils.unregister_class(cls)
        unregister_properties()
