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


def _display(self, context):
    display.apply(self.id_data, context)


# The optional outputs of Decompose: (name, label, tooltip); a property write_<name> each.
OUTPUTS = (
    ("vertex_groups", "Vertex Groups", "One vertex group per part, weighted by face area so borders blend"),
    ("materials", "Materials", "One coloured material per part, added as new slots"),
    ("face_sets", "Face Sets", "One sculpt face set per part"),
    ("face_masks", "Face Attributes", "One boolean face attribute per part (and face maps before Blender 4.0)"),
    ("analysis", "Analysis Attributes", "Float face attributes pcaseg_protrusion and pcaseg_c1"),
    ("plots", "Plots", "A PCA plot and a protrusion histogram as images packed in the .blend"),
)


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
            limits = {k: v for k, v in dict(min=0 if p.zero_is_auto else p.low, max=p.high,
                                            soft_max=p.soft_max).items() if v is not None}
            if p.type is int:
                props[p.name] = IntProperty(default=default, **limits, **common)
            else:
                props[p.name] = FloatProperty(default=default, subtype=p.subtype, **limits, **common)
    return props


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
        """Keyword arguments for pcaseg_addon.core.decompose() (None: the preset's value)."""
        values = {}
        for p in PANEL:
            value = getattr(self, p.name)
            if (p.zero_is_auto and value == 0) or (p.auto_toggle and getattr(self, p.auto_toggle[0])):
                value = None
            values[p.name] = value
        return values

    def outputs(self):
        """Which optional outputs to write, as a set of names."""
        return {name for name, _, _ in OUTPUTS if getattr(self, "write_" + name)}


# The parameters and outputs first (Blender reads the annotations at registration).
PCASegSettings.__annotations__ = {
    **parameter_properties(),
    **{"write_" + name: BoolProperty(name=label, description=tooltip, default=True)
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
