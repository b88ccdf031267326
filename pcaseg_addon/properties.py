"""Per-object PCASeg settings and results, saved in the .blend (``object.pcaseg``)."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)


def _rename_part(self, context):
    # Imported here: results imports this module for its types.
    from .blender import display, results

    results.rename_part(self.id_data, self)
    display.part_renamed(self.id_data)


def _display(self, context):
    from .blender import display

    display.apply(self.id_data, context)


class PCASegPart(bpy.types.PropertyGroup):
    """One part found by Decompose and the names of what was written for it."""

    # `name` is the label shown and edited in the panel; renaming it renames the
    # part's vertex group, face attribute, face map and material.
    name: StringProperty(name="Name", description="Name of the part, used for its vertex group, "
                         "face attribute and material", update=_rename_part)
    label: IntProperty(name="Label", description="Value of this part in the pcaseg_part attribute")
    colour: FloatVectorProperty(name="Colour", subtype="COLOR", size=4, min=0.0, max=1.0,
                                description="Viewport colour of the part's material")
    n_faces: IntProperty(name="Faces")
    area_fraction: FloatProperty(name="Area", subtype="FACTOR", description="Share of the surface area")
    # What was actually created (Blender may have added ".001" to avoid a user's name).
    applied_name: StringProperty(options={"HIDDEN"})
    vertex_group: StringProperty(options={"HIDDEN"})
    attribute: StringProperty(options={"HIDDEN"})
    face_map: StringProperty(options={"HIDDEN"})


class PCASegSettings(bpy.types.PropertyGroup):
    """PCASeg parameters and the last result of one object."""

    # The paper's parameters (§2.1 smoothing, §2.3 coordinate weight).
    delta: FloatProperty(
        name="Smoothing Step δ", default=0.5, min=0.0, max=1.0,
        description="How far each vertex moves towards the average of its neighbours in one "
                    "smoothing iteration; smoothing removes small bumps before the analysis")
    iterations: IntProperty(
        name="Iterations", default=100, min=0, max=10000, soft_max=500,
        description="Number of smoothing iterations; more removes larger details")
    lam: FloatProperty(
        name="Coordinate Weight λ", default=1 / 3, min=0.0, max=1.0,
        description="Weight of the face positions against the protrusion degree in the PCA "
                    "features; lower lets protrusion alone decide what sticks out")
    # Advanced.
    preset: EnumProperty(
        name="Preset", default="default",
        items=[("default", "Default", "The paper's method with the fixes that measure better"),
               ("paper", "Paper", "The paper taken as literally as it can run")],
        description="Variant of the method")
    use_auto_base: BoolProperty(
        name="Automatic Base Patches", default=True,
        description="Use the preset's number of base patches (128)")
    n_base: IntProperty(
        name="Base Patches", default=128, min=1, soft_max=500,  # 128: core.protrusion's default
        description="Number of equal-area patches the protrusion degree is measured from; "
                    "more is more exact and slower")
    use_auto_filtering: BoolProperty(
        name="Automatic Part Filtering", default=True,
        description="Use the preset's threshold for ignoring small bumps")
    persistence: FloatProperty(
        name="Part Filtering", default=0.08, min=0.0, max=1.0, subtype="FACTOR",
        description="Bumps rising less than this share of the first component's range are "
                    "not parts; higher gives fewer parts")
    boundary_cleanup: BoolProperty(
        name="Boundary Clean-up", default=True,
        description="Replace the saw-toothed border of each part by a shortest path")
    write_vertex_groups: BoolProperty(
        name="Vertex Groups", default=True,
        description="One vertex group per part, weighted by face area so borders blend")
    write_materials: BoolProperty(
        name="Materials", default=True,
        description="One coloured material per part, added as new slots")
    write_face_sets: BoolProperty(
        name="Face Sets", default=True, description="One sculpt face set per part")
    write_face_masks: BoolProperty(
        name="Face Attributes", default=True,
        description="One boolean face attribute per part (and face maps before Blender 4.0)")
    write_analysis: BoolProperty(
        name="Analysis Attributes", default=True,
        description="Float face attributes pcaseg_protrusion and pcaseg_c1")
    write_plots: BoolProperty(
        name="Plots", default=True,
        description="A PCA plot and a protrusion histogram as images packed in the .blend")

    display: EnumProperty(
        name="Show", default="OFF", update=_display,
        items=[("OFF", "Off", "Your own viewport shading"),
               ("PARTS", "Parts", "Each part in its colour"),
               ("PROTRUSION", "Protrusion", "How far each face sticks out (blue low, yellow high)"),
               ("C1", "First Component", "Projection on the first principal component")],
        description="Colour the viewport by a result of Decompose")
    saved_shading: StringProperty(options={"HIDDEN"})
    saved_active_colour: StringProperty(options={"HIDDEN"})

    # The result. Written by Decompose, emptied by Clear.
    has_result: BoolProperty(options={"HIDDEN"})
    parts: CollectionProperty(type=PCASegPart)
    active_part: IntProperty(name="Active Part", options={"HIDDEN"})
    explained_variance: FloatVectorProperty(size=4, options={"HIDDEN"})
    seconds: FloatProperty(options={"HIDDEN"})
    report: StringProperty(options={"HIDDEN"})
    pca_image: PointerProperty(type=bpy.types.Image, options={"HIDDEN"})
    protrusion_image: PointerProperty(type=bpy.types.Image, options={"HIDDEN"})
    # Book-keeping for Clear (what the mesh had before Decompose).
    n_user_slots: IntProperty(options={"HIDDEN"})
    had_material_index: BoolProperty(options={"HIDDEN"})
    wrote_face_sets: BoolProperty(options={"HIDDEN"})
    had_face_maps: BoolProperty(options={"HIDDEN"})

    def parameters(self):
        """Keyword arguments for pcaseg_addon.core.decompose()."""
        return dict(delta=self.delta, iterations=self.iterations, lam=self.lam,
                    preset=self.preset, n_base=None if self.use_auto_base else self.n_base,
                    persistence=None if self.use_auto_filtering else self.persistence,
                    boundary_cleanup=self.boundary_cleanup)

    def outputs(self):
        """Which optional outputs to write, as a set of names."""
        names = ("vertex_groups", "materials", "face_sets", "face_masks", "analysis", "plots")
        return {n for n in names if getattr(self, "write_" + n)}


classes = (PCASegPart, PCASegSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.pcaseg = PointerProperty(type=PCASegSettings)


def unregister():
    del bpy.types.Object.pcaseg
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
