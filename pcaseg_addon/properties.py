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
    from .blender import results

    results.rename_part(self.id_data, self)


def _display(self, context):
    from .blender import display

    display.apply(self.id_data, context)


# The part tree's depth Decompose uses unless told (core.pipeline.DEFAULT_DEPTH; a test
# keeps the two equal: this module may not import the core, which needs scipy).
DEFAULT_DEPTH = 2


class PCASegPart(bpy.types.PropertyGroup):
    """One node of the part tree found by Decompose (the body, a part, a sub-part or a
    segment) and the names of what was written for it."""

    # `name` is the label shown and edited in the panel; renaming it renames the
    # part's vertex group, face attribute, face map and material.
    name: StringProperty(name="Name", description="Name of the part, used for its vertex group, "
                         "face attribute and material", update=_rename_part)
    label: IntProperty(name="Node", description="Value of this node in the pcaseg_leaf attribute "
                       "(for the body and the parts also in pcaseg_part)")
    parent: IntProperty(name="Parent", default=-1, description="The parent node, -1 for the body")
    level: IntProperty(name="Level", description="0 body, 1 part, 2 sub-part or segment, ...")
    expanded: BoolProperty(name="Expanded", default=True,
                           description="Show this node's sub-parts in the list")
    joint_centre: FloatVectorProperty(name="Joint Centre", size=3, subtype="XYZ",
                                      description="Centre of the ring where it meets its parent")
    joint_normal: FloatVectorProperty(name="Joint Normal", size=3, subtype="XYZ")
    joint_radius: FloatProperty(name="Joint Radius", min=0.0)
    colour: FloatVectorProperty(name="Colour", subtype="COLOR", size=4, min=0.0, max=1.0,
                                description="Viewport colour of the part's material")
    n_faces: IntProperty(name="Faces")
    area_fraction: FloatProperty(name="Area", subtype="FACTOR", description="Share of the surface area")
    # What was actually created (Blender may have added ".001" to avoid a user's name).
    applied_name: StringProperty(options={"HIDDEN"})
    vertex_group: StringProperty(options={"HIDDEN"})
    attribute: StringProperty(options={"HIDDEN"})
    face_map: StringProperty(options={"HIDDEN"})
    subtree_group: StringProperty(options={"HIDDEN"})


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
    depth: IntProperty(
        name="Depth", default=DEFAULT_DEPTH, min=1, max=8, soft_max=4,
        description="Levels of the part tree: 1 finds the parts; 2 also splits each part at "
                    "its joints and into its own parts (a hand into fingers); more goes deeper")
    # Advanced.
    preset: EnumProperty(
        name="Preset", default="default",
        items=[("default", "Default", "The paper's method with the fixes that measure better"),
               ("paper", "Paper", "The paper taken as literally as it can run")],
        description="Variant of the method")
    n_base: IntProperty(
        name="Base Patches", default=0, min=0, soft_max=500,
        description="Number of equal-area patches the protrusion degree is measured from; "
                    "0 chooses automatically. More is more exact and slower")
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
        description="One vertex group per leaf of the part tree, weighted by face area so "
                    "borders blend (the weights of every vertex sum to 1)")
    write_part_groups: BoolProperty(
        name="Part Groups", default=False,
        description="Also one vertex group per part with all its sub-parts (when the depth "
                    "is above 1)")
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
    write_smooth_weights: BoolProperty(
        name="Smooth Skin Weights", default=False,
        description="Vertex groups one per node of the part tree, named as the bones Create "
                    "Armature makes, blending smoothly across each joint and never reaching a "
                    "part that is not the joint's parent or child")
    write_armature: BoolProperty(
        name="Armature", default=False,
        description="Create PCASeg's armature too (as Create Armature does)")
    blend_width: FloatProperty(
        name="Blend Width", default=1.0, min=0.01, max=10.0, soft_max=3.0,
        description="Half-width of the smooth blend of skin weights on each side of a joint, "
                    "as a share of the joint's radius (narrowed where the part is shorter)")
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
    # PCASeg's armature (Create Armature), its modifier on this mesh and its vertex groups.
    armature: PointerProperty(type=bpy.types.Object, options={"HIDDEN"})
    rig_modifier: StringProperty(options={"HIDDEN"})
    rig_groups: StringProperty(options={"HIDDEN"})  # one name a line
    rig_parented: BoolProperty(options={"HIDDEN"})
    # Book-keeping for Clear (what the mesh had before Decompose).
    n_user_slots: IntProperty(options={"HIDDEN"})
    had_material_index: BoolProperty(options={"HIDDEN"})
    wrote_face_sets: BoolProperty(options={"HIDDEN"})
    had_face_maps: BoolProperty(options={"HIDDEN"})

    def parameters(self):
        """Keyword arguments for pcaseg_addon.core.decompose()."""
        return dict(delta=self.delta, iterations=self.iterations, lam=self.lam,
                    preset=self.preset, n_base=self.n_base or None,
                    persistence=None if self.use_auto_filtering else self.persistence,
                    boundary_cleanup=self.boundary_cleanup, depth=self.depth)

    def outputs(self):
        """Which optional outputs to write, as a set of names."""
        names = ("vertex_groups", "part_groups", "smooth_weights", "armature", "materials",
                 "face_sets", "face_masks", "analysis", "plots")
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
