"""Per-object PCASeg settings and results, saved in the .blend (``object.pcaseg``).

The parameters' properties are made from the table in parameters.py.
"""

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

from .blender import display, results
from .parameters import PANEL


def _rename_part(self, context):
    results.rename_part(self.id_data, self)
    display.part_renamed(self.id_data)


def _display(self, context):
    display.apply(self.id_data, context)


def _get_cut_offset(self):
    parts, i = self.parts, self.active_part
    return parts[i].cut_offset if 0 <= i < len(parts) else 0.0


def _set_cut_offset(self, value):
    from .blender import edits

    edits.slide_cut_of_active_part(self.id_data, value)


# The optional outputs of Decompose: (name, label, tooltip); a property write_<name> each.
OUTPUTS = (
    ("vertex_groups", "Vertex Groups", "One vertex group per leaf of the part tree, weighted by face "
     "area so borders blend (the weights of every vertex sum to 1)"),
    ("part_groups", "Part Groups", "Also one vertex group per part with all its sub-parts (when "
     "the depth is above 1)"),
    ("smooth_weights", "Smooth Skin Weights", "Vertex groups one per node of the part tree, "
     "named as the bones Create Armature makes, blending smoothly across each joint and never "
     "reaching a part that is not the joint's parent or child (instead of the face-area ones)"),
    ("armature", "Armature", "Also PCASeg's armature, as Create Armature makes it"),
    ("materials", "Materials", "One coloured material per part, added as new slots"),
    ("face_sets", "Face Sets", "One sculpt face set per part"),
    ("face_masks", "Face Attributes", "One boolean face attribute per part (and face maps before Blender 4.0)"),
    ("analysis", "Analysis Attributes", "Float face attributes pcaseg_protrusion and pcaseg_c1"),
    ("plots", "Plots", "A PCA plot and a protrusion histogram as images packed in the .blend"),
)
OFF_BY_DEFAULT = {"part_groups", "smooth_weights", "armature"}


def parameter_properties():
    """{name: bpy property} of every parameter shown in the N-panel, from the table."""
    props = {}
    for p in PANEL:
        common = dict(name=p.label, description=p.tooltip)
        default = p.default if p.panel_default is None else p.panel_default
        if p.auto_toggle:
            name, label, tooltip = p.auto_toggle
            props[name] = BoolProperty(name=label, description=tooltip, default=True)
        if p.choices:
            props[p.name] = EnumProperty(items=[tuple(c) for c in p.choices], default=default, **common)
        elif p.type is bool:
            props[p.name] = BoolProperty(default=default, **common)
        else:
            limits = {k: v for k, v in dict(min=p.low, max=p.high,
                                            soft_max=p.soft_max).items() if v is not None}
            if p.type is int:
                props[p.name] = IntProperty(default=default, **limits, **common)
            else:
                props[p.name] = FloatProperty(default=default, subtype=p.subtype, **limits, **common)
    return props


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
    # Which of the palette's colours (results.part_colour): a hand edit keeps each
    # surviving part's, though the nodes are numbered anew.
    colour_index: IntProperty(options={"HIDDEN"})
    n_faces: IntProperty(name="Faces")
    area_fraction: FloatProperty(name="Area", subtype="FACTOR", description="Share of the surface area")
    # What was actually created (Blender may have added ".001" to avoid a user's name).
    applied_name: StringProperty(options={"HIDDEN"})
    vertex_group: StringProperty(options={"HIDDEN"})
    attribute: StringProperty(options={"HIDDEN"})
    face_map: StringProperty(options={"HIDDEN"})
    subtree_group: StringProperty(options={"HIDDEN"})
    # How far Move Cut has moved this node's border (in ring radii, + towards the tip)
    # since Decompose or the last edit that changed its faces otherwise.
    cut_offset: FloatProperty(options={"HIDDEN"})


class PCASegSettings(bpy.types.PropertyGroup):
    """PCASeg parameters and the last result of one object."""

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
    # Move Cut's slider: the active part's cut_offset; moving it re-cuts live.
    cut_offset: FloatProperty(
        name="Cut", get=_get_cut_offset, set=_set_cut_offset, soft_min=-2.0, soft_max=2.0,
        step=5, precision=2, options=set(),
        description="Slide the active part's border along the part, in radii of the ring "
        "where it meets its parent: + towards the tip, - into the parent (re-cut live)")
    # A live Move Cut: the radii it has moved cut_part's border, not yet written to every
    # output (0: none); cut_moved: how far the last written Move Cut moved it in all (a
    # border slid on is one hand edit, its note the whole way).
    cut_pending: FloatProperty(options={"HIDDEN"})
    cut_part: StringProperty(options={"HIDDEN"})
    cut_moved: FloatProperty(options={"HIDDEN"})
    # Changes whenever a result is written or cleared (what a live Move Cut keeps is
    # valid as long as it does not).
    result_stamp: IntProperty(options={"HIDDEN"})
    explained_variance: FloatVectorProperty(size=4, options={"HIDDEN"})
    seconds: FloatProperty(options={"HIDDEN"})
    report: StringProperty(options={"HIDDEN"})
    # How many hand edits (Merge Parts, Split Part Here, ...) the result has had since
    # Decompose: Decompose asks before it throws them away.
    hand_edits: IntProperty(options={"HIDDEN"})
    pca_image: PointerProperty(type=bpy.types.Image, options={"HIDDEN"})
    protrusion_image: PointerProperty(type=bpy.types.Image, options={"HIDDEN"})
    # PCASeg's armature (Create Armature), its modifier on this mesh and its vertex groups.
    armature: PointerProperty(type=bpy.types.Object, options={"HIDDEN"})
    rig_modifier: StringProperty(options={"HIDDEN"})
    rig_groups: StringProperty(options={"HIDDEN"})  # one name a line
    # Book-keeping for Clear (what the mesh had before Decompose).
    n_user_slots: IntProperty(options={"HIDDEN"})
    had_material_index: BoolProperty(options={"HIDDEN"})
    wrote_face_sets: BoolProperty(options={"HIDDEN"})
    had_face_maps: BoolProperty(options={"HIDDEN"})

    def parameters(self):
        """Keyword arguments for pcaseg_addon.core.decompose() (None: the preset's value)."""
        values = {}
        for p in PANEL:
            value = getattr(self, p.name)
            if p.auto_toggle and getattr(self, p.auto_toggle[0]):
                value = None
            values[p.name] = value
        return values

    def outputs(self):
        """Which optional outputs to write, as a set of names."""
        return {name for name, _, _ in OUTPUTS if getattr(self, "write_" + name)}


# The parameters and outputs first (Blender reads the annotations at registration).
PCASegSettings.__annotations__ = {
    **parameter_properties(),
    **{"write_" + name: BoolProperty(name=label, description=tooltip,
                                     default=name not in OFF_BY_DEFAULT)
       for name, label, tooltip in OUTPUTS},
    **PCASegSettings.__annotations__,
}
classes = (PCASegPart, PCASegSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.pcaseg = PointerProperty(type=PCASegSettings)


def unregister():
    del bpy.types.Object.pcaseg
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
